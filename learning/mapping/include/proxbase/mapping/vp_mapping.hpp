// Virtual -> physical stop-distance mapping (the study's §IV-A "Physical vs. AR robot" and its
// appendix on kernel density estimation and the Gaussian process regressor).
//
// A person who stops a virtual robot on the tablet does not stop it where they would stop the
// real base. Per person, bearing bin and condition the estimated stop is the mode of a Gaussian
// KDE of their stops (kde.hpp); across people a GP (gp.hpp) maps the virtual estimate to the
// physical one, so virtual sessions, which cost no driving, can stand in for physical ones.
//
// Pipeline, shared by `proxbase mapping fit|eval` and the tests:
//   read_person_stops: person stops (stop_source person, finite distance) of every person, split
//     by condition; Isolation Forest outlier removal per person and condition (the study's
//     pre-processing; per condition because the virtual-physical shift itself is no outlier);
//   choose_bandwidth: one KDE bandwidth by pooled leave-one-out likelihood over all the
//     (person, bin, condition) groups;
//   estimate_stops: the KDE mode per (person, bin, condition); a bin counts for a person when
//     both conditions have at least min_stops_per_bin stops there;
//   fit_mapping: a GP from the virtual to the physical estimates of all bins of all people,
//     hyper-parameters by marginal likelihood (gp.hpp says why);
//   evaluate_leave_one_person_out: for each person with estimates, bandwidth and GP chosen and
//     fitted on the others only, then that person's physical estimates predicted from their
//     virtual ones; MAE without the mapping (physical = virtual) and with it.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "proxbase/mapping/gp.hpp"
#include "proxbase/mapping/kde.hpp"
#include "proxbase/personalize/isolation_forest.hpp"

namespace proxbase::personalize {
class PreferenceStore;
}

namespace proxbase::mapping {

struct MappingOptions {
  // Bins [k w, (k + 1) w) of the bearing: with the default 30 deg, -90..90 deg is six bins.
  // Why bins: sessions sample bearings at random (RS) or by ATL, so no two stops share a
  // bearing exactly; the study's per-angle estimates need several stops per angle.
  double bin_width_rad = 0.5235987755982988;
  int min_stops_per_bin = 3;
  bool remove_outliers = true;
  personalize::StopOutlierOptions outliers;  // the forest's seed is varied per person
  double bandwidth_min_m = 0.01, bandwidth_max_m = 1.0;
  int bandwidth_steps = 25;
  GpGrid gp_grid;
};

struct ConditionStops {
  std::vector<double> bearings_rad;
  std::vector<double> stops_m;
  int outliers_removed = 0;
};

struct PersonStops {
  std::string person;  // external id in the store
  ConditionStops physical, virtual_;
};

// Every person of the store, in store order (people without stops included, with empty
// conditions). Refuses (StoreError) a store that fails SQLite's integrity check.
std::vector<PersonStops> read_person_stops(const personalize::PreferenceStore& store,
                                           const MappingOptions& options = {});
// The same outlier removal on stops gathered elsewhere (tests, the study): flags per condition
// with the forest seeded by person_index; returns the stops that are kept.
PersonStops remove_outlier_stops(PersonStops person, int person_index, const MappingOptions& options);

int bearing_bin(double bearing_rad, double bin_width_rad) noexcept;

struct BinEstimate {
  int bin = 0;
  double bearing_centre_rad = 0;
  double physical_m = 0, virtual_m = 0;  // KDE modes
  int physical_stops = 0, virtual_stops = 0;
};

struct PersonEstimates {
  std::string person;
  std::vector<BinEstimate> bins;  // bins where both conditions have enough stops, ascending
};

// Throws MappingError when no (person, bin, condition) group has two stops.
BandwidthChoice choose_bandwidth(const std::vector<PersonStops>& people,
                                 const MappingOptions& options = {});
std::vector<PersonEstimates> estimate_stops(const std::vector<PersonStops>& people,
                                            double bandwidth_m, const MappingOptions& options = {});

struct VpMapping {
  double bandwidth_m = 0;
  double bin_width_rad = 0;
  GpFit fit;
  std::vector<double> train_virtual_m, train_physical_m;  // the GP's training pairs
  std::vector<std::string> people;                         // whose estimates they are
  std::optional<GaussianProcess> gp;

  double predict_physical_m(double virtual_m) const;  // throws MappingError if not fitted / NaN
};

// Throws MappingError naming the reason when no person has estimates in both conditions or the
// estimates are fewer than 2 points.
VpMapping fit_mapping(const std::vector<PersonStops>& people, const MappingOptions& options = {});

// mapping.json: {"format": "proxbase-vp-mapping", "version": 1, "bandwidth_m", "bin_width_rad",
// "kernel": {"type": "rational_quadratic", "length_scale", "alpha", "signal_variance"},
// "noise_variance", "prior_mean_m", "log_marginal_likelihood", "people": [...],
// "train": {"virtual_m": [...], "physical_m": [...]}}. Loading refits the GP on the stored pairs
// with the stored hyper-parameters (throws MappingError on a malformed file).
std::string mapping_to_json(const VpMapping& mapping);
VpMapping mapping_from_json(const std::string& text);

struct PersonEvaluation {
  std::string person;
  int bins = 0;
  double mae_without_cm = 0;  // |virtual estimate - physical estimate|, mean over the bins
  double mae_with_cm = 0;     // |mapped virtual estimate - physical estimate|
  double reduction = 0;       // 1 - with / without (0 when without is 0)
  double bandwidth_m = 0;     // chosen on the other people
  GpHyper hyper;              // chosen on the other people
};

struct MappingEvaluation {
  std::vector<PersonEvaluation> people;
  double mean_without_cm = 0, mean_with_cm = 0;
  double min_reduction = 0, median_reduction = 0, max_reduction = 0;
  int people_skipped = 0;  // without estimates in both conditions: nothing to test on
};

// Throws MappingError when fewer than 3 people have estimates in both conditions (each fold
// fits on at least 2).
MappingEvaluation evaluate_leave_one_person_out(const std::vector<PersonStops>& people,
                                                const MappingOptions& options = {});

}  // namespace proxbase::mapping

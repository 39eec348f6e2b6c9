// Isolation Forest (Liu, Ting & Zhou 2008), written to match scikit-learn's IsolationForest,
// which the study used with its defaults for removing outlier stop distances:
//   n_estimators = 100 trees; max_samples = "auto" = min(256, n) points per tree, drawn without
//   replacement; max_features = 1.0; tree height limit ceil(log2(max_samples));
//   anomaly score s(x) = 2^(-E[h(x)] / c(max_samples)), with h the path length plus c(leaf size)
//   for unsplit leaves and c(n) = 2 H(n-1) - 2 (n-1) / n (H harmonic, ln + Euler's gamma);
//   contamination = "auto": a point is an outlier when s(x) > 0.5 (sklearn's offset_ = -0.5).
// A numeric contamination in (0, 0.5] instead flags the given fraction of the fitted points (the
// threshold is that quantile of the fitted scores), as sklearn does.
// Seeded (std::mt19937_64): same seed, same data -> same forest.
#pragma once

#include <cstdint>
#include <optional>
#include <random>
#include <vector>

namespace proxbase::personalize {

struct IsolationForestOptions {
  int n_trees = 100;
  int max_samples = 256;                 // per tree; min(max_samples, n) is used
  std::optional<double> contamination;   // set: flag this fraction of the fitted points
  double score_threshold = 0.5;          // without contamination: outlier when s(x) > this
                                         // (0.5 = sklearn's "auto")
  std::uint64_t seed = 0;
};

class IsolationForest {
 public:
  explicit IsolationForest(IsolationForestOptions options = {}) : options_(options) {}

  // points: n rows of `dims` values, row-major. Throws std::invalid_argument on bad shapes.
  void fit(const std::vector<double>& points, int dims);
  void fit(const std::vector<double>& values) { fit(values, 1); }  // 1-D data

  double anomaly_score(const double* point) const;  // s(x) in (0, 1]; higher = more anomalous
  std::vector<double> anomaly_scores(const std::vector<double>& points) const;
  bool is_outlier(const double* point) const { return anomaly_score(point) > threshold_; }
  double threshold() const { return threshold_; }

 private:
  struct Node {
    int feature = -1;  // -1 = leaf
    double split = 0;
    int left = -1, right = -1;
    int size = 0;      // points that reached this node while fitting
  };
  struct Tree {
    std::vector<Node> nodes;
  };
  int build(Tree& tree, std::vector<int>& idx, int begin, int end, int depth, int max_depth,
            std::mt19937_64& rng);
  double path_length(const Tree& tree, const double* point) const;

  IsolationForestOptions options_;
  std::vector<double> data_;
  int dims_ = 1;
  int sample_size_ = 0;
  double threshold_ = 0.5;
  std::vector<Tree> trees_;
};

// Average path length of an unsuccessful BST search among n points (the c(n) above).
double isolation_average_path_length(int n);

// Outlier removal over one person's stop distances (docs/design.md §6): per bearing bin when the bin has
// at least min_points_per_bin stops; the stops of all thinner bins are judged together (a global
// fit over those bins; the dense bins are left out so their distance does not make another
// bearing's legitimately different distance look anomalous). With a typical session (<= 30
// stops over -90..90 deg) every bin is thin: one global fit, as the study did. The forest sees
// only the stop distance.
// The project's threshold on the anomaly score for stops: s > 0.6 instead of sklearn's "auto"
// 0.5, which flags ~25-35 % of clean stops in a session-sized sample. Measured on 200 simulated
// people x 51 stops (docs/personalization.md): 0.6 keeps 94 % of the clean stops and catches 93 %
// of the planted gross outliers ("auto": 75 % / 99 %; contamination 0.1: 92 % / 94 %).
inline constexpr double kStopOutlierScoreThreshold = 0.6;
inline IsolationForestOptions stop_forest_defaults() {
  IsolationForestOptions o;
  o.score_threshold = kStopOutlierScoreThreshold;
  return o;
}

struct StopOutlierOptions {
  double bin_width_rad = 0.5235987755982988;  // 30 deg
  int min_points_per_bin = 12;
  int min_points_total = 6;  // fewer stops than this: nothing is removed (too little to judge)
  IsolationForestOptions forest = stop_forest_defaults();

  // The study's setting: sklearn's defaults, contamination "auto" (s > 0.5).
  static StopOutlierOptions study_auto() {
    StopOutlierOptions o;
    o.forest.score_threshold = 0.5;
    o.forest.contamination.reset();
    return o;
  }
};

// Returns one flag per stop: true = outlier (drop it before labelling).
std::vector<bool> flag_outlier_stops(const std::vector<double>& bearings_rad,
                                     const std::vector<double>& stop_distances_m,
                                     const StopOutlierOptions& options = {});

}  // namespace proxbase::personalize

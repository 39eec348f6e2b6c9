// Approach-bearing samplers behind one interface (docs/design.md §6): random sampling (RS) and the
// study's active transfer learning (ATL) sampler. A new strategy (e.g. a diversity-aware ATL) is
// one new class deriving from BearingSampler.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "proxbase/proxemics/features.hpp"
#include "proxbase/common/angles.hpp"

namespace proxbase::personalize {

struct BearingRange {
  double min_rad = -std::numbers::pi / 2;  // the study's -90 deg
  double max_rad = std::numbers::pi / 2;   // .. 90 deg
};

// A labelled trial as the samplers see it: where the robot approached from and where it stopped.
struct LabelledTrial {
  double bearing_rad = 0;
  double stop_distance_m = 0;
  proxemics::FeatureVector features{};  // the scene's features at the stop
};

class BearingSampler {
 public:
  virtual ~BearingSampler() = default;
  virtual std::string name() const = 0;
  // The bearings (rad) of the next n approaches.
  virtual std::vector<double> next_batch(int n) = 0;
  // Labelled trials of the last batch (or any): samplers that learn retrain here.
  virtual void observe(const std::vector<LabelledTrial>& trials) = 0;
};

// RS: independent uniform bearings over the range.
class RandomSampler final : public BearingSampler {
 public:
  explicit RandomSampler(BearingRange range = {}, std::uint64_t seed = 0);
  std::string name() const override { return "rs"; }
  std::vector<double> next_batch(int n) override;
  void observe(const std::vector<LabelledTrial>&) override {}

 private:
  BearingRange range_;
  std::mt19937_64 rng_;
};

// Binary logistic regression on standardised features, L2-regularised, fitted by full-batch
// gradient descent with class-balanced weights (deterministic: no randomness).
class LogisticRegression {
 public:
  struct Options {
    double l2 = 1e-2;
    int iterations = 400;
    double learning_rate = 0.5;
  };
  LogisticRegression() = default;
  explicit LogisticRegression(Options options) : options_(options) {}
  void fit(const std::vector<proxemics::FeatureVector>& positives,
           const std::vector<proxemics::FeatureVector>& negatives);
  double probability(const proxemics::FeatureVector& x) const;  // P(positive)

 private:
  Options options_;
  std::array<double, proxemics::kFeatureCount> mean_{}, scale_{}, w_{};
  double b_ = 0;
};

// The study's ATL sampler (§II-C):
//  1. scenario generator: a pool of HRI scenarios of *this* room and person (application
//     domain): for every bearing group (group_width_rad wide, over the range) candidates_per_group
//     robot positions at a random bearing inside the group and a random distance in
//     [min_distance_m, max_distance_m] (seeded), kept when inside the room;
//  2. sampler model: logistic regression on the 14 features, pool = application domain (1),
//     SocNav1 dev scenarios ("validation data used in the training") = training domain (0);
//  3. selector: groups the candidates by bearing, ranks groups by the mean predicted
//     P(application), returns for each of the top groups the bearing of its most confidently
//     application-domain candidate;
//  4. observe(): labelled trials join the training domain and the model is retrained (what is
//     already labelled is no longer "unlike the training data").
class AtlSampler final : public BearingSampler {
 public:
  struct Options {
    BearingRange range;
    double group_width_rad = deg_to_rad(5.0);
    int candidates_per_group = 12;
    double min_distance_m = 0.3;
    double max_distance_m = 2.5;
    LogisticRegression::Options model;
    std::uint64_t seed = 0;
  };
  struct Candidate {
    double bearing_rad = 0;
    double distance_m = 0;
    int group = 0;
    proxemics::FeatureVector features{};
    double p_application = 0;  // latest sampler-model prediction
  };

  // base: the room and the person (robot pose ignored). training_domain: features of SocNav1
  // dev scenarios. Throws std::invalid_argument when either yields nothing to train on.
  AtlSampler(const proxemics::Scene& base, std::vector<proxemics::FeatureVector> training_domain,
             Options options);
  std::string name() const override { return "atl"; }
  std::vector<double> next_batch(int n) override;
  void observe(const std::vector<LabelledTrial>& trials) override;

  const std::vector<Candidate>& pool() const { return pool_; }

 private:
  void retrain();
  Options options_;
  std::vector<Candidate> pool_;
  std::vector<proxemics::FeatureVector> training_domain_;
  LogisticRegression model_;
};

std::unique_ptr<BearingSampler> make_random_sampler(BearingRange range, std::uint64_t seed);

// ATL's training domain as a compact file (a robot has no SocNav1): UTF-8 text, '#' lines are
// comments (the licence attribution), one header line naming the 14 features in the model's
// order, then one line of 14 comma-separated numbers per SocNav1 dev scenario. Loading throws
// std::runtime_error naming the file and line (wrong header, wrong column count, a value that is
// not a finite number, no rows); saving is atomic (temporary file + rename).
std::vector<proxemics::FeatureVector> load_training_domain(const std::filesystem::path& path);
void save_training_domain(const std::vector<proxemics::FeatureVector>& rows,
                          const std::filesystem::path& path, const std::string& comment);

}  // namespace proxbase::personalize

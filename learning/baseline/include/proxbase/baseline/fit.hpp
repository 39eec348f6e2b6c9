// Fitting the social-force baseline with a genetic algorithm (pagmo2) and measuring it beside
// the network on the same SocNav1 items (not RT).
//
// The study fitted its social force model with pymoo's genetic algorithm, fitness the mean
// absolute error over the SocNav1 training set (study §II). Here the fitness is the MAE over the
// network's training items (learn::tuning_data(): the 650 single-person training scenes and
// their mirrors, 1300), the GA is pagmo::sga configured as pymoo's GA is by default (below), and
// the figures are the network's: train MAE on those 1300, test MAE on the 49 single-person test
// items, and grouped K-fold CV over all 743 single-person items with the folds of
// learn::cross_validate (learn::group_folds by scenario identifier, fold seed 1, the default
// network's), each fold fitted afresh on the other folds and their mirrors.
//
// Deterministic for a seed: the population is drawn from the seed, sga's engine from the seed,
// and evolve() runs single-threaded (no batch evaluator is set), so the same seed gives
// bit-identical parameters.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "proxbase/baseline/social_force.hpp"
#include "proxbase/learn/socnav1.hpp"
#include "proxbase/learn/trainer.hpp"
#include "proxbase/proxemics/model_file.hpp"

namespace proxbase::baseline {

// The pagmo user-defined problem: decision vector = SocialForceParams::values (kSfmParams
// order), one objective = MAE of the clamped scores over the items. The items' geometry is
// extracted once and shared between the copies pagmo makes of the problem.
class SfmMaeProblem {
 public:
  SfmMaeProblem() = default;  // pagmo wants a default-constructible problem
  explicit SfmMaeProblem(const learn::Examples& items);

  std::vector<double> fitness(const std::vector<double>& x) const;
  std::pair<std::vector<double>, std::vector<double>> get_bounds() const;
  std::string get_name() const { return "proxbase social-force MAE"; }

  double mae(const SocialForceParams& p) const;
  int size() const;

 private:
  struct Items {
    std::vector<SfmGeometry> geometry;
    std::vector<double> score;
  };
  std::shared_ptr<const Items> items_;
};

struct GaConfig {
  std::uint32_t seed = 1;    // pagmo's seeds are 32-bit
  unsigned generations = 300;
  unsigned population = 64;  // even: SBX crossover works in pairs
};

// generation 0 is the initial population; called once per generation with the best MAE so far.
using FitProgress = std::function<void(unsigned generation, double best_mae)>;

struct FitResult {
  SocialForceParams params;
  double train_mae = 0.0;     // of params on the items fitted
  double starting_mae = 0.0;  // of SocialForceParams::starting() on them
  unsigned long long fitness_evaluations = 0;
  double seconds = 0.0;
};

// Throws std::invalid_argument for an empty item set, a population below 4 or odd, or no
// generations.
FitResult fit_social_force(const learn::Examples& train, const GaConfig& config, const FitProgress& progress = {});

// A learn::TrainConfig::prior: fits the social force model on the training items it is given
// (this GA configuration, bit-identical for a seed) and returns its scores of those items.
std::function<Eigen::VectorXd(const learn::Examples&)> social_force_prior(const GaConfig& config = {});

// The default model's recipe (models/default.pxbm, docs/proxemics.md "Model selection"):
// learn::TrainConfig{} for its first 1000 epochs, then kDefaultPriorEpochs more in which only the
// last hidden layer and the output layer learn, towards kDefaultPriorWeight x the social force
// model's scores (fitted on the same training items) + the rest x the labels. The layers before
// them are the label-trained ones. Chosen by grouped CV over
// the training scenes; kept only because personalisation did not get worse (docs/personalization.md).
inline constexpr double kDefaultPriorWeight = 0.5;
inline constexpr int kDefaultPriorFromEpoch = 1000;
inline constexpr int kDefaultPriorEpochs = 950;
learn::TrainConfig default_recipe();

struct SfmCvResult {
  double mae = 0.0;  // over all items
  std::vector<double> fold_mae;
  Eigen::VectorXd predictions;  // aligned with examples
  learn::Examples examples;     // the 743 single-person items, unmirrored
};

// The folds of learn::cross_validate with its default TrainConfig (seed 1), so the network's
// `proxbase eval --split cv10` and this baseline are scored on the same folds.
inline constexpr std::uint64_t kCvFoldSeed = 1;

// `on_fold(fold, fold_mae)` after each fold. Each fold's GA uses config (its seed plus the fold
// number, so folds do not share one random sequence).
SfmCvResult cross_validate_social_force(const learn::SocNavDataset& ds, const GaConfig& config, int folds,
                                        const std::function<void(int, double)>& on_fold = {});

// The same items as figures for the network: the committed model's scores (its own smoothing and
// score mode, as `proxbase eval` reports them).
struct ModelFigures {
  double train_mae = 0.0;
  double test_mae = 0.0;
  std::optional<double> cv_mae;
};
ModelFigures network_figures(const proxemics::ModelData& model, const learn::SocNavDataset& ds);

}  // namespace proxbase::baseline

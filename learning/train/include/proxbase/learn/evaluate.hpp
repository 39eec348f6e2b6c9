// Evaluation and hyper-parameter search (not RT).
//
// The test split is kept out of every choice structurally: search and model selection take a
// TuningData (train + dev only); only evaluate_split() and cross_validate() ever see test items,
// and they return figures, never choices.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "proxbase/learn/socnav1.hpp"
#include "proxbase/learn/trainer.hpp"

namespace proxbase::learn {

struct TuningData {
  Examples train;  // single-person training items + mirrors (1300)
  Examples dev;    // single-person dev items (44)
};
TuningData tuning_data(const SocNavDataset& ds);

// Averages the class distributions of one or more models (an ensemble of one is the model),
// then applies the first model's smoothing and score mode unless overridden.
Eigen::VectorXd ensemble_scores(const std::vector<proxemics::ModelData>& models, const Eigen::MatrixXd& x_raw,
                                int sg_window, int sg_order, proxemics::ScoreMode mode);

struct SmoothingChoice {
  int sg_window = 1;
  int sg_order = 0;
  proxemics::ScoreMode score_mode = proxemics::ScoreMode::kExpectation;
  double dev_mae = 0.0;
};
// Picks window/order/mode on dev (dev only) from a grid; ties keep the simpler filter. With
// `per_member`, the figure is the mean of each model's own MAE (choosing for single networks);
// otherwise that of the ensemble (averaged distributions).
SmoothingChoice choose_smoothing_on_dev(const std::vector<proxemics::ModelData>& models, const Examples& dev,
                                        bool per_member = false);

// Fold of every scenario identifier: the unique identifiers in sorted order, shuffled by `seed`,
// dealt round-robin into `folds` folds (so fold sizes differ by at most one identifier, and all
// items of one scenario share a fold).
std::map<std::string, int> group_folds(const std::vector<std::string>& ids, int folds,
                                       std::uint64_t seed);

struct CvResult {
  double mae = 0.0;               // over all items
  std::vector<double> fold_mae;
  Eigen::VectorXd predictions;    // aligned with `examples`
  Examples examples;              // all single-person items (train + dev + test, unmirrored)
};
// K-fold cross-validation grouped by scenario identifier over every single-person item. Each
// fold trains on the other folds (plus mirrors) with early stopping on a group-disjoint 10%
// inner hold-out of them; `ensemble` seeds per fold average their distributions.
// `on_fold(fold, fold_mae)` is called after each fold (progress for long runs).
CvResult cross_validate(const SocNavDataset& ds, const TrainConfig& config, int folds = 10,
                        int ensemble = 1,
                        const std::function<void(int, double)>& on_fold = nullptr);

struct SearchTrial {
  TrainConfig config;  // with the dev-chosen smoothing written in
  double dev_mae = 0.0;
  int best_epoch = 0;
  double seconds = 0.0;
};
// Random search over width/depth, optimiser, lr, momentum, weight decay, SORD metric/scale,
// batch size, then smoothing window/order/score mode, scored on dev. Sorted best first.
struct SearchSpace {
  std::vector<int> fixed_hidden;  // non-empty: do not search width/depth (e.g. the engine's 64x3)
  int seeds_per_trial = 1;        // dev MAE averaged over this many seeds (less selection noise)
};
std::vector<SearchTrial> random_search(const TuningData& data, int trials, std::uint64_t seed,
                                       const SearchSpace& space = {},
                                       const std::function<void(const SearchTrial&, int)>& on_trial = {});

std::string to_command_line(const TrainConfig& config);  // flags for `proxbase train`

// The columns of `examples` whose scene (identifier) occurs in no training item: most dev and
// test items share a scene, rated by another annotator, with a training item, so their MAE
// partly rewards remembering scenes; these are the items a model has never seen.
std::vector<int> unseen_scene_columns(const Examples& examples, const SocNavDataset& ds);

}  // namespace proxbase::learn

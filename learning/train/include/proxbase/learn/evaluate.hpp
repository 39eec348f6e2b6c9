// Evaluation, model selection and hyper-parameter search (not RT).
//
// Every choice (score head, smoothing, stopping epoch, hyper-parameters) is made by
// cross-validation grouped by scene over the training items, and the type keeps the other
// splits out: selection and search take a TuningData, which holds training items only. 37 of
// the 49 test items and most dev items share a scene (rated by another annotator) with a
// training item, so a choice made on dev or test would reward remembering scenes. Only
// cross_validate() and the eval command see dev or test items, and they return figures, never
// choices.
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
  Examples scenes;   // the single-person training items (650), unmirrored
  Examples mirrors;  // mirrors[i] = mirror(scenes[i]): same identifier, so same fold
  Examples train;    // scenes, then mirrors (1300): what a model is trained on
};
TuningData tuning_data(const SocNavDataset& ds);

// Trains the recipe on the training items: with patience 0 on all of them for exactly
// max_epochs epochs; with patience > 0 it stops early on a group-disjoint tenth of the training
// scenes (`holdout_seed` deals them), which it then does not train on.
TrainResult train_on_training_items(const TuningData& data, const TrainConfig& config,
                                    std::uint64_t holdout_seed = 1001);

// Averages the class distributions of one or more models (an ensemble of one is the model),
// then applies the given smoothing and score mode.
Eigen::VectorXd ensemble_scores(const std::vector<proxemics::ModelData>& models, const Eigen::MatrixXd& x_raw,
                                int sg_window, int sg_order, proxemics::ScoreMode mode);

struct SmoothingChoice {
  int sg_window = 1;
  int sg_order = 0;
  proxemics::ScoreMode score_mode = proxemics::ScoreMode::kExpectation;
  double mae = 0.0;  // of the chosen head on the distributions it was chosen on
};
// Picks the Savitzky-Golay window/order (1, 5, ..., 61 x 0..3) and the score head on pooled
// out-of-fold distributions (101 x N, aligned with y); ties keep the simpler filter.
SmoothingChoice choose_smoothing(const Eigen::MatrixXd& distributions, const Eigen::VectorXd& y);

// Fold of every scenario identifier: the unique identifiers in sorted order, shuffled by `seed`,
// dealt round-robin into `folds` folds (so fold sizes differ by at most one identifier, and all
// items of one scenario share a fold).
std::map<std::string, int> group_folds(const std::vector<std::string>& ids, int folds,
                                       std::uint64_t seed);

// Out-of-fold class distributions of the training scenes under grouped k-fold CV: each fold
// trains on the other folds' scenes and their mirrors for config.max_epochs epochs (no early
// stopping) and records the distributions of its own scenes every `checkpoint_every` epochs.
struct OutOfFold {
  std::vector<int> epochs;                     // the checkpoints
  std::vector<Eigen::MatrixXd> distributions;  // per checkpoint, 101 x scenes, pooled over folds
  Eigen::VectorXd y;                           // the scenes' scores
};
OutOfFold out_of_fold(const TuningData& data, const TrainConfig& config, int folds,
                      int checkpoint_every, std::uint64_t fold_seed = 1,
                      const std::function<void(int fold, double seconds)>& on_fold = nullptr);

struct Selection {
  int epochs = 0;                // the stopping epoch, for a fixed-count recipe
  SmoothingChoice smoothing;     // its head; smoothing.mae is the pooled CV MAE
  std::vector<double> mae_by_checkpoint;  // best head per checkpoint (the CV learning curve)
};
// The stopping epoch, window, order and score head that minimise the pooled out-of-fold MAE;
// ties keep the earlier epoch.
Selection select_on_out_of_fold(const OutOfFold& oof);

struct CvResult {
  double mae = 0.0;               // over all items
  std::vector<double> fold_mae;
  Eigen::VectorXd predictions;    // aligned with `examples`
  Examples examples;              // all single-person items (train + dev + test, unmirrored)
};
// The evaluation figure (never a choice): k-fold cross-validation grouped by scenario identifier
// over every single-person item, retraining the recipe per fold on the other folds (plus
// mirrors): a fixed-count recipe (patience 0) trains max_epochs epochs on all of them; with
// patience > 0 it stops early on a group-disjoint 10% inner hold-out of them. `ensemble` seeds
// per fold average their distributions. `on_fold(fold, fold_mae)` reports progress.
CvResult cross_validate(const SocNavDataset& ds, const TrainConfig& config, int folds = 10,
                        int ensemble = 1,
                        const std::function<void(int, double)>& on_fold = nullptr);

struct SearchTrial {
  TrainConfig config;  // with the CV-chosen stopping epoch, smoothing and score head written in
  double cv_mae = 0.0; // pooled out-of-fold MAE over the training scenes
  double seconds = 0.0;
};
struct SearchSpace {
  // Trial 0's recipe, and the prior every trial keeps (the app passes baseline::default_recipe()).
  TrainConfig base{};
  std::vector<int> fixed_hidden;  // non-empty: do not search width/depth (e.g. the engine's 64x3)
  int folds = 5;                  // grouped folds over the training scenes per trial
  int max_epochs = 800;           // horizon of each fold; the stopping epoch is chosen below it
  int checkpoint_every = 20;
  std::uint64_t fold_seed = 1;    // the same folds for every trial, so trials compare fairly
};
// Random search over width/depth, optimiser, lr, momentum, weight decay, SORD metric/scale,
// input noise and batch size; each trial's stopping epoch, smoothing and score head are chosen
// on its out-of-fold distributions. Sorted best first. `on_fold(trial, fold, seconds)` and
// `on_trial` report progress.
std::vector<SearchTrial> random_search(const TuningData& data, int trials, std::uint64_t seed,
                                       const SearchSpace& space = {},
                                       const std::function<void(const SearchTrial&, int)>& on_trial = {},
                                       const std::function<void(int, int, double)>& on_fold = {});

std::string to_command_line(const TrainConfig& config);

// identifier,score,prediction CSV, one row per item (`eval --predictions`, `baseline sfm
// --predictions`): what a blend or a paired comparison of two models is computed from.
void write_predictions_csv(const std::string& path, const Examples& e, const Eigen::VectorXd& prediction);  // flags for `proxbase train`

// The columns of `examples` whose scene (identifier) occurs in no training item: most dev and
// test items share a scene, rated by another annotator, with a training item, so their MAE
// partly rewards remembering scenes; these are the items a model has never seen.
std::vector<int> unseen_scene_columns(const Examples& examples, const SocNavDataset& ds);

}  // namespace proxbase::learn

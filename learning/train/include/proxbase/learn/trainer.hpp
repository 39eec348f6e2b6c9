// Offline trainer (not RT): an MLP over the 14 features with soft ordinal labels (SORD) and the
// KL-divergence loss, on the CPU with Eigen, single thread, deterministic given the seed.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "proxbase/proxemics/model_file.hpp"
#include "proxbase/learn/socnav1.hpp"

namespace proxbase::learn {

// Raw (unnormalised) features and labels of a set of items.
struct Examples {
  Eigen::MatrixXd x;  // kFeatureCount x N
  Eigen::VectorXd y;  // N scores, 0..100
  std::vector<std::string> identifiers;
  int size() const { return static_cast<int>(y.size()); }
};
Examples make_examples(const std::vector<SocNavItem>& items);
Examples select(const Examples& e, const std::vector<int>& columns);
Examples concat(const Examples& a, const Examples& b);  // a's columns, then b's

enum class OptimizerKind { kSgd, kAdamW };
enum class Reduction { kMean, kSum };    // of the per-sample KL over a batch
enum class SordMetric { kAbsolute, kSquared };

// Defaults: the optimiser, decay, batch and SORD of the earlier search (no CV-scored trial beat
// them), with the stopping epoch, smoothing and score head chosen by grouped 5-fold CV over the
// training scenes (`proxbase select`; docs/proxemics.md): the previous default model's recipe,
// and the first 1000 epochs of the current one. The current default, which goes on with the
// social force model as a prior for the head, is baseline::default_recipe() (this library cannot
// fit the social force model: proxbase_baseline sits above it); it reproduces models/default.pxbm.
struct TrainConfig {
  std::vector<int> hidden{64, 64, 64};  // widths of the ReLU hidden layers
  OptimizerKind optimizer = OptimizerKind::kSgd;
  double learning_rate = 0.00378294;
  double momentum = 0.6;                // SGD only (the study: 0.6)
  double beta1 = 0.9;                   // AdamW only
  double beta2 = 0.999;
  double weight_decay = 0.00391814;         // SGD: L2 in the gradient; AdamW: decoupled
  Reduction reduction = Reduction::kMean;
  int batch_size = 32;
  // With patience 0 (the default recipe) there is no early stopping: the network trains exactly
  // max_epochs epochs and keeps the last, a count chosen by grouped cross-validation over the
  // training items (select_on_out_of_fold), so no hold-out set picks the stopping point and the
  // final model sees every training scene. With patience > 0 the held-out set given to
  // train_model stops it (best epoch kept): the older recipes, and cross_validate's inner hold-out.
  int max_epochs = 1000;
  int patience = 0;                     // epochs without a hold-out improvement; 0 = none
  // Gaussian noise (standard deviation, in standardised feature units) added to each batch's
  // inputs: an augmentation against memorising the few hundred training scenes.
  double input_noise = 0.0;
  // Weight averaging (SWA): from this epoch on, the model is the running mean of the weights
  // after each epoch (the epoch hook and the result see the mean); 0 = off, the last weights.
  // A mean of the points SGD visits at a constant rate lies nearer the middle of the flat
  // region they wander in than any one of them.
  int average_from_epoch = 0;
  // Distillation: first train `teachers` networks on the same items (this recipe without the
  // prior, seeds seed + 1..teachers), then train this one towards teacher_weight x their mean class
  // distribution + (1 - teacher_weight) x the SORD targets. 0 = plain SORD targets.
  int teachers = 0;
  double teacher_weight = 0.5;
  // Prior: fitted on the training items it is given, it returns a score (0..100) for each of
  // them; the targets become prior_weight x SORD(prior score) + (1 - prior_weight) x SORD(label).
  // The social-force baseline (baseline::social_force_prior) is such a prior: a six-parameter
  // model that generalises across scenes pulls the network's noisy labels towards a smooth
  // function of distance and bearing. Empty or weight 0 = plain SORD targets.
  std::function<Eigen::VectorXd(const Examples& train)> prior;
  double prior_weight = 0.0;
  // The prior's targets apply from this epoch on (0 = from the first); with prior_head_only only
  // the last hidden layer and the output layer learn from then on, the layers before them stay
  // what the labels made them.
  int prior_from_epoch = 0;
  bool prior_head_only = false;
  // Inputs the network may read: a feature left out is zero after standardisation in training and
  // has a zero column in the first layer's weights, so the model file (and the engine) keep the
  // 14 inputs and simply ignore it. The room's eight wall distances and its area pin a scene down
  // almost uniquely, which lets a network remember scenes (and their raters) rather than learn
  // what carries over to a room it has not seen. Empty = all features.
  std::vector<int> features;
  SordMetric sord_metric = SordMetric::kSquared;
  double sord_scale = 0.00573098;           // phi(y, k) = scale * |y - k| (or (y - k)^2)
  int sg_window = 15;                   // Savitzky-Golay smoothing written into the model
  int sg_order = 2;
  proxemics::ScoreMode score_mode = proxemics::ScoreMode::kArgmax;
  std::uint64_t seed = 1;
  bool verbose = false;

  bool uses_feature(int f) const;
  std::string feature_list() const;  // "hr_dist,hr_sin,..." of `features` (empty = all)
  static TrainConfig study();  // SGD, momentum 0.6, lr 0.5e-3, wd 1e-1, SG 61/1, sum reduction
  std::string describe() const;
};

// SORD targets, kScoreClasses x N: p_k proportional to exp(-phi(y, k)), each column sums to 1.
Eigen::MatrixXd sord_labels(const Eigen::VectorXd& y, SordMetric metric, double scale);

struct MlpGradients {
  std::vector<Eigen::MatrixXd> dw;
  std::vector<Eigen::VectorXd> db;
};

class Mlp {
 public:
  Mlp() = default;
  Mlp(int inputs, const std::vector<int>& hidden, int outputs, std::uint64_t seed);  // He init

  Eigen::MatrixXd logits(const Eigen::MatrixXd& x) const;         // x: normalised features
  Eigen::MatrixXd distributions(const Eigen::MatrixXd& x) const;  // softmax of logits
  // KL(target || softmax(logits)) reduced over the batch; fills the analytical gradient.
  double loss_and_gradient(const Eigen::MatrixXd& x, const Eigen::MatrixXd& target,
                           Reduction reduction, MlpGradients& grad) const;
  double loss(const Eigen::MatrixXd& x, const Eigen::MatrixXd& target, Reduction reduction) const;

  std::vector<Eigen::MatrixXd> w;  // out x in
  std::vector<Eigen::VectorXd> b;
};

struct Standardiser {
  Eigen::VectorXd mean;
  Eigen::VectorXd std;
  static Standardiser fit(const Eigen::MatrixXd& x);  // std floored at 1e-6
  Eigen::MatrixXd apply(const Eigen::MatrixXd& x) const;
};

struct TrainResult {
  proxemics::ModelData model;
  Mlp network;
  Standardiser standardiser;
  int best_epoch = 0;
  int epochs_run = 0;
  double dev_mae = 0.0;  // on the hold-out at best_epoch, with the config's smoothing and score mode
  double seconds = 0.0;  // wall-clock
};

// Called after every epoch with the current network (out-of-fold checkpoints for selection).
using EpochHook = std::function<void(int epoch, const Mlp& net, const Standardiser& standardiser)>;

// `holdout` drives early stopping only (patience > 0) and is otherwise only scored; it is a
// group-disjoint part of the training items, never dev or test (see evaluate.hpp).
TrainResult train_model(const Examples& train, const Examples& holdout, const TrainConfig& config,
                        const EpochHook& on_epoch = {});

proxemics::ModelData to_model_data(const Mlp& net, const Standardiser& s, const TrainConfig& config);

// Class distributions of a stored model (float weights, as the engine has them), 101 x N.
Eigen::MatrixXd model_distributions(const proxemics::ModelData& model, const Eigen::MatrixXd& x_raw);
// Scores after the model's (or the given) Savitzky-Golay smoothing and score mode.
Eigen::VectorXd scores_from_distributions(const Eigen::MatrixXd& p, int sg_window, int sg_order,
                                          proxemics::ScoreMode mode);
Eigen::VectorXd model_scores(const proxemics::ModelData& model, const Eigen::MatrixXd& x_raw);
double mean_absolute_error(const Eigen::VectorXd& prediction, const Eigen::VectorXd& truth);

}  // namespace proxbase::learn

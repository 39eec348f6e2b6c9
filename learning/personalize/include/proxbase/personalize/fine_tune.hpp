// On-robot fine-tuning of the model's last layers (docs/design.md §6; the study's §IV-A trains the
// output layer alone): the layers before them are frozen, so their activations of the training
// examples are computed once, and the trained layers (trained_layers, the last three by default)
// learn on them by backpropagation with SORD targets and the KL loss.
//
// SORD targets (Diaz & Marathe 2019): t_k ∝ exp(-phi(y, k)), phi(y, k) = (k - y)^2 / (2 w^2),
// k = 0..100, w = sord_width (score points). KL(t || softmax(z)) has gradient softmax(z) - t
// in the logits. Optimiser: SGD with momentum (PyTorch convention, v = mu v + g; W -= lr v),
// mini-batches, loss SUMMED over the batch (docs/design.md §5: the study's recipe behaves that way).
// Loss: each example's KL term is multiplied by its weight (LabelledExample::weight).
// Validation: after every epoch the validation metric (select_by: the score MAE, with the
// smoothing and score mode of the model file, or the 50-crossing error) on the validation
// examples; the epoch with the lowest value is kept (epoch 0 = the base model, so fine-tuning
// never returns a model worse on validation than it started).
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "proxbase/personalize/labels.hpp"
#include "proxbase/proxemics/model_file.hpp"

namespace proxbase::personalize {

// What "best on validation" means when keeping an epoch (and, in the study, a learning rate).
enum class ValidationMetric : std::uint8_t {
  kScoreMae,  // mean |score - label| over the validation examples (the study's)
  kCrossing,  // mean |model's 50-crossing - d*| over the validation trials, cm (see below)
};

// The learning-rate grid the robot's personalisation searches (one fine-tune per rate, the best
// on validation kept). Three rates: the six-rate grid {5e-5 … 3e-2} chose among these and gave the
// same errors, at twice the time (docs/personalization.md).
inline const std::vector<double>& default_learning_rates() {
  static const std::vector<double> rates = {1e-3, 3e-3, 1e-2};
  return rates;
}

struct FineTuneOptions {
  int epochs = 50;              // the study's
  double learning_rate = 5e-5;  // the study's
  // When not empty: fine-tune once per learning rate and keep the run with the lowest
  // validation objective (select_by); learning_rate is then ignored.
  std::vector<double> learning_rates;
  double momentum = 0.6;        // the study's training momentum
  int batch_size = 32;
  double weight_decay = 0.0;
  double sord_width = 7.0710678;  // score points; = learn::TrainConfig sord_scale 0.01 (squared)
  bool keep_best_on_validation = true;
  ValidationMetric select_by = ValidationMetric::kScoreMae;
  // How many of the model's last layers learn, counted from the output layer (the others stay
  // frozen): 1 = the output layer alone (the study's recipe), 2 = and the last hidden layer, up to
  // every layer. 3 (the two last hidden layers and the output layer) by default: median comfort
  // error at 18 RS trials 8.1 / 7.9 cm (1), 4.2 / 4.3 (2), 3.1 / 3.2 (3), 3.9 / 3.8 (4) on the
  // study's and a held-out population (docs/personalization.md, "The default path").
  int trained_layers = 3;
  std::uint64_t seed = 0;       // mini-batch shuffling
  std::uint32_t new_model_version_id = 0;  // 0 = base's model_version_id + 1
  // The robot's acceptance check for a model ("" = accepted, else why not): on the robot, the
  // daemon's plausibility gate with its configuration (daemon::model_gate). An epoch is kept
  // only when its model passes, so fine-tuning never hands the daemon a model its hot swap
  // would refuse (the person would silently get the general model). Checked only for an epoch
  // that would be kept, i.e. one better on validation. Empty = no check (unit tests, tools
  // without a robot configuration).
  std::function<std::string(const proxemics::ModelData&)> gate;
  // When the gate refused an epoch better than every accepted one: bisect the segment between
  // the accepted best and it (gate_line_search_steps gate checks) and keep the farthest point the
  // gate accepts if it is better on validation (fine_tune.cpp).
  bool gate_line_search = true;
  int gate_line_search_steps = 6;
};

struct FineTuneReport {
  int train_examples = 0;
  int validation_examples = 0;
  double train_mae_before = 0, train_mae_after = 0;  // score points
  double validation_mae_before = 0, validation_mae_after = 0;
  // Mean |50-crossing - d*| over the validation trials, cm (NaN without validation examples).
  double validation_crossing_cm_before = 0, validation_crossing_cm_after = 0;
  // The metric select_by names, before / after (what the best epoch minimises).
  double validation_objective_before = 0, validation_objective_after = 0;
  double learning_rate = 0;
  int best_epoch = 0;                    // 0 = the base model was kept
  int gate_refusals = 0;                 // better epochs the gate refused (options.gate)
  std::string gate_refusal;              // the gate's reason for the last of them
  double gate_blend = 0;                 // > 0: the kept weights lie this far towards a refused epoch
  std::vector<double> validation_mae;    // per epoch, [0] = before
  double seconds = 0;                    // wall time of the whole call
};

struct FineTuneResult {
  proxemics::ModelData model;
  FineTuneReport report;
};

// Throws std::invalid_argument on an empty training set or a malformed model.
FineTuneResult fine_tune_model(const proxemics::ModelData& base,
                               const std::vector<LabelledExample>& train,
                               const std::vector<LabelledExample>& validation,
                               const FineTuneOptions& options = {});

// Fine-tunes once per candidate learning rate (empty: options.learning_rate alone); keeps the run
// with the lowest validation objective (options.select_by: the score MAE by default).
FineTuneResult fine_tune_selecting_learning_rate(const proxemics::ModelData& base,
                                                 const std::vector<LabelledExample>& train,
                                                 const std::vector<LabelledExample>& validation,
                                                 FineTuneOptions options,
                                                 const std::vector<double>& learning_rates);

std::vector<float> sord_target(float score, double width);  // kScoreClasses entries, sums to 1
// The crossing metric: per trial (examples grouped by trial_id), walking its labelled points from
// far to near, the first place the predicted score falls below 50, linearly interpolated between
// the two points around it (the nearest point when it never does, the farthest when it starts
// below), against the trial's stop d*; the mean absolute difference over trials, in cm. The
// comfort predictor walks the same way (on a 1 cm grid, threshold tau = 50 by default).
double mean_crossing_error_cm(const std::vector<float>& predicted,
                              const std::vector<LabelledExample>& examples);
std::string to_json(const FineTuneReport& report);
double mean_absolute_error(const std::vector<float>& predicted,
                           const std::vector<LabelledExample>& examples);

}  // namespace proxbase::personalize

// On-robot fine-tuning of the output layer only (DESIGN §6, the study's §IV-A): every hidden
// layer is frozen, so the penultimate activations of the training examples are computed once and
// the output layer (logits = W h + b) is trained on them with SORD targets and the KL loss.
//
// SORD targets (Diaz & Marathe 2019): t_k ∝ exp(-phi(y, k)), phi(y, k) = (k - y)^2 / (2 w^2),
// k = 0..100, w = sord_width (score points). KL(t || softmax(z)) has gradient softmax(z) - t
// in the logits. Optimiser: SGD with momentum (PyTorch convention, v = mu v + g; W -= lr v),
// mini-batches, loss SUMMED over the batch (DESIGN §5: the study's recipe behaves that way).
// Validation: after every epoch the MAE of the scores (smoothing and score mode of the model
// file) on the validation examples; the epoch with the lowest validation MAE is kept (epoch 0 =
// the base model, so fine-tuning never returns a model worse on validation than it started).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "proxbase/personalize/labels.hpp"
#include "proxbase/proxemics/model_file.hpp"

namespace proxbase::personalize {

struct FineTuneOptions {
  int epochs = 50;              // the study's
  double learning_rate = 5e-5;  // the study's
  double momentum = 0.6;        // the study's training momentum
  int batch_size = 32;
  double weight_decay = 0.0;
  double sord_width = 7.0710678;  // score points; = learn::TrainConfig sord_scale 0.01 (squared)
  bool keep_best_on_validation = true;
  std::uint64_t seed = 0;       // mini-batch shuffling
  std::uint32_t new_model_version_id = 0;  // 0 = base's model_version_id + 1
};

struct FineTuneReport {
  int train_examples = 0;
  int validation_examples = 0;
  double train_mae_before = 0, train_mae_after = 0;  // score points
  double validation_mae_before = 0, validation_mae_after = 0;
  double learning_rate = 0;
  int best_epoch = 0;                    // 0 = the base model was kept
  std::vector<double> validation_mae;    // per epoch, [0] = before
  double seconds = 0;                    // wall time of the whole call
};

struct FineTuneResult {
  proxemics::ModelData model;
  FineTuneReport report;
};

// Throws std::invalid_argument on an empty training set or a malformed model.
FineTuneResult fine_tune_output_layer(const proxemics::ModelData& base,
                                      const std::vector<LabelledExample>& train,
                                      const std::vector<LabelledExample>& validation,
                                      const FineTuneOptions& options = {});

std::vector<float> sord_target(float score, double width);  // kScoreClasses entries, sums to 1
std::string to_json(const FineTuneReport& report);
double mean_absolute_error(const std::vector<float>& predicted,
                           const std::vector<LabelledExample>& examples);

}  // namespace proxbase::personalize

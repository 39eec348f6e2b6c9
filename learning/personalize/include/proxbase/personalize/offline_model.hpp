// Off-line (non-RT) evaluation of a ModelData with Eigen, for fine-tuning and evaluation: any
// layer shapes (tests use small networks), batched. The same arithmetic as the RT engine: input
// standardisation, ReLU hidden layers, softmax, Savitzky-Golay smoothing of the distribution
// (proxemics::SavitzkyGolay, the shared implementation) and proxemics::score_from_distribution.
#pragma once

#include <Eigen/Dense>
#include <memory>
#include <string>
#include <vector>

#include "proxbase/proxemics/comfort_predictor.hpp"
#include "proxbase/proxemics/engine.hpp"
#include "proxbase/proxemics/features.hpp"
#include "proxbase/proxemics/model_file.hpp"
#include "proxbase/proxemics/savitzky_golay.hpp"

namespace proxbase::personalize {

using RowMatrix = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

class OfflineModel {
 public:
  explicit OfflineModel(proxemics::ModelData model);  // throws std::invalid_argument on bad shapes

  const proxemics::ModelData& data() const { return model_; }
  // The RT engine holding the same model, when the model has the engine's (deployed) shape;
  // null otherwise (small test networks), with the reason in engine_error().
  const proxemics::DefaultEngine* engine() const { return engine_.get(); }
  const std::string& engine_error() const { return engine_error_; }

  // Rows = examples. Standardised inputs -> activations before the output layer (N x h).
  RowMatrix penultimate(const std::vector<proxemics::FeatureVector>& features) const;
  // Activations after the first `layers` layers (0 = the standardised inputs).
  RowMatrix hidden(const std::vector<proxemics::FeatureVector>& features, int layers) const;
  // Output-layer logits -> scores (smoothing and score mode of the model file).
  std::vector<float> scores_from_logits(const RowMatrix& logits) const;
  std::vector<float> scores(const std::vector<proxemics::FeatureVector>& features) const;
  float score(const proxemics::FeatureVector& features) const;

 private:
  proxemics::ModelData model_;
  proxemics::SavitzkyGolay sg_;
  std::shared_ptr<const proxemics::DefaultEngine> engine_;  // shared: copies stay cheap
  std::string engine_error_;
};

// One layer of a model as Eigen (weights out x in, bias out).
RowMatrix layer_weights(const proxemics::LayerData& layer);
Eigen::VectorXf layer_bias(const proxemics::LayerData& layer);

// Comfort distance along a ray (docs/design.md §5), by the robot's own rules: the evaluation runs
// proxemics::ComfortPredictor (candidates far to near, one batched engine call, moving average
// along d, the nearest distance still >= tau reached without crossing an uncomfortable zone) on a
// proxemics::DefaultEngine loaded from the model. So an offline figure is what the robot would
// do with that model file; there is no second comfort-distance search here.
// The options are the predictor's configuration (the same defaults as the robot's).
using ComfortOptions = proxemics::ComfortConfig;

// The predictor's result on one ray. Throws std::invalid_argument when the model is not the
// deployed shape (the engine runs the 14-64-64-64-101 network only) or the options are refused.
proxemics::ComfortResult comfort_result(const OfflineModel& model, const proxemics::Scene& base,
                                        double bearing_rad, const ComfortOptions& options = {});

// comfort_result's distance: far_m when the ray is uncomfortable already at its far end (the
// predictor's conservative answer), NaN when no distance exists (no in-room candidate, person
// outside the room, non-finite input or output).
double comfort_distance(const OfflineModel& model, const proxemics::Scene& base,
                        double bearing_rad, const ComfortOptions& options = {});

}  // namespace proxbase::personalize

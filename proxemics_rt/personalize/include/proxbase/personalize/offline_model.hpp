// Off-line (non-RT) evaluation of a ModelData with Eigen, for fine-tuning and evaluation: any
// layer shapes (tests use small networks), batched. The same arithmetic as the RT engine: input
// standardisation, ReLU hidden layers, softmax, Savitzky-Golay smoothing of the distribution
// (proxemics::SavitzkyGolay, the shared implementation) and proxemics::score_from_distribution.
#pragma once

#include <Eigen/Dense>
#include <vector>

#include "proxbase/proxemics/features.hpp"
#include "proxbase/proxemics/model_file.hpp"
#include "proxbase/proxemics/savitzky_golay.hpp"

namespace proxbase::personalize {

using RowMatrix = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

class OfflineModel {
 public:
  explicit OfflineModel(proxemics::ModelData model);  // throws std::invalid_argument on bad shapes

  const proxemics::ModelData& data() const { return model_; }

  // Rows = examples. Standardised inputs -> activations before the output layer (N x h).
  RowMatrix penultimate(const std::vector<proxemics::FeatureVector>& features) const;
  // Output-layer logits -> scores (smoothing and score mode of the model file).
  std::vector<float> scores_from_logits(const RowMatrix& logits) const;
  std::vector<float> scores(const std::vector<proxemics::FeatureVector>& features) const;
  float score(const proxemics::FeatureVector& features) const;

 private:
  proxemics::ModelData model_;
  proxemics::SavitzkyGolay sg_;
};

// Output layer of a model as Eigen (weights out x in, bias out).
RowMatrix output_weights(const proxemics::ModelData& model);
Eigen::VectorXf output_bias(const proxemics::ModelData& model);

// Comfort distance along a ray (DESIGN §5): scores at candidate distances from far to near, the
// curve smoothed with a centred moving average (smooth_m wide), and the nearest distance at
// which the score is still >= tau, walking in from the far end. The far end itself when the
// score there is already below tau; the near end when the score never drops below tau.
struct ComfortOptions {
  double near_m = 0.25;
  double far_m = 2.5;
  double step_m = 0.01;
  double smooth_m = 0.05;
  float tau = 50.0f;
};
double comfort_distance(const OfflineModel& model, const proxemics::Scene& base,
                        double bearing_rad, const ComfortOptions& options = {});

}  // namespace proxbase::personalize

#include "proxbase/personalize/offline_model.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>


namespace proxbase::personalize {

namespace pr = proxbase::proxemics;

namespace {
Eigen::Map<const RowMatrix> weights_of(const pr::LayerData& layer) {
  return Eigen::Map<const RowMatrix>(layer.weight.data(), layer.out, layer.in);
}
}  // namespace

RowMatrix layer_weights(const pr::LayerData& layer) { return weights_of(layer); }

Eigen::VectorXf layer_bias(const pr::LayerData& layer) {
  return Eigen::Map<const Eigen::VectorXf>(layer.bias.data(), static_cast<Eigen::Index>(layer.bias.size()));
}

OfflineModel::OfflineModel(pr::ModelData model) : model_(std::move(model)) {
  if (model_.layers.empty()) throw std::invalid_argument("OfflineModel: model has no layers");
  int in = pr::kFeatureCount;
  for (const auto& l : model_.layers) {
    if (l.in != in || l.weight.size() != static_cast<std::size_t>(l.in) * l.out ||
        l.bias.size() != static_cast<std::size_t>(l.out))
      throw std::invalid_argument("OfflineModel: layer chain broken");
    in = l.out;
  }
  if (in != pr::kScoreClasses) throw std::invalid_argument("OfflineModel: output is not 101");
  std::string error;
  if (!sg_.configure(model_.sg_window, model_.sg_order, &error))
    throw std::invalid_argument("OfflineModel: " + error);
  auto engine = std::make_shared<pr::DefaultEngine>();
  if (engine->load(model_, &engine_error_)) engine_ = std::move(engine);
}

RowMatrix OfflineModel::penultimate(const std::vector<pr::FeatureVector>& features) const {
  return hidden(features, static_cast<int>(model_.layers.size()) - 1);
}

RowMatrix OfflineModel::hidden(const std::vector<pr::FeatureVector>& features, int layers) const {
  if (layers < 0 || layers >= static_cast<int>(model_.layers.size()))
    throw std::invalid_argument("OfflineModel::hidden: layer count out of range");
  const auto n = static_cast<Eigen::Index>(features.size());
  RowMatrix x(n, pr::kFeatureCount);
  for (Eigen::Index i = 0; i < n; ++i)
    for (int f = 0; f < pr::kFeatureCount; ++f)
      x(i, f) = (features[static_cast<std::size_t>(i)][static_cast<std::size_t>(f)] -
                 model_.feature_mean[static_cast<std::size_t>(f)]) /
                model_.feature_std[static_cast<std::size_t>(f)];
  for (std::size_t k = 0; k < static_cast<std::size_t>(layers); ++k) {
    const auto& l = model_.layers[k];
    const Eigen::Map<const Eigen::RowVectorXf> b(l.bias.data(), l.out);
    RowMatrix y = x * weights_of(l).transpose();
    y.rowwise() += b;
    if (l.activation == pr::Activation::kRelu) y = y.cwiseMax(0.0f);
    x = std::move(y);
  }
  return x;
}

std::vector<float> OfflineModel::scores_from_logits(const RowMatrix& logits) const {
  std::vector<float> out(static_cast<std::size_t>(logits.rows()));
  std::array<float, pr::kScoreClasses> p{};
  for (Eigen::Index i = 0; i < logits.rows(); ++i) {
    const float mx = logits.row(i).maxCoeff();
    float sum = 0;
    for (int k = 0; k < pr::kScoreClasses; ++k) {
      p[static_cast<std::size_t>(k)] = std::exp(logits(i, k) - mx);
      sum += p[static_cast<std::size_t>(k)];
    }
    for (float& v : p) v /= sum;
    sg_.apply(p.data(), p.data(), pr::kScoreClasses);
    out[static_cast<std::size_t>(i)] = pr::score_from_distribution(p, model_.score_mode);
  }
  return out;
}

std::vector<float> OfflineModel::scores(const std::vector<pr::FeatureVector>& features) const {
  const RowMatrix h = penultimate(features);
  RowMatrix logits = h * weights_of(model_.layers.back()).transpose();
  logits.rowwise() += layer_bias(model_.layers.back()).transpose();
  return scores_from_logits(logits);
}

float OfflineModel::score(const pr::FeatureVector& features) const {
  return scores(std::vector<pr::FeatureVector>{features}).front();
}

pr::ComfortResult comfort_result(const OfflineModel& model, const pr::Scene& base,
                                 double bearing_rad, const ComfortOptions& options) {
  if (model.engine() == nullptr)
    throw std::invalid_argument("comfort distance: " + model.engine_error());
  // The predictor owns ~40 kB of scratch buffers: on the heap, one per call (non-RT here).
  auto predictor = std::make_unique<pr::ComfortPredictor>();
  std::string error;
  if (!predictor->configure(options, &error))
    throw std::invalid_argument("comfort distance: " + error);
  return predictor->comfort_distance(*model.engine(), base.person, base.person_orientation,
                                     base.room, bearing_rad);
}

double comfort_distance(const OfflineModel& model, const pr::Scene& base, double bearing_rad,
                        const ComfortOptions& options) {
  const auto r = comfort_result(model, base, bearing_rad, options);
  if (r.flag == pr::ComfortFlag::kOk || r.flag == pr::ComfortFlag::kNeverComfortable)
    return r.distance_m;
  return std::numeric_limits<double>::quiet_NaN();
}

}  // namespace proxbase::personalize

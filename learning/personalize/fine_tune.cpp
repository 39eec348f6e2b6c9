#include "proxbase/personalize/fine_tune.hpp"

#include <algorithm>
#include <chrono>
#include <limits>
#include <map>
#include <cmath>
#include <nlohmann/json.hpp>
#include <numeric>
#include <optional>
#include <random>
#include <stdexcept>

#include "proxbase/personalize/offline_model.hpp"

namespace proxbase::personalize {

namespace pr = proxbase::proxemics;

std::vector<float> sord_target(float score, double width) {
  std::vector<float> t(pr::kScoreClasses);
  double sum = 0;
  for (int k = 0; k < pr::kScoreClasses; ++k) {
    const double z = (static_cast<double>(k) - score) / width;
    t[static_cast<std::size_t>(k)] = static_cast<float>(std::exp(-0.5 * z * z));
    sum += t[static_cast<std::size_t>(k)];
  }
  for (float& v : t) v = static_cast<float>(v / sum);
  return t;
}

double mean_absolute_error(const std::vector<float>& predicted,
                           const std::vector<LabelledExample>& examples) {
  if (examples.empty()) return 0.0;
  double sum = 0;
  for (std::size_t i = 0; i < examples.size(); ++i)
    sum += std::abs(static_cast<double>(predicted[i]) - examples[i].score);
  return sum / static_cast<double>(examples.size());
}

double mean_crossing_error_cm(const std::vector<float>& predicted,
                              const std::vector<LabelledExample>& examples) {
  std::map<std::int64_t, std::vector<std::size_t>> trials;
  for (std::size_t i = 0; i < examples.size(); ++i) trials[examples[i].trial_id].push_back(i);
  if (trials.empty()) return std::numeric_limits<double>::quiet_NaN();
  double sum = 0;
  for (auto& [id, idx] : trials) {
    std::sort(idx.begin(), idx.end(), [&](std::size_t a, std::size_t b) {
      return examples[a].distance_m > examples[b].distance_m;  // far to near
    });
    constexpr float kMid = 50.0f;
    double crossing = examples[idx.back()].distance_m;  // never below: the nearest point
    for (std::size_t k = 0; k < idx.size(); ++k) {
      const float s = predicted[idx[k]];
      if (s >= kMid) continue;
      if (k == 0) {
        crossing = examples[idx[0]].distance_m;
      } else {
        const double d0 = examples[idx[k - 1]].distance_m, d1 = examples[idx[k]].distance_m;
        const double s0 = predicted[idx[k - 1]];
        crossing = d0 + (d1 - d0) * (s0 - kMid) / (s0 - s);
      }
      break;
    }
    sum += std::abs(crossing - examples[idx.front()].stop_distance_m);
  }
  return 100.0 * sum / static_cast<double>(trials.size());
}

namespace {

std::vector<pr::FeatureVector> features_of(const std::vector<LabelledExample>& e) {
  std::vector<pr::FeatureVector> f;
  f.reserve(e.size());
  for (const auto& x : e) f.push_back(x.features);
  return f;
}

double objective(ValidationMetric metric, const std::vector<float>& predicted,
                 const std::vector<LabelledExample>& examples) {
  return metric == ValidationMetric::kCrossing ? mean_crossing_error_cm(predicted, examples)
                                               : mean_absolute_error(predicted, examples);
}

// The trained layers (the last `count` of the model): weights and biases, and the forward and
// backward passes over the frozen layers' activations.
struct Trained {
  std::vector<RowMatrix> w;        // out x in, per trained layer, first to last
  std::vector<Eigen::VectorXf> b;  // out

  Trained lerp(const Trained& to, float t) const {
    Trained r = *this;
    for (std::size_t j = 0; j < w.size(); ++j) {
      r.w[j] += t * (to.w[j] - w[j]);
      r.b[j] += t * (to.b[j] - b[j]);
    }
    return r;
  }
};

class TrainedLayers {
 public:
  TrainedLayers(const pr::ModelData& base, int count) : base_(base), first_(static_cast<int>(base.layers.size()) - count) {
    for (int k = first_; k < static_cast<int>(base.layers.size()); ++k) {
      const auto& l = base.layers[static_cast<std::size_t>(k)];
      start_.w.push_back(layer_weights(l));
      start_.b.push_back(layer_bias(l));
      relu_.push_back(l.activation == pr::Activation::kRelu);
    }
  }
  int frozen() const { return first_; }
  const Trained& start() const { return start_; }

  // Activations: x[0] = the frozen layers' output a, x[j + 1] = trained layer j's output (the last
  // is the logits).
  std::vector<RowMatrix> forward(const Trained& p, const RowMatrix& a) const {
    std::vector<RowMatrix> x{a};
    for (std::size_t j = 0; j < p.w.size(); ++j) {
      RowMatrix y = x.back() * p.w[j].transpose();
      y.rowwise() += p.b[j].transpose();
      if (relu_[j]) y = y.cwiseMax(0.0f);
      x.push_back(std::move(y));
    }
    return x;
  }
  RowMatrix logits(const Trained& p, const RowMatrix& a) const { return std::move(forward(p, a).back()); }

  // Gradients of the loss whose gradient in the logits is g (rows = examples), summed over them,
  // plus weight decay wd.
  Trained backward(const Trained& p, const std::vector<RowMatrix>& x, RowMatrix g, float wd) const {
    Trained d = p;
    for (std::size_t j = p.w.size(); j-- > 0;) {
      d.w[j] = g.transpose() * x[j] + wd * p.w[j];
      d.b[j] = g.colwise().sum().transpose();
      if (j == 0) break;
      g = g * p.w[j];
      if (relu_[j - 1]) g = g.cwiseProduct(RowMatrix((x[j].array() > 0.0f).cast<float>()));
    }
    return d;
  }

  pr::ModelData model(const Trained& p) const {
    pr::ModelData m = base_;
    for (std::size_t j = 0; j < p.w.size(); ++j) {
      auto& l = m.layers[static_cast<std::size_t>(first_) + j];
      std::copy(p.w[j].data(), p.w[j].data() + p.w[j].size(), l.weight.begin());
      std::copy(p.b[j].data(), p.b[j].data() + p.b[j].size(), l.bias.begin());
    }
    return m;
  }

 private:
  const pr::ModelData& base_;
  int first_;
  Trained start_;
  std::vector<bool> relu_;
};

FineTuneResult fine_tune_one(const pr::ModelData& base, const std::vector<LabelledExample>& train,
                             const std::vector<LabelledExample>& validation,
                             const FineTuneOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  if (train.empty()) throw std::invalid_argument("fine_tune_model: no training examples");
  if (options.batch_size < 1 || options.epochs < 0)
    throw std::invalid_argument("fine_tune_model: bad batch size or epochs");
  const OfflineModel model(base);
  const int layers = static_cast<int>(base.layers.size());
  if (options.trained_layers < 1 || options.trained_layers > layers)
    throw std::invalid_argument("fine_tune_model: trained_layers must be 1.." + std::to_string(layers));
  const TrainedLayers net(base, options.trained_layers);
  // Frozen layers: their activations are computed once.
  const RowMatrix a_train = model.hidden(features_of(train), net.frozen());
  const RowMatrix a_val = model.hidden(features_of(validation), net.frozen());
  auto scores = [&](const Trained& p, const RowMatrix& a) -> std::vector<float> {
    if (a.rows() == 0) return {};
    return model.scores_from_logits(net.logits(p, a));
  };
  const auto n = static_cast<Eigen::Index>(train.size());
  RowMatrix targets(n, pr::kScoreClasses);
  Eigen::VectorXf weights(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    weights(i) = train[static_cast<std::size_t>(i)].weight;
    const auto t = sord_target(train[static_cast<std::size_t>(i)].score, options.sord_width);
    for (int k = 0; k < pr::kScoreClasses; ++k) targets(i, k) = t[static_cast<std::size_t>(k)];
  }

  Trained p = net.start();  // the weights being trained
  Trained v = p;            // their momentum
  for (std::size_t j = 0; j < v.w.size(); ++j) {
    v.w[j].setZero();
    v.b[j].setZero();
  }
  Trained kept = p;
  // The best epoch the gate refused (better on validation than every accepted one so far).
  double refused_value = std::numeric_limits<double>::infinity();
  Trained refused;

  FineTuneReport report;
  report.train_examples = static_cast<int>(train.size());
  report.validation_examples = static_cast<int>(validation.size());
  report.learning_rate = options.learning_rate;
  // Without validation examples the training set stands in for them.
  const bool own_val = !validation.empty();
  const RowMatrix& a_sel = own_val ? a_val : a_train;
  const std::vector<LabelledExample>& sel = own_val ? validation : train;
  report.train_mae_before = mean_absolute_error(scores(p, a_train), train);
  {
    const auto s = scores(p, a_val);
    report.validation_mae_before = mean_absolute_error(s, validation);
    report.validation_crossing_cm_before = mean_crossing_error_cm(s, validation);
  }
  report.validation_objective_before = objective(options.select_by, scores(p, a_sel), sel);
  report.validation_mae.push_back(report.validation_mae_before);
  double best = report.validation_objective_before;

  std::mt19937_64 rng(options.seed);
  std::vector<Eigen::Index> order(static_cast<std::size_t>(n));
  std::iota(order.begin(), order.end(), Eigen::Index{0});
  const auto lr = static_cast<float>(options.learning_rate);
  const auto mu = static_cast<float>(options.momentum);
  const auto wd = static_cast<float>(options.weight_decay);
  for (int epoch = 1; epoch <= options.epochs; ++epoch) {
    std::shuffle(order.begin(), order.end(), rng);
    for (Eigen::Index s = 0; s < n; s += options.batch_size) {
      const Eigen::Index m = std::min<Eigen::Index>(options.batch_size, n - s);
      RowMatrix ab(m, a_train.cols()), tb(m, pr::kScoreClasses);
      Eigen::VectorXf wb(m);
      for (Eigen::Index r = 0; r < m; ++r) {
        ab.row(r) = a_train.row(order[static_cast<std::size_t>(s + r)]);
        tb.row(r) = targets.row(order[static_cast<std::size_t>(s + r)]);
        wb(r) = weights(order[static_cast<std::size_t>(s + r)]);
      }
      const std::vector<RowMatrix> x = net.forward(p, ab);
      RowMatrix g = x.back();  // logits, then softmax - target
      for (Eigen::Index r = 0; r < m; ++r) {
        g.row(r).array() -= g.row(r).maxCoeff();
        g.row(r) = g.row(r).array().exp().matrix();
        g.row(r) /= g.row(r).sum();
      }
      g -= tb;
      g = wb.asDiagonal() * g;  // weighted KL: each row's gradient scaled by its weight
      const Trained d = net.backward(p, x, std::move(g), wd);  // summed over the batch
      for (std::size_t j = 0; j < p.w.size(); ++j) {
        v.w[j] = mu * v.w[j] + d.w[j];
        v.b[j] = mu * v.b[j] + d.b[j];
        p.w[j] -= lr * v.w[j];
        p.b[j] -= lr * v.b[j];
      }
    }
    const auto s = scores(p, a_sel);
    report.validation_mae.push_back(mean_absolute_error(s, sel));
    const double value = objective(options.select_by, s, sel);
    if (!options.keep_best_on_validation || value < best) {
      if (options.gate) {
        std::string why = options.gate(net.model(p));
        if (!why.empty()) {
          ++report.gate_refusals;
          report.gate_refusal = std::move(why);
          if (value < refused_value) {
            refused_value = value;
            refused = p;
          }
          continue;
        }
      }
      best = value;
      kept = p;
      report.best_epoch = epoch;
    }
  }

  // Gate line search: when the gate refused a better epoch, the weights on the segment from the
  // accepted best (t = 0) to it (t = 1) are tried; the farthest one the gate still accepts (by
  // bisection) replaces the accepted best if it is better on validation. A person whose stops
  // lie below the gate's minimum at some bearings thus keeps the rest of the fit, with the
  // refused bearings held at the gate's limit, instead of falling back to an epoch that fits
  // every bearing worse. The gate decides every candidate, so nothing it refuses is kept.
  if (options.gate && options.gate_line_search && refused_value < best) {
    float lo = 0.0f, hi = 1.0f;
    for (int i = 0; i < options.gate_line_search_steps; ++i) {
      const float mid = 0.5f * (lo + hi);
      if (options.gate(net.model(kept.lerp(refused, mid))).empty()) lo = mid; else hi = mid;
    }
    if (lo > 0.0f) {
      const Trained q = kept.lerp(refused, lo);
      const double value = objective(options.select_by, scores(q, a_sel), sel);
      if (value < best) {
        best = value;
        kept = q;
        report.gate_blend = lo;
      }
    }
  }

  FineTuneResult result{net.model(kept), report};
  result.model.model_version_id = options.new_model_version_id != 0
                                      ? options.new_model_version_id
                                      : base.model_version_id + 1;
  result.report.train_mae_after = mean_absolute_error(scores(kept, a_train), train);
  {
    const auto s = scores(kept, a_val);
    result.report.validation_mae_after = mean_absolute_error(s, validation);
    result.report.validation_crossing_cm_after = mean_crossing_error_cm(s, validation);
  }
  result.report.validation_objective_after = best;
  result.report.seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

}  // namespace

FineTuneResult fine_tune_model(const pr::ModelData& base,
                               const std::vector<LabelledExample>& train,
                               const std::vector<LabelledExample>& validation,
                               const FineTuneOptions& options) {
  if (options.learning_rates.empty()) return fine_tune_one(base, train, validation, options);
  std::optional<FineTuneResult> best;
  double seconds = 0;
  FineTuneOptions one = options;
  for (double lr : options.learning_rates) {
    one.learning_rate = lr;
    auto r = fine_tune_one(base, train, validation, one);
    seconds += r.report.seconds;
    if (!best || r.report.validation_objective_after < best->report.validation_objective_after)
      best = std::move(r);
  }
  best->report.seconds = seconds;
  return std::move(*best);
}

std::string to_json(const FineTuneReport& r) {
  nlohmann::json j;
  j["train_examples"] = r.train_examples;
  j["validation_examples"] = r.validation_examples;
  j["train_mae_before"] = r.train_mae_before;
  j["train_mae_after"] = r.train_mae_after;
  j["validation_mae_before"] = r.validation_mae_before;
  j["validation_mae_after"] = r.validation_mae_after;
  j["validation_crossing_cm_before"] = r.validation_crossing_cm_before;
  j["validation_crossing_cm_after"] = r.validation_crossing_cm_after;
  j["validation_objective_before"] = r.validation_objective_before;
  j["validation_objective_after"] = r.validation_objective_after;
  j["learning_rate"] = r.learning_rate;
  j["best_epoch"] = r.best_epoch;
  j["gate_refusals"] = r.gate_refusals;
  j["gate_blend"] = r.gate_blend;
  j["validation_mae_per_epoch"] = r.validation_mae;
  j["seconds"] = r.seconds;
  return j.dump();
}

FineTuneResult fine_tune_selecting_learning_rate(const proxemics::ModelData& base,
                                                 const std::vector<LabelledExample>& train,
                                                 const std::vector<LabelledExample>& validation,
                                                 FineTuneOptions options,
                                                 const std::vector<double>& learning_rates) {
  options.learning_rates = learning_rates;  // the grid itself lives in fine_tune_model
  return fine_tune_model(base, train, validation, options);
}

}  // namespace proxbase::personalize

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

// Scores of the examples (penultimate activations H) under output layer (W, b).
std::vector<float> scores_with(const OfflineModel& model, const RowMatrix& h, const RowMatrix& w,
                               const Eigen::VectorXf& b) {
  if (h.rows() == 0) return {};
  RowMatrix logits = h * w.transpose();
  logits.rowwise() += b.transpose();
  return model.scores_from_logits(logits);
}

double objective(ValidationMetric metric, const std::vector<float>& predicted,
                 const std::vector<LabelledExample>& examples) {
  return metric == ValidationMetric::kCrossing ? mean_crossing_error_cm(predicted, examples)
                                               : mean_absolute_error(predicted, examples);
}

void write_output_layer(pr::ModelData& m, const RowMatrix& w, const Eigen::VectorXf& b) {
  auto& layer = m.layers.back();
  std::copy(w.data(), w.data() + w.size(), layer.weight.begin());
  std::copy(b.data(), b.data() + b.size(), layer.bias.begin());
}

FineTuneResult fine_tune_one(const pr::ModelData& base, const std::vector<LabelledExample>& train,
                             const std::vector<LabelledExample>& validation,
                             const FineTuneOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  if (train.empty()) throw std::invalid_argument("fine_tune_model: no training examples");
  if (options.batch_size < 1 || options.epochs < 0)
    throw std::invalid_argument("fine_tune_model: bad batch size or epochs");
  const OfflineModel model(base);
  // Frozen layers: their activations are computed once. a = the input of the first trained layer
  // (the penultimate activations, or one layer earlier with train_last_hidden).
  const int layers = static_cast<int>(base.layers.size());
  const bool hidden = options.train_last_hidden && layers >= 2;
  const int frozen = hidden ? layers - 2 : layers - 1;
  const RowMatrix a_train = model.hidden(features_of(train), frozen);
  const RowMatrix a_val = model.hidden(features_of(validation), frozen);
  const pr::LayerData* last_hidden = hidden ? &base.layers[static_cast<std::size_t>(layers - 2)] : nullptr;
  RowMatrix w2 = hidden ? RowMatrix(Eigen::Map<const RowMatrix>(last_hidden->weight.data(),
                                                                last_hidden->out, last_hidden->in))
                        : RowMatrix();
  Eigen::VectorXf b2 =
      hidden ? Eigen::VectorXf(Eigen::Map<const Eigen::VectorXf>(last_hidden->bias.data(),
                                                                 last_hidden->out))
             : Eigen::VectorXf();
  const bool relu = hidden && last_hidden->activation == pr::Activation::kRelu;
  auto h_of = [&](const RowMatrix& a) -> RowMatrix {
    if (!hidden) return a;
    RowMatrix pre = a * w2.transpose();
    pre.rowwise() += b2.transpose();
    return relu ? RowMatrix(pre.cwiseMax(0.0f)) : pre;
  };
  RowMatrix h_train = h_of(a_train), h_val = h_of(a_val);
  // The base model with the trained layers' weights (the gate's candidate, and the result).
  auto with_weights = [&](const RowMatrix& w_out, const Eigen::VectorXf& b_out,
                          const RowMatrix& w_hidden, const Eigen::VectorXf& b_hidden) {
    pr::ModelData m = base;
    write_output_layer(m, w_out, b_out);
    if (hidden) {
      auto& l = m.layers[static_cast<std::size_t>(layers - 2)];
      std::copy(w_hidden.data(), w_hidden.data() + w_hidden.size(), l.weight.begin());
      std::copy(b_hidden.data(), b_hidden.data() + b_hidden.size(), l.bias.begin());
    }
    return m;
  };
  const auto n = static_cast<Eigen::Index>(train.size());
  RowMatrix targets(n, pr::kScoreClasses);
  Eigen::VectorXf weights(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    weights(i) = train[static_cast<std::size_t>(i)].weight;
    const auto t = sord_target(train[static_cast<std::size_t>(i)].score, options.sord_width);
    for (int k = 0; k < pr::kScoreClasses; ++k) targets(i, k) = t[static_cast<std::size_t>(k)];
  }

  RowMatrix w = output_weights(base);
  Eigen::VectorXf b = output_bias(base);
  RowMatrix vw = RowMatrix::Zero(w.rows(), w.cols());
  Eigen::VectorXf vb = Eigen::VectorXf::Zero(b.size());
  RowMatrix vw2 = RowMatrix::Zero(w2.rows(), w2.cols());
  Eigen::VectorXf vb2 = Eigen::VectorXf::Zero(b2.size());
  // The trained layers' weights: output (w, b) and, with train_last_hidden, the last hidden (w2, b2).
  struct Trained {
    RowMatrix w;
    Eigen::VectorXf b;
    RowMatrix w2;
    Eigen::VectorXf b2;
  };
  Trained kept{w, b, w2, b2};
  // The best epoch the gate refused (better on validation than every accepted one so far).
  double refused_value = std::numeric_limits<double>::infinity();
  Trained refused;

  FineTuneReport report;
  report.train_examples = static_cast<int>(train.size());
  report.validation_examples = static_cast<int>(validation.size());
  report.learning_rate = options.learning_rate;
  // Without validation examples the training set stands in for them.
  const bool own_val = !validation.empty();
  const RowMatrix* h_sel = own_val ? &h_val : &h_train;
  const std::vector<LabelledExample>& sel = own_val ? validation : train;
  report.train_mae_before = mean_absolute_error(scores_with(model, h_train, w, b), train);
  {
    const auto p = scores_with(model, h_val, w, b);
    report.validation_mae_before = mean_absolute_error(p, validation);
    report.validation_crossing_cm_before = mean_crossing_error_cm(p, validation);
  }
  report.validation_objective_before =
      objective(options.select_by, scores_with(model, *h_sel, w, b), sel);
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
      const RowMatrix hb = h_of(ab);
      RowMatrix g = hb * w.transpose();  // logits, then softmax - target
      g.rowwise() += b.transpose();
      for (Eigen::Index r = 0; r < m; ++r) {
        g.row(r).array() -= g.row(r).maxCoeff();
        g.row(r) = g.row(r).array().exp().matrix();
        g.row(r) /= g.row(r).sum();
      }
      g -= tb;
      g = wb.asDiagonal() * g;  // weighted KL: each row's gradient scaled by its weight
      const RowMatrix gw = g.transpose() * hb + wd * w;  // summed over the batch
      const Eigen::VectorXf gb = g.colwise().sum().transpose();
      if (hidden) {  // back through the last hidden layer (before w moves)
        RowMatrix dpre = g * w;
        if (relu) dpre = dpre.cwiseProduct(RowMatrix((hb.array() > 0.0f).cast<float>()));
        const RowMatrix gw2 = dpre.transpose() * ab + wd * w2;
        const Eigen::VectorXf gb2 = dpre.colwise().sum().transpose();
        vw2 = mu * vw2 + gw2;
        vb2 = mu * vb2 + gb2;
        w2 -= lr * vw2;
        b2 -= lr * vb2;
      }
      vw = mu * vw + gw;
      vb = mu * vb + gb;
      w -= lr * vw;
      b -= lr * vb;
    }
    if (hidden) {
      h_train = h_of(a_train);
      h_val = h_of(a_val);
    }
    const auto p = scores_with(model, *h_sel, w, b);
    report.validation_mae.push_back(mean_absolute_error(p, sel));
    const double value = objective(options.select_by, p, sel);
    if (!options.keep_best_on_validation || value < best) {
      if (options.gate) {
        std::string why = options.gate(with_weights(w, b, w2, b2));
        if (!why.empty()) {
          ++report.gate_refusals;
          report.gate_refusal = std::move(why);
          if (value < refused_value) {
            refused_value = value;
            refused = {w, b, w2, b2};
          }
          continue;
        }
      }
      best = value;
      kept = {w, b, w2, b2};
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
    auto lerp_m = [](const RowMatrix& a, const RowMatrix& z, float t) { return RowMatrix(a + t * (z - a)); };
    auto lerp_v = [](const Eigen::VectorXf& a, const Eigen::VectorXf& z, float t) {
      return Eigen::VectorXf(a + t * (z - a));
    };
    auto at = [&](float t) {
      return Trained{lerp_m(kept.w, refused.w, t), lerp_v(kept.b, refused.b, t),
                     hidden ? lerp_m(kept.w2, refused.w2, t) : RowMatrix(),
                     hidden ? lerp_v(kept.b2, refused.b2, t) : Eigen::VectorXf()};
    };
    auto model_at = [&](float t) {
      const Trained p = at(t);
      return with_weights(p.w, p.b, p.w2, p.b2);
    };
    float lo = 0.0f, hi = 1.0f;
    for (int i = 0; i < options.gate_line_search_steps; ++i) {
      const float mid = 0.5f * (lo + hi);
      if (options.gate(model_at(mid)).empty()) lo = mid; else hi = mid;
    }
    if (lo > 0.0f) {
      const Trained p = at(lo);
      if (hidden) {  // h_of reads w2 and b2
        w2 = p.w2;
        b2 = p.b2;
      }
      const double value =
          objective(options.select_by, scores_with(model, h_of(own_val ? a_val : a_train), p.w, p.b), sel);
      if (value < best) {
        best = value;
        kept = p;
        report.gate_blend = lo;
      }
    }
  }

  FineTuneResult result{with_weights(kept.w, kept.b, kept.w2, kept.b2), report};
  if (hidden) {
    w2 = kept.w2;
    b2 = kept.b2;
    h_train = h_of(a_train);
    h_val = h_of(a_val);
  }
  result.model.model_version_id = options.new_model_version_id != 0
                                      ? options.new_model_version_id
                                      : base.model_version_id + 1;
  result.report.train_mae_after =
      mean_absolute_error(scores_with(model, h_train, kept.w, kept.b), train);
  {
    const auto p = scores_with(model, h_val, kept.w, kept.b);
    result.report.validation_mae_after = mean_absolute_error(p, validation);
    result.report.validation_crossing_cm_after = mean_crossing_error_cm(p, validation);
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

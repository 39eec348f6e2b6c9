// MLP trainer: SORD targets, KL loss, SGD+momentum or AdamW, a fixed epoch count or early
// stopping on a hold-out MAE.
// Determinism: one explicit PRNG (SplitMix64) for initialisation and shuffling, single thread,
// no library RNG distributions (their output differs between standard libraries).
#include "proxbase/learn/trainer.hpp"

#include <algorithm>
#include <chrono>
#include <numbers>
#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "proxbase/proxemics/features.hpp"
#include "proxbase/proxemics/savitzky_golay.hpp"

namespace proxbase::learn {
namespace {

class SplitMix64 {
 public:
  explicit SplitMix64(std::uint64_t seed) : state_(seed) {}
  std::uint64_t next() {
    std::uint64_t z = (state_ += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }  // [0, 1)
  double normal() {
    const double u1 = 1.0 - uniform();
    const double u2 = uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
  }
  std::size_t below(std::size_t n) { return static_cast<std::size_t>(next() % n); }

 private:
  std::uint64_t state_;
};

Eigen::MatrixXd softmax(const Eigen::MatrixXd& z) {
  Eigen::MatrixXd p = z;
  for (Eigen::Index j = 0; j < p.cols(); ++j) {
    const double m = p.col(j).maxCoeff();
    p.col(j) = (p.col(j).array() - m).exp();
    p.col(j) /= p.col(j).sum();
  }
  return p;
}

}  // namespace

Examples make_examples(const std::vector<SocNavItem>& items) {
  Examples e;
  e.x.resize(proxemics::kFeatureCount, static_cast<Eigen::Index>(items.size()));
  e.y.resize(static_cast<Eigen::Index>(items.size()));
  for (std::size_t i = 0; i < items.size(); ++i) {
    const proxemics::FeatureVector f = item_features(items[i]);
    for (int k = 0; k < proxemics::kFeatureCount; ++k) e.x(k, static_cast<Eigen::Index>(i)) = f[k];
    e.y(static_cast<Eigen::Index>(i)) = items[i].score;
    e.identifiers.push_back(items[i].identifier);
  }
  return e;
}

Examples concat(const Examples& a, const Examples& b) {
  Examples c;
  c.x.resize(proxemics::kFeatureCount, a.x.cols() + b.x.cols());
  c.x << a.x, b.x;
  c.y.resize(a.y.size() + b.y.size());
  c.y << a.y, b.y;
  c.identifiers = a.identifiers;
  c.identifiers.insert(c.identifiers.end(), b.identifiers.begin(), b.identifiers.end());
  return c;
}

Examples select(const Examples& e, const std::vector<int>& columns) {
  Examples s;
  s.x.resize(e.x.rows(), static_cast<Eigen::Index>(columns.size()));
  s.y.resize(static_cast<Eigen::Index>(columns.size()));
  for (std::size_t i = 0; i < columns.size(); ++i) {
    s.x.col(static_cast<Eigen::Index>(i)) = e.x.col(columns[i]);
    s.y(static_cast<Eigen::Index>(i)) = e.y(columns[i]);
    s.identifiers.push_back(e.identifiers[static_cast<std::size_t>(columns[i])]);
  }
  return s;
}

TrainConfig TrainConfig::study() {
  TrainConfig c;
  c.optimizer = OptimizerKind::kSgd;
  c.momentum = 0.6;
  c.learning_rate = 0.5e-3;
  c.weight_decay = 1e-1;
  // docs/design.md §5: with a batch-mean loss, wd 1e-1 collapses the network to a constant; the study
  // most likely summed the loss over the batch.
  c.reduction = Reduction::kSum;
  c.sg_window = 61;
  c.sg_order = 1;
  // The study stopped early on a hold-out; here a group-disjoint part of the training items.
  c.max_epochs = 300;
  c.patience = 60;
  return c;
}

bool TrainConfig::uses_feature(int f) const {
  return features.empty() || std::find(features.begin(), features.end(), f) != features.end();
}

std::string TrainConfig::feature_list() const {
  std::string out;
  for (std::size_t i = 0; i < features.size(); ++i) {
    if (i > 0) out += ',';
    out += proxemics::kFeatureNames[static_cast<std::size_t>(features[i])];
  }
  return out;
}

std::string TrainConfig::describe() const {
  std::ostringstream o;
  o << "hidden=";
  for (std::size_t i = 0; i < hidden.size(); ++i) o << (i ? "x" : "") << hidden[i];
  o << " opt=" << (optimizer == OptimizerKind::kSgd ? "sgd" : "adamw") << " lr=" << learning_rate;
  if (optimizer == OptimizerKind::kSgd) o << " momentum=" << momentum;
  o << " wd=" << weight_decay << " reduction=" << (reduction == Reduction::kMean ? "mean" : "sum")
    << " batch=" << batch_size << (patience > 0 ? " epochs<=" : " epochs=") << max_epochs
    << " patience=" << patience << " noise=" << input_noise;
  if (!features.empty()) o << " features=" << feature_list();
  if (average_from_epoch > 0) o << " average_from=" << average_from_epoch;
  if (teachers > 0) o << " teachers=" << teachers << ":" << teacher_weight;
  if (prior && prior_weight > 0.0) {
    o << " prior=" << prior_weight;
    if (prior_from_epoch > 0) o << "@" << prior_from_epoch << (prior_head_only ? ":head" : "");
  }
  o
    << " sord=" << (sord_metric == SordMetric::kSquared ? "squared" : "absolute") << ":" << sord_scale
    << " sg=" << sg_window << "/" << sg_order
    << " score=" << proxemics::score_mode_name(score_mode)
    << " seed=" << seed;
  return o.str();
}

Eigen::MatrixXd sord_labels(const Eigen::VectorXd& y, SordMetric metric, double scale) {
  Eigen::MatrixXd t(proxemics::kScoreClasses, y.size());
  for (Eigen::Index j = 0; j < y.size(); ++j) {
    for (int k = 0; k < proxemics::kScoreClasses; ++k) {
      const double d = y(j) - k;
      t(k, j) = -scale * (metric == SordMetric::kSquared ? d * d : std::fabs(d));
    }
  }
  return softmax(t);
}

Mlp::Mlp(int inputs, const std::vector<int>& hidden, int outputs, std::uint64_t seed) {
  SplitMix64 rng(seed);
  int in = inputs;
  std::vector<int> dims = hidden;
  dims.push_back(outputs);
  for (int out : dims) {
    const double sd = std::sqrt(2.0 / in);  // He, for ReLU
    Eigen::MatrixXd m(out, in);
    for (Eigen::Index i = 0; i < m.size(); ++i) m.data()[i] = sd * rng.normal();
    w.push_back(m);
    b.push_back(Eigen::VectorXd::Zero(out));
    in = out;
  }
}

Eigen::MatrixXd Mlp::logits(const Eigen::MatrixXd& x) const {
  Eigen::MatrixXd a = x;
  for (std::size_t l = 0; l < w.size(); ++l) {
    Eigen::MatrixXd z = (w[l] * a).colwise() + b[l];
    a = l + 1 < w.size() ? Eigen::MatrixXd(z.cwiseMax(0.0)) : z;
  }
  return a;
}

Eigen::MatrixXd Mlp::distributions(const Eigen::MatrixXd& x) const { return softmax(logits(x)); }

double Mlp::loss(const Eigen::MatrixXd& x, const Eigen::MatrixXd& target, Reduction r) const {
  const Eigen::MatrixXd p = distributions(x);
  double sum = 0.0;
  for (Eigen::Index i = 0; i < p.size(); ++i) {
    const double t = target.data()[i];
    if (t > 0.0) sum += t * (std::log(t) - std::log(std::max(p.data()[i], 1e-300)));
  }
  return r == Reduction::kMean ? sum / static_cast<double>(x.cols()) : sum;
}

double Mlp::loss_and_gradient(const Eigen::MatrixXd& x, const Eigen::MatrixXd& target,
                              Reduction r, MlpGradients& g) const {
  const std::size_t layers = w.size();
  std::vector<Eigen::MatrixXd> acts(layers + 1);  // acts[0] = x, acts[l+1] = output of layer l
  acts[0] = x;
  for (std::size_t l = 0; l < layers; ++l) {
    Eigen::MatrixXd z = (w[l] * acts[l]).colwise() + b[l];
    acts[l + 1] = l + 1 < layers ? Eigen::MatrixXd(z.cwiseMax(0.0)) : z;
  }
  const Eigen::MatrixXd p = softmax(acts[layers]);
  const double norm = r == Reduction::kMean ? 1.0 / static_cast<double>(x.cols()) : 1.0;
  double sum = 0.0;
  for (Eigen::Index i = 0; i < p.size(); ++i) {
    const double t = target.data()[i];
    if (t > 0.0) sum += t * (std::log(t) - std::log(std::max(p.data()[i], 1e-300)));
  }
  // d KL / d logits = p - t per sample (targets sum to 1).
  Eigen::MatrixXd delta = (p - target) * norm;
  g.dw.resize(layers);
  g.db.resize(layers);
  for (std::size_t l = layers; l-- > 0;) {
    g.dw[l] = delta * acts[l].transpose();
    g.db[l] = delta.rowwise().sum();
    if (l > 0) {
      Eigen::MatrixXd back = w[l].transpose() * delta;
      delta = (acts[l].array() > 0.0).select(back, 0.0);
    }
  }
  return sum * norm;
}

Standardiser Standardiser::fit(const Eigen::MatrixXd& x) {
  Standardiser s;
  s.mean = x.rowwise().mean();
  const Eigen::MatrixXd c = x.colwise() - s.mean;
  s.std = (c.array().square().rowwise().sum() / static_cast<double>(x.cols())).sqrt().max(1e-6);
  return s;
}

Eigen::MatrixXd Standardiser::apply(const Eigen::MatrixXd& x) const {
  return (x.colwise() - mean).array().colwise() / std.array();
}

proxemics::ModelData to_model_data(const Mlp& net, const Standardiser& s, const TrainConfig& config) {
  proxemics::ModelData m;
  for (int k = 0; k < proxemics::kFeatureCount; ++k) {
    m.feature_mean[k] = static_cast<float>(s.mean(k));
    m.feature_std[k] = static_cast<float>(s.std(k));
  }
  m.sg_window = config.sg_window;
  m.sg_order = config.sg_order;
  m.score_mode = config.score_mode;
  for (std::size_t l = 0; l < net.w.size(); ++l) {
    proxemics::LayerData layer;
    layer.in = static_cast<int>(net.w[l].cols());
    layer.out = static_cast<int>(net.w[l].rows());
    layer.activation = l + 1 < net.w.size() ? proxemics::Activation::kRelu : proxemics::Activation::kIdentity;
    for (int i = 0; i < layer.out; ++i) {
      for (int j = 0; j < layer.in; ++j) layer.weight.push_back(static_cast<float>(net.w[l](i, j)));
      layer.bias.push_back(static_cast<float>(net.b[l](i)));
    }
    m.layers.push_back(std::move(layer));
  }
  return m;
}

Eigen::MatrixXd model_distributions(const proxemics::ModelData& model, const Eigen::MatrixXd& x_raw) {
  Eigen::MatrixXd a(x_raw.rows(), x_raw.cols());
  for (int k = 0; k < proxemics::kFeatureCount; ++k) {
    // Same float normalisation as the engine: (x - mean) / std in float.
    for (Eigen::Index j = 0; j < x_raw.cols(); ++j) {
      a(k, j) = static_cast<double>((static_cast<float>(x_raw(k, j)) - model.feature_mean[k]) /
                                    model.feature_std[k]);
    }
  }
  for (const proxemics::LayerData& l : model.layers) {
    Eigen::MatrixXd wm(l.out, l.in);
    for (int i = 0; i < l.out; ++i)
      for (int j = 0; j < l.in; ++j) wm(i, j) = l.weight[static_cast<std::size_t>(i * l.in + j)];
    Eigen::VectorXd bv(l.out);
    for (int i = 0; i < l.out; ++i) bv(i) = l.bias[static_cast<std::size_t>(i)];
    Eigen::MatrixXd z = (wm * a).colwise() + bv;
    a = l.activation == proxemics::Activation::kRelu ? Eigen::MatrixXd(z.cwiseMax(0.0)) : z;
  }
  return softmax(a);
}

Eigen::VectorXd scores_from_distributions(const Eigen::MatrixXd& p, int sg_window, int sg_order,
                                          proxemics::ScoreMode mode) {
  proxemics::SavitzkyGolay sg;
  std::string error;
  if (!sg.configure(sg_window, sg_order, &error)) {
    throw std::invalid_argument("Savitzky-Golay window " + std::to_string(sg_window) + " order " +
                                std::to_string(sg_order) + ": " + error);
  }
  Eigen::VectorXd s(p.cols());
  std::array<float, proxemics::kScoreClasses> in{}, out{};
  for (Eigen::Index j = 0; j < p.cols(); ++j) {
    for (int k = 0; k < proxemics::kScoreClasses; ++k) in[k] = static_cast<float>(p(k, j));
    sg.apply(in.data(), out.data(), proxemics::kScoreClasses);
    float v = score_from_distribution(out, mode);
    if (!std::isfinite(v)) v = score_from_distribution(in, mode);  // smoothing left no mass
    s(j) = v;
  }
  return s;
}

Eigen::VectorXd model_scores(const proxemics::ModelData& model, const Eigen::MatrixXd& x_raw) {
  return scores_from_distributions(model_distributions(model, x_raw), model.sg_window,
                                   model.sg_order, model.score_mode);
}

double mean_absolute_error(const Eigen::VectorXd& prediction, const Eigen::VectorXd& truth) {
  return (prediction - truth).cwiseAbs().mean();
}

TrainResult train_model(const Examples& train, const Examples& dev, const TrainConfig& c,
                        const EpochHook& on_epoch) {
  if (train.size() == 0) throw std::invalid_argument("train_model: empty training set");
  if (c.batch_size <= 0 || c.max_epochs <= 0) throw std::invalid_argument("train_model: bad batch/epochs");
  if (c.average_from_epoch < 0) throw std::invalid_argument("train_model: average_from_epoch < 0");
  if (c.teachers < 0 || !(c.teacher_weight >= 0.0 && c.teacher_weight <= 1.0))
    throw std::invalid_argument("train_model: teachers < 0 or teacher_weight outside [0, 1]");
  if (!(c.prior_weight >= 0.0 && c.prior_weight <= 1.0))
    throw std::invalid_argument("train_model: prior_weight outside [0, 1]");
  const auto t0 = std::chrono::steady_clock::now();
  TrainResult r;
  for (int f : c.features) {
    if (f < 0 || f >= proxemics::kFeatureCount) throw std::invalid_argument("train_model: feature index out of range");
  }
  r.standardiser = Standardiser::fit(train.x);
  std::vector<Eigen::Index> unused;
  for (int f = 0; f < proxemics::kFeatureCount; ++f) {
    if (!c.uses_feature(f)) unused.push_back(f);
  }
  const auto drop_unused = [&](Eigen::MatrixXd m) {
    for (Eigen::Index f : unused) m.row(f).setZero();
    return m;
  };
  const Eigen::MatrixXd x = drop_unused(r.standardiser.apply(train.x));
  Eigen::MatrixXd t = sord_labels(train.y, c.sord_metric, c.sord_scale);
  Eigen::MatrixXd t_prior;  // the targets from prior_from_epoch on
  // Fitting the prior costs a GA run; skip it when its phase would never start.
  const bool with_prior = c.prior && c.prior_weight > 0.0 && c.prior_from_epoch < c.max_epochs;
  if (with_prior) {
    const Eigen::VectorXd s = c.prior(train).cwiseMax(0.0).cwiseMin(100.0);
    if (s.size() != train.y.size()) throw std::invalid_argument("train_model: prior returned a wrong count");
    t_prior = c.prior_weight * sord_labels(s, c.sord_metric, c.sord_scale) + (1.0 - c.prior_weight) * t;
  }
  if (c.teachers > 0) {
    Eigen::MatrixXd mean_p = Eigen::MatrixXd::Zero(t.rows(), t.cols());
    for (int k = 1; k <= c.teachers; ++k) {
      TrainConfig tc = c;
      tc.teachers = 0;
      tc.prior = nullptr;  // teachers learn the labels alone (and need no prior fit of their own)
      tc.seed = c.seed + static_cast<std::uint64_t>(k);
      tc.verbose = false;
      // Same items, so the teacher's standardiser is this one: `x` is its input too.
      mean_p += train_model(train, Examples{}, tc).network.distributions(x);
    }
    t = c.teacher_weight * (mean_p / c.teachers) + (1.0 - c.teacher_weight) * t;
  }
  if (with_prior && c.prior_from_epoch == 0) t = t_prior;
  const Eigen::MatrixXd xd = dev.size() > 0 ? drop_unused(r.standardiser.apply(dev.x)) : Eigen::MatrixXd();

  Mlp net(proxemics::kFeatureCount, c.hidden, proxemics::kScoreClasses, c.seed);
  // A zero column gets no data gradient from a zero input and stays zero under either
  // optimiser's decay, so every checkpoint (and the model file) ignores the unused features.
  for (Eigen::Index f : unused) net.w[0].col(f).setZero();
  SplitMix64 rng(c.seed ^ 0xA5A5A5A5DEADBEEFull);
  // A stream of its own, so that input_noise = 0 leaves the shuffles (and the models of the
  // earlier recipes) bit-identical.
  SplitMix64 noise_rng(c.seed ^ 0x5EEDF00DCAFEBABEull);
  const std::size_t layers = net.w.size();
  std::vector<Eigen::MatrixXd> mw(layers), vw(layers);
  std::vector<Eigen::VectorXd> mb(layers), vb(layers);
  for (std::size_t l = 0; l < layers; ++l) {
    mw[l] = vw[l] = Eigen::MatrixXd::Zero(net.w[l].rows(), net.w[l].cols());
    mb[l] = vb[l] = Eigen::VectorXd::Zero(net.b[l].size());
  }
  std::vector<int> order(static_cast<std::size_t>(train.size()));
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = static_cast<int>(i);

  auto dev_mae = [&](const Mlp& m) {
    if (dev.size() == 0) return 0.0;
    return mean_absolute_error(
        scores_from_distributions(m.distributions(xd), c.sg_window, c.sg_order, c.score_mode), dev.y);
  };
  const bool early_stopping = c.patience > 0 && dev.size() > 0;
  Mlp best = net;
  Mlp mean;        // the weight average (average_from_epoch > 0)
  int averaged = 0;
  double best_mae = std::numeric_limits<double>::infinity();
  long step = 0;
  MlpGradients g;
  std::size_t first_layer = 0;  // layers below it are frozen (prior_head_only)
  for (int epoch = 1; epoch <= c.max_epochs; ++epoch) {
    if (with_prior && c.prior_from_epoch > 0 && epoch == c.prior_from_epoch + 1) {
      t = t_prior;
      if (c.prior_head_only && layers >= 2) first_layer = layers - 2;
    }
    for (std::size_t i = order.size(); i > 1; --i) std::swap(order[i - 1], order[rng.below(i)]);
    for (std::size_t start = 0; start < order.size(); start += static_cast<std::size_t>(c.batch_size)) {
      const std::size_t n = std::min(order.size() - start, static_cast<std::size_t>(c.batch_size));
      Eigen::MatrixXd xb(x.rows(), static_cast<Eigen::Index>(n)), tb(t.rows(), static_cast<Eigen::Index>(n));
      for (std::size_t i = 0; i < n; ++i) {
        xb.col(static_cast<Eigen::Index>(i)) = x.col(order[start + i]);
        tb.col(static_cast<Eigen::Index>(i)) = t.col(order[start + i]);
      }
      if (c.input_noise > 0.0) {
        for (Eigen::Index i = 0; i < xb.size(); ++i) xb.data()[i] += c.input_noise * noise_rng.normal();
        for (Eigen::Index f : unused) xb.row(f).setZero();
      }
      net.loss_and_gradient(xb, tb, c.reduction, g);
      ++step;
      for (std::size_t l = first_layer; l < layers; ++l) {
        if (c.optimizer == OptimizerKind::kSgd) {
          // PyTorch's SGD: weight decay as L2 in the gradient (weights and biases), then momentum.
          g.dw[l] += c.weight_decay * net.w[l];
          g.db[l] += c.weight_decay * net.b[l];
          mw[l] = c.momentum * mw[l] + g.dw[l];
          mb[l] = c.momentum * mb[l] + g.db[l];
          net.w[l] -= c.learning_rate * mw[l];
          net.b[l] -= c.learning_rate * mb[l];
        } else {
          const double bc1 = 1.0 - std::pow(c.beta1, static_cast<double>(step));
          const double bc2 = 1.0 - std::pow(c.beta2, static_cast<double>(step));
          net.w[l] *= 1.0 - c.learning_rate * c.weight_decay;  // decoupled, weights only
          mw[l] = c.beta1 * mw[l] + (1.0 - c.beta1) * g.dw[l];
          vw[l] = c.beta2 * vw[l] + (1.0 - c.beta2) * g.dw[l].cwiseAbs2();
          mb[l] = c.beta1 * mb[l] + (1.0 - c.beta1) * g.db[l];
          vb[l] = c.beta2 * vb[l] + (1.0 - c.beta2) * g.db[l].cwiseAbs2();
          net.w[l].array() -= c.learning_rate * (mw[l].array() / bc1) /
                              ((vw[l].array() / bc2).sqrt() + 1e-8);
          net.b[l].array() -= c.learning_rate * (mb[l].array() / bc1) /
                              ((vb[l].array() / bc2).sqrt() + 1e-8);
        }
      }
    }
    r.epochs_run = epoch;
    if (c.average_from_epoch > 0 && epoch >= c.average_from_epoch) {
      if (averaged++ == 0) {
        mean = net;
      } else {
        const double k = 1.0 / averaged;
        for (std::size_t l = 0; l < layers; ++l) {
          mean.w[l] += k * (net.w[l] - mean.w[l]);
          mean.b[l] += k * (net.b[l] - mean.b[l]);
        }
      }
    }
    const Mlp& current = averaged > 0 ? mean : net;
    if (on_epoch) on_epoch(epoch, current, r.standardiser);
    if (!early_stopping) continue;
    const double m = dev_mae(current);
    if (c.verbose) std::fprintf(stderr, "epoch %d hold-out MAE %.3f\n", epoch, m);
    if (m < best_mae) {
      best_mae = m;
      best = current;
      r.best_epoch = epoch;
    } else if (epoch - r.best_epoch >= c.patience) {
      break;
    }
  }
  if (!early_stopping) {  // the fixed-count recipe: the last epoch (or the average up to it)
    best = averaged > 0 ? mean : net;
    r.best_epoch = r.epochs_run;
    best_mae = dev_mae(best);
  }
  r.network = best;
  r.dev_mae = dev.size() > 0 ? best_mae : 0.0;
  r.model = to_model_data(best, r.standardiser, c);
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

}  // namespace proxbase::learn

#include "proxbase/learn/evaluate.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <limits>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>

namespace proxbase::learn {
namespace {

std::uint64_t mix(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

class Rng {
 public:
  explicit Rng(std::uint64_t s) : s_(s) {}
  double uniform() { return static_cast<double>(mix(s_++) >> 11) * 0x1.0p-53; }
  double log_uniform(double lo, double hi) { return std::exp(std::log(lo) + uniform() * (std::log(hi) - std::log(lo))); }
  template <typename T>
  T pick(const std::vector<T>& v) { return v[static_cast<std::size_t>(uniform() * static_cast<double>(v.size()))]; }

 private:
  std::uint64_t s_;
};

}  // namespace

std::map<std::string, int> group_folds(const std::vector<std::string>& ids, int folds, std::uint64_t seed) {
  const std::set<std::string> sorted(ids.begin(), ids.end());
  std::vector<std::string> unique(sorted.begin(), sorted.end());
  for (std::size_t i = unique.size(); i > 1; --i) std::swap(unique[i - 1], unique[mix(seed + i) % i]);
  std::map<std::string, int> fold;
  for (std::size_t i = 0; i < unique.size(); ++i) fold[unique[i]] = static_cast<int>(i % static_cast<std::size_t>(folds));
  return fold;
}

TuningData tuning_data(const SocNavDataset& ds) {
  std::vector<SocNavItem> scenes, mirrors;
  for (const auto& it : ds.train) {
    if (it.mirrored) continue;
    scenes.push_back(it);
    mirrors.push_back(mirror(it));
  }
  TuningData d;
  d.scenes = make_examples(scenes);
  d.mirrors = make_examples(mirrors);
  d.train = concat(d.scenes, d.mirrors);
  return d;
}

TrainResult train_on_training_items(const TuningData& data, const TrainConfig& config, std::uint64_t holdout_seed) {
  if (config.patience <= 0) return train_model(data.train, Examples{}, config);
  const auto fold = group_folds(data.scenes.identifiers, 10, holdout_seed);
  std::vector<int> fit, held;
  for (int i = 0; i < data.scenes.size(); ++i) {
    (fold.at(data.scenes.identifiers[static_cast<std::size_t>(i)]) == 0 ? held : fit).push_back(i);
  }
  return train_model(concat(select(data.scenes, fit), select(data.mirrors, fit)), select(data.scenes, held), config);
}

Eigen::VectorXd ensemble_scores(const std::vector<proxemics::ModelData>& models, const Eigen::MatrixXd& x_raw,
                                int sg_window, int sg_order, proxemics::ScoreMode mode) {
  Eigen::MatrixXd p = Eigen::MatrixXd::Zero(proxemics::kScoreClasses, x_raw.cols());
  for (const auto& m : models) p += model_distributions(m, x_raw);
  p /= static_cast<double>(models.size());
  return scores_from_distributions(p, sg_window, sg_order, mode);
}

SmoothingChoice choose_smoothing(const Eigen::MatrixXd& p, const Eigen::VectorXd& y) {
  SmoothingChoice best;
  best.mae = std::numeric_limits<double>::infinity();
  // The unsmoothed expectation first, then ever stronger filters: a strict improvement is
  // needed to move on, so ties keep the simpler head.
  for (proxemics::ScoreMode mode : {proxemics::ScoreMode::kExpectation, proxemics::ScoreMode::kArgmax}) {
    for (int w : {1, 5, 9, 15, 21, 31, 41, 61}) {
      for (int o = 0; o <= 3; ++o) {
        if (w == 1 && o > 0) continue;
        if (o >= w) continue;
        const double mae = mean_absolute_error(scores_from_distributions(p, w, o, mode), y);
        if (mae < best.mae - 1e-9) best = {w, w == 1 ? 0 : o, mode, mae};
      }
    }
  }
  return best;
}

OutOfFold out_of_fold(const TuningData& data, const TrainConfig& config, int folds, int checkpoint_every,
                      std::uint64_t fold_seed, const std::function<void(int, double)>& on_fold) {
  if (folds < 2 || checkpoint_every < 1) throw std::invalid_argument("out_of_fold: folds >= 2, checkpoint >= 1");
  OutOfFold r;
  r.y = data.scenes.y;
  for (int e = checkpoint_every; e <= config.max_epochs; e += checkpoint_every) r.epochs.push_back(e);
  if (r.epochs.empty() || r.epochs.back() != config.max_epochs) r.epochs.push_back(config.max_epochs);
  r.distributions.assign(r.epochs.size(), Eigen::MatrixXd::Zero(proxemics::kScoreClasses, data.scenes.size()));
  TrainConfig c = config;
  c.patience = 0;  // the stopping epoch is what is being chosen
  const auto fold_of = group_folds(data.scenes.identifiers, folds, fold_seed);
  const auto t0 = std::chrono::steady_clock::now();
  for (int f = 0; f < folds; ++f) {
    std::vector<int> fit, held;
    for (int i = 0; i < data.scenes.size(); ++i) {
      (fold_of.at(data.scenes.identifiers[static_cast<std::size_t>(i)]) == f ? held : fit).push_back(i);
    }
    const Examples train = concat(select(data.scenes, fit), select(data.mirrors, fit));
    const Examples test = select(data.scenes, held);
    std::size_t next = 0;
    train_model(train, Examples{}, c, [&](int epoch, const Mlp& net, const Standardiser& s) {
      if (next >= r.epochs.size() || epoch != r.epochs[next]) return;
      const Eigen::MatrixXd p = net.distributions(s.apply(test.x));
      for (std::size_t i = 0; i < held.size(); ++i) r.distributions[next].col(held[i]) = p.col(static_cast<Eigen::Index>(i));
      ++next;
    });
    if (on_fold) on_fold(f, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  }
  return r;
}

Selection select_on_out_of_fold(const OutOfFold& oof) {
  Selection best;
  best.smoothing.mae = std::numeric_limits<double>::infinity();
  for (std::size_t k = 0; k < oof.epochs.size(); ++k) {
    const SmoothingChoice s = choose_smoothing(oof.distributions[k], oof.y);
    best.mae_by_checkpoint.push_back(s.mae);
    if (s.mae < best.smoothing.mae - 1e-9) {
      best.smoothing = s;
      best.epochs = oof.epochs[k];
    }
  }
  return best;
}

CvResult cross_validate(const SocNavDataset& ds, const TrainConfig& config, int folds, int ensemble,
                        const std::function<void(int, double)>& on_fold) {
  std::vector<SocNavItem> all;
  for (const auto& it : ds.train) if (!it.mirrored) all.push_back(it);
  all.insert(all.end(), ds.dev.begin(), ds.dev.end());
  all.insert(all.end(), ds.test.begin(), ds.test.end());
  std::vector<SocNavItem> mirrors;
  for (const auto& it : all) mirrors.push_back(mirror(it));
  CvResult r;
  r.examples = make_examples(all);
  const Examples mirrored = make_examples(mirrors);
  r.predictions = Eigen::VectorXd::Zero(r.examples.size());
  const bool early_stopping = config.patience > 0;
  const auto fold_of = group_folds(r.examples.identifiers, folds, config.seed);
  const auto inner_of = group_folds(r.examples.identifiers, 10, config.seed + 1000);
  for (int f = 0; f < folds; ++f) {
    std::vector<int> train_idx, inner_idx, test_idx;
    for (int i = 0; i < r.examples.size(); ++i) {
      const auto& id = r.examples.identifiers[static_cast<std::size_t>(i)];
      if (fold_of.at(id) == f) test_idx.push_back(i);
      else if (early_stopping && inner_of.at(id) == f % 10) inner_idx.push_back(i);
      else train_idx.push_back(i);
    }
    const Examples train = concat(select(r.examples, train_idx), select(mirrored, train_idx));
    const Examples inner = select(r.examples, inner_idx);
    const Examples test = select(r.examples, test_idx);
    std::vector<proxemics::ModelData> models;
    for (int e = 0; e < ensemble; ++e) {
      TrainConfig c = config;
      c.seed = config.seed + static_cast<std::uint64_t>(e) * 7919u;
      models.push_back(train_model(train, inner, c).model);
    }
    const Eigen::VectorXd pred = ensemble_scores(models, test.x, config.sg_window, config.sg_order, config.score_mode);
    for (std::size_t i = 0; i < test_idx.size(); ++i) r.predictions(test_idx[i]) = pred(static_cast<Eigen::Index>(i));
    r.fold_mae.push_back(mean_absolute_error(pred, test.y));
    if (on_fold) on_fold(f, r.fold_mae.back());
  }
  r.mae = mean_absolute_error(r.predictions, r.examples.y);
  return r;
}

std::vector<SearchTrial> random_search(const TuningData& data, int trials, std::uint64_t seed,
                                       const SearchSpace& space,
                                       const std::function<void(const SearchTrial&, int)>& on_trial,
                                       const std::function<void(int, int, double)>& on_fold) {
  Rng rng(seed);
  std::vector<SearchTrial> out;
  for (int t = 0; t < trials; ++t) {
    // Trial 0 is the current default's hyper-parameters, so the search can only keep or beat it.
    TrainConfig c = space.base;
    if (t > 0) {
      const int depth = rng.pick(std::vector<int>{1, 2, 3, 4});
      const int width = rng.pick(std::vector<int>{32, 64, 128});
      c.hidden.assign(static_cast<std::size_t>(depth), width);
      c.optimizer = rng.uniform() < 0.5 ? OptimizerKind::kAdamW : OptimizerKind::kSgd;
      if (c.optimizer == OptimizerKind::kAdamW) {
        // Decoupled decay scales with lr: 1e-3 .. 0.3 spans "none" to strong shrinkage.
        c.learning_rate = rng.log_uniform(2e-4, 5e-3);
        c.weight_decay = rng.log_uniform(1e-3, 3e-1);
      } else {
        c.learning_rate = rng.log_uniform(1e-3, 3e-2);
        c.momentum = rng.pick(std::vector<double>{0.6, 0.9});
        // Up to 3e-2: with a batch-mean loss 1e-1 collapses the network (docs/design.md §5).
        c.weight_decay = rng.log_uniform(1e-4, 3e-2);
      }
      c.reduction = Reduction::kMean;
      c.batch_size = rng.pick(std::vector<int>{16, 32, 64});
      c.sord_metric = rng.uniform() < 0.5 ? SordMetric::kSquared : SordMetric::kAbsolute;
      // Squared 1e-3 .. 3e-2 is a label sigma of about 22 .. 4 classes: wider targets regularise.
      c.sord_scale = c.sord_metric == SordMetric::kSquared ? rng.log_uniform(1e-3, 3e-2)
                                                           : rng.log_uniform(0.02, 0.5);
      c.input_noise = rng.uniform() < 0.5 ? 0.0 : rng.log_uniform(0.03, 0.3);
    }
    if (!space.fixed_hidden.empty()) c.hidden = space.fixed_hidden;
    c.max_epochs = space.max_epochs;
    c.patience = 0;
    c.seed = seed + static_cast<std::uint64_t>(t) + 1;
    const auto t0 = std::chrono::steady_clock::now();
    const OutOfFold oof = out_of_fold(data, c, space.folds, space.checkpoint_every, space.fold_seed,
                                      [&](int f, double s) { if (on_fold) on_fold(t, f, s); });
    const Selection s = select_on_out_of_fold(oof);
    c.max_epochs = s.epochs;
    c.sg_window = s.smoothing.sg_window;
    c.sg_order = s.smoothing.sg_order;
    c.score_mode = s.smoothing.score_mode;
    SearchTrial trial{c, s.smoothing.mae,
                      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count()};
    if (on_trial) on_trial(trial, t);
    out.push_back(trial);
  }
  std::stable_sort(out.begin(), out.end(), [](const SearchTrial& a, const SearchTrial& b) { return a.cv_mae < b.cv_mae; });
  return out;
}

std::string to_command_line(const TrainConfig& c) {
  std::ostringstream o;
  o << "--hidden ";
  for (std::size_t i = 0; i < c.hidden.size(); ++i) o << (i ? "," : "") << c.hidden[i];
  o << " --optimizer " << (c.optimizer == OptimizerKind::kSgd ? "sgd" : "adamw") << " --lr " << c.learning_rate;
  if (c.optimizer == OptimizerKind::kSgd) o << " --momentum " << c.momentum;
  o << " --weight-decay " << c.weight_decay << " --reduction " << (c.reduction == Reduction::kMean ? "mean" : "sum")
    << " --batch " << c.batch_size << " --epochs " << c.max_epochs << " --patience " << c.patience
    << " --input-noise " << c.input_noise << " --average-from " << c.average_from_epoch
    << " --teachers " << c.teachers << " --teacher-weight " << c.teacher_weight << " --sfm-prior " << c.prior_weight
    << " --sfm-prior-from " << c.prior_from_epoch << (c.prior_head_only ? " --sfm-prior-head-only" : "")
    << " --sord " << (c.sord_metric == SordMetric::kSquared ? "squared" : "absolute") << " --sord-scale " << c.sord_scale
    << " --sg-window " << c.sg_window << " --sg-order " << c.sg_order
    << " --score " << proxemics::score_mode_name(c.score_mode) << " --seed " << c.seed;
  if (!c.features.empty()) o << " --features " << c.feature_list();
  return o.str();
}

std::vector<int> unseen_scene_columns(const Examples& examples, const SocNavDataset& ds) {
  std::set<std::string> seen;
  for (const auto& item : ds.train) seen.insert(item.identifier);
  std::vector<int> out;
  for (int i = 0; i < examples.size(); ++i) {
    if (!seen.contains(examples.identifiers[static_cast<std::size_t>(i)])) out.push_back(i);
  }
  return out;
}

void write_predictions_csv(const std::string& path, const Examples& e, const Eigen::VectorXd& prediction) {
  std::ofstream o(path);
  if (!o) throw std::runtime_error("cannot write " + path);
  o << "identifier,score,prediction\n";
  for (int i = 0; i < e.size(); ++i) {
    o << '"' << e.identifiers[static_cast<std::size_t>(i)] << "\"," << e.y(i) << ',' << prediction(i) << '\n';
  }
}

}  // namespace proxbase::learn

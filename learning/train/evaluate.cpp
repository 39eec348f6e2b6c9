#include "proxbase/learn/evaluate.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <set>
#include <sstream>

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

TuningData tuning_data(const SocNavDataset& ds) { return {make_examples(ds.train), make_examples(ds.dev)}; }

Eigen::VectorXd ensemble_scores(const std::vector<proxemics::ModelData>& models, const Eigen::MatrixXd& x_raw,
                                int sg_window, int sg_order, proxemics::ScoreMode mode) {
  Eigen::MatrixXd p = Eigen::MatrixXd::Zero(proxemics::kScoreClasses, x_raw.cols());
  for (const auto& m : models) p += model_distributions(m, x_raw);
  p /= static_cast<double>(models.size());
  return scores_from_distributions(p, sg_window, sg_order, mode);
}

SmoothingChoice choose_smoothing_on_dev(const std::vector<proxemics::ModelData>& models, const Examples& dev,
                                        bool per_member) {
  std::vector<Eigen::MatrixXd> ps;
  for (const auto& m : models) ps.push_back(model_distributions(m, dev.x));
  if (!per_member) {
    Eigen::MatrixXd p = Eigen::MatrixXd::Zero(proxemics::kScoreClasses, dev.x.cols());
    for (const auto& q : ps) p += q;
    ps = {p / static_cast<double>(models.size())};
  }
  auto mae_of = [&](int w, int o, proxemics::ScoreMode mode) {
    double s = 0.0;
    for (const auto& q : ps) s += mean_absolute_error(scores_from_distributions(q, w, o, mode), dev.y);
    return s / static_cast<double>(ps.size());
  };
  SmoothingChoice best;
  best.dev_mae = std::numeric_limits<double>::infinity();
  for (proxemics::ScoreMode mode : {proxemics::ScoreMode::kExpectation, proxemics::ScoreMode::kArgmax}) {
    for (int w : {1, 5, 9, 15, 21, 31, 41, 61}) {
      for (int o = 0; o <= 3; ++o) {
        if (w == 1 && o > 0) continue;
        if (o >= w) continue;
        const double mae = mae_of(w, o, mode);
        if (mae < best.dev_mae - 1e-9) best = {w, w == 1 ? 0 : o, mode, mae};
      }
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
  const auto fold_of = group_folds(r.examples.identifiers, folds, config.seed);
  const auto inner_of = group_folds(r.examples.identifiers, 10, config.seed + 1000);
  for (int f = 0; f < folds; ++f) {
    std::vector<int> train_idx, inner_idx, test_idx;
    for (int i = 0; i < r.examples.size(); ++i) {
      const auto& id = r.examples.identifiers[static_cast<std::size_t>(i)];
      if (fold_of.at(id) == f) test_idx.push_back(i);
      else if (inner_of.at(id) == f % 10) inner_idx.push_back(i);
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
                                       const std::function<void(const SearchTrial&, int)>& on_trial) {
  Rng rng(seed);
  std::vector<SearchTrial> out;
  for (int t = 0; t < trials; ++t) {
    TrainConfig c;
    const int depth = rng.pick(std::vector<int>{1, 2, 3, 4});
    const int width = rng.pick(std::vector<int>{32, 64, 128});
    c.hidden.assign(static_cast<std::size_t>(depth), width);
    if (!space.fixed_hidden.empty()) c.hidden = space.fixed_hidden;
    c.optimizer = rng.uniform() < 0.75 ? OptimizerKind::kAdamW : OptimizerKind::kSgd;
    if (c.optimizer == OptimizerKind::kAdamW) {
      c.learning_rate = rng.log_uniform(2e-4, 5e-3);
      c.weight_decay = rng.log_uniform(1e-5, 1e-1);
      c.reduction = Reduction::kMean;
    } else {
      c.learning_rate = rng.log_uniform(1e-3, 1e-1);
      c.momentum = rng.pick(std::vector<double>{0.0, 0.6, 0.9});
      c.weight_decay = rng.log_uniform(1e-6, 1e-2);
      c.reduction = Reduction::kMean;
    }
    c.batch_size = rng.pick(std::vector<int>{16, 32, 64});
    c.sord_metric = rng.uniform() < 0.5 ? SordMetric::kSquared : SordMetric::kAbsolute;
    c.sord_scale = c.sord_metric == SordMetric::kSquared ? rng.log_uniform(5e-4, 5e-2)
                                                         : rng.log_uniform(0.02, 1.0);
    c.max_epochs = 300;
    c.patience = 60;
    c.seed = seed + static_cast<std::uint64_t>(t) + 1;
    std::vector<proxemics::ModelData> members;
    int epochs = 0;
    double seconds = 0.0;
    for (int k = 0; k < std::max(1, space.seeds_per_trial); ++k) {
      TrainConfig ck = c;
      ck.seed = c.seed + static_cast<std::uint64_t>(k) * 1000003u;
      const TrainResult r = train_model(data.train, data.dev, ck);
      members.push_back(r.model);
      epochs += r.best_epoch;
      seconds += r.seconds;
    }
    const SmoothingChoice s = choose_smoothing_on_dev(members, data.dev, /*per_member=*/true);
    c.sg_window = s.sg_window;
    c.sg_order = s.sg_order;
    c.score_mode = s.score_mode;
    SearchTrial trial{c, s.dev_mae, epochs / static_cast<int>(members.size()), seconds};
    if (on_trial) on_trial(trial, t);
    out.push_back(trial);
  }
  std::stable_sort(out.begin(), out.end(), [](const SearchTrial& a, const SearchTrial& b) { return a.dev_mae < b.dev_mae; });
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
    << " --sord " << (c.sord_metric == SordMetric::kSquared ? "squared" : "absolute") << " --sord-scale " << c.sord_scale
    << " --sg-window " << c.sg_window << " --sg-order " << c.sg_order
    << " --score " << (c.score_mode == proxemics::ScoreMode::kExpectation ? "expectation" : "argmax") << " --seed " << c.seed;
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

}  // namespace proxbase::learn

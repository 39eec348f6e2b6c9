#include "proxbase/personalize/isolation_forest.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>
#include <stdexcept>

namespace proxbase::personalize {

double isolation_average_path_length(int n) {
  if (n <= 1) return 0.0;
  if (n == 2) return 1.0;
  constexpr double kEulerGamma = 0.5772156649015329;
  const double m = n - 1.0;
  return 2.0 * (std::log(m) + kEulerGamma) - 2.0 * m / n;
}

void IsolationForest::fit(const std::vector<double>& points, int dims) {
  if (dims < 1 || points.empty() || points.size() % static_cast<std::size_t>(dims) != 0)
    throw std::invalid_argument("IsolationForest::fit: empty data or rows not a multiple of dims");
  if (options_.n_trees < 1 || options_.max_samples < 2)
    throw std::invalid_argument("IsolationForest: n_trees >= 1 and max_samples >= 2 required");
  data_ = points;
  dims_ = dims;
  const int n = static_cast<int>(points.size() / static_cast<std::size_t>(dims));
  sample_size_ = std::min(options_.max_samples, n);
  const int max_depth =
      static_cast<int>(std::ceil(std::log2(std::max(sample_size_, 2))));
  std::mt19937_64 rng(options_.seed);
  trees_.assign(static_cast<std::size_t>(options_.n_trees), Tree{});
  std::vector<int> all(static_cast<std::size_t>(n));
  std::iota(all.begin(), all.end(), 0);
  for (auto& tree : trees_) {
    // Subsample without replacement (partial Fisher-Yates).
    for (int i = 0; i < sample_size_; ++i) {
      std::uniform_int_distribution<int> pick(i, n - 1);
      std::swap(all[static_cast<std::size_t>(i)], all[static_cast<std::size_t>(pick(rng))]);
    }
    std::vector<int> idx(all.begin(), all.begin() + sample_size_);
    build(tree, idx, 0, sample_size_, 0, max_depth, rng);
  }
  if (!(options_.score_threshold > 0.0 && options_.score_threshold < 1.0))
    throw std::invalid_argument("IsolationForest: score_threshold must be in (0, 1)");
  threshold_ = options_.score_threshold;
  if (options_.contamination) {
    const double c = *options_.contamination;
    if (!(c > 0.0 && c <= 0.5))
      throw std::invalid_argument("IsolationForest: contamination must be in (0, 0.5]");
    auto scores = anomaly_scores(points);
    std::sort(scores.begin(), scores.end());
    // Scores above the (1 - c) quantile are outliers (linear interpolation, as numpy).
    const double pos = (1.0 - c) * (n - 1);
    const auto lo = static_cast<std::size_t>(std::floor(pos));
    const auto hi = std::min(lo + 1, scores.size() - 1);
    threshold_ = scores[lo] + (pos - static_cast<double>(lo)) * (scores[hi] - scores[lo]);
  }
}

int IsolationForest::build(Tree& tree, std::vector<int>& idx, int begin, int end, int depth,
                           int max_depth, std::mt19937_64& rng) {
  const int node_id = static_cast<int>(tree.nodes.size());
  tree.nodes.push_back(Node{});
  tree.nodes.back().size = end - begin;
  if (end - begin <= 1 || depth >= max_depth) return node_id;
  // Pick a feature that is not constant in this node (sklearn's splitter skips constant ones).
  std::vector<int> features(static_cast<std::size_t>(dims_));
  std::iota(features.begin(), features.end(), 0);
  std::shuffle(features.begin(), features.end(), rng);
  for (int f : features) {
    double lo = INFINITY, hi = -INFINITY;
    for (int i = begin; i < end; ++i) {
      const double v = data_[static_cast<std::size_t>(idx[i] * dims_ + f)];
      lo = std::min(lo, v);
      hi = std::max(hi, v);
    }
    if (!(hi > lo)) continue;
    std::uniform_real_distribution<double> uniform(lo, hi);
    const double split = uniform(rng);
    const auto mid_it = std::partition(idx.begin() + begin, idx.begin() + end, [&](int i) {
      return data_[static_cast<std::size_t>(i * dims_ + f)] < split;
    });
    const int mid = static_cast<int>(mid_it - idx.begin());
    if (mid == begin || mid == end) continue;  // split landed on the boundary value
    const int left = build(tree, idx, begin, mid, depth + 1, max_depth, rng);
    const int right = build(tree, idx, mid, end, depth + 1, max_depth, rng);
    Node& node = tree.nodes[static_cast<std::size_t>(node_id)];
    node.feature = f;
    node.split = split;
    node.left = left;
    node.right = right;
    return node_id;
  }
  return node_id;  // all features constant: a leaf holding identical points
}

double IsolationForest::path_length(const Tree& tree, const double* point) const {
  int id = 0;
  double depth = 0;
  while (tree.nodes[static_cast<std::size_t>(id)].feature >= 0) {
    const Node& n = tree.nodes[static_cast<std::size_t>(id)];
    id = point[n.feature] < n.split ? n.left : n.right;
    depth += 1.0;
  }
  return depth + isolation_average_path_length(tree.nodes[static_cast<std::size_t>(id)].size);
}

double IsolationForest::anomaly_score(const double* point) const {
  if (trees_.empty()) throw std::logic_error("IsolationForest: not fitted");
  double sum = 0;
  for (const auto& tree : trees_) sum += path_length(tree, point);
  const double mean = sum / static_cast<double>(trees_.size());
  const double c = isolation_average_path_length(sample_size_);
  return c > 0 ? std::pow(2.0, -mean / c) : 0.5;
}

std::vector<double> IsolationForest::anomaly_scores(const std::vector<double>& points) const {
  std::vector<double> out;
  for (std::size_t i = 0; i + static_cast<std::size_t>(dims_) <= points.size();
       i += static_cast<std::size_t>(dims_))
    out.push_back(anomaly_score(&points[i]));
  return out;
}

std::vector<bool> flag_outlier_stops(const std::vector<double>& bearings_rad,
                                     const std::vector<double>& stop_distances_m,
                                     const StopOutlierOptions& options) {
  if (bearings_rad.size() != stop_distances_m.size())
    throw std::invalid_argument("flag_outlier_stops: bearings and distances differ in length");
  const std::size_t n = stop_distances_m.size();
  std::vector<bool> outlier(n, false);
  if (static_cast<int>(n) < options.min_points_total) return outlier;

  std::map<long, std::vector<std::size_t>> bins;
  for (std::size_t i = 0; i < n; ++i)
    bins[std::lround(std::floor(bearings_rad[i] / options.bin_width_rad))].push_back(i);

  // Fits a forest on `fit_set` and judges the stops in `judged`.
  auto judge = [&](const std::vector<std::size_t>& fit_set, const std::vector<std::size_t>& judged,
                   std::uint64_t salt) {
    std::vector<double> values;
    for (auto i : fit_set) values.push_back(stop_distances_m[i]);
    IsolationForestOptions forest = options.forest;
    forest.seed = options.forest.seed ^ (salt * 0x9E3779B97F4A7C15ull);
    IsolationForest model(forest);
    model.fit(values);
    for (auto i : judged) outlier[i] = model.is_outlier(&stop_distances_m[i]);
  };

  std::vector<std::size_t> thin;
  for (const auto& [bin, members] : bins) {
    if (static_cast<int>(members.size()) >= options.min_points_per_bin)
      judge(members, members, static_cast<std::uint64_t>(bin + 1000));
    else
      thin.insert(thin.end(), members.begin(), members.end());
  }
  // Stops in thin bins are judged together, without the dense bins: a bearing with many stops at
  // its own distance must not make a legitimately different bearing look anomalous.
  if (static_cast<int>(thin.size()) >= options.min_points_total) judge(thin, thin, 0);
  return outlier;
}

}  // namespace proxbase::personalize

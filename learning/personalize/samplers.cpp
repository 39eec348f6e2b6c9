#include "proxbase/personalize/samplers.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>
#include <numeric>
#include <stdexcept>

#include "proxbase/personalize/scenario.hpp"

namespace proxbase::personalize {

namespace pr = proxbase::proxemics;

RandomSampler::RandomSampler(BearingRange range, std::uint64_t seed) : range_(range), rng_(seed) {
  if (!(range.max_rad > range.min_rad))
    throw std::invalid_argument("RandomSampler: empty bearing range");
}

std::vector<double> RandomSampler::next_batch(int n) {
  std::uniform_real_distribution<double> u(range_.min_rad, range_.max_rad);
  std::vector<double> out;
  for (int i = 0; i < n; ++i) out.push_back(u(rng_));
  return out;
}

std::unique_ptr<BearingSampler> make_random_sampler(BearingRange range, std::uint64_t seed) {
  return std::make_unique<RandomSampler>(range, seed);
}

void LogisticRegression::fit(const std::vector<pr::FeatureVector>& positives,
                             const std::vector<pr::FeatureVector>& negatives) {
  if (positives.empty() || negatives.empty())
    throw std::invalid_argument("LogisticRegression: both classes need examples");
  constexpr int kF = pr::kFeatureCount;
  const double total = static_cast<double>(positives.size() + negatives.size());
  for (int f = 0; f < kF; ++f) {
    double s = 0, s2 = 0;
    for (const auto* set : {&positives, &negatives})
      for (const auto& x : *set) {
        s += x[f];
        s2 += static_cast<double>(x[f]) * x[f];
      }
    mean_[f] = s / total;
    scale_[f] = std::sqrt(std::max(s2 / total - mean_[f] * mean_[f], 1e-12));
  }
  w_.fill(0.0);
  b_ = 0;
  // Class-balanced: each class carries half the total weight.
  const double wp = 0.5 / static_cast<double>(positives.size());
  const double wn = 0.5 / static_cast<double>(negatives.size());
  for (int it = 0; it < options_.iterations; ++it) {
    std::array<double, kF> g{};
    double gb = 0;
    auto accumulate = [&](const pr::FeatureVector& x, double y, double weight) {
      double z = b_;
      for (int f = 0; f < kF; ++f) z += w_[f] * (x[f] - mean_[f]) / scale_[f];
      const double err = (1.0 / (1.0 + std::exp(-z)) - y) * weight;
      for (int f = 0; f < kF; ++f) g[f] += err * (x[f] - mean_[f]) / scale_[f];
      gb += err;
    };
    for (const auto& x : positives) accumulate(x, 1.0, wp);
    for (const auto& x : negatives) accumulate(x, 0.0, wn);
    for (int f = 0; f < kF; ++f) w_[f] -= options_.learning_rate * (g[f] + options_.l2 * w_[f]);
    b_ -= options_.learning_rate * gb;
  }
}

double LogisticRegression::probability(const pr::FeatureVector& x) const {
  double z = b_;
  for (int f = 0; f < pr::kFeatureCount; ++f) z += w_[f] * (x[f] - mean_[f]) / scale_[f];
  return 1.0 / (1.0 + std::exp(-z));
}

AtlSampler::AtlSampler(const pr::Scene& base, std::vector<pr::FeatureVector> training_domain,
                       Options options)
    : options_(options), training_domain_(std::move(training_domain)), model_(options.model) {
  const double width = options_.range.max_rad - options_.range.min_rad;
  if (!(width > 0) || !(options_.group_width_rad > 0))
    throw std::invalid_argument("AtlSampler: empty bearing range or group width");
  const int groups = std::max(1, static_cast<int>(std::ceil(width / options_.group_width_rad - 1e-9)));
  std::mt19937_64 rng(options_.seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (int g = 0; g < groups; ++g) {
    const double lo = options_.range.min_rad + g * options_.group_width_rad;
    const double hi = std::min(options_.range.max_rad, lo + options_.group_width_rad);
    for (int k = 0; k < options_.candidates_per_group; ++k) {
      Candidate c;
      c.group = g;
      c.bearing_rad = lo + (hi - lo) * unit(rng);
      c.distance_m = options_.min_distance_m +
                     (options_.max_distance_m - options_.min_distance_m) * unit(rng);
      if (pr::compute_features(scene_on_ray(base, c.bearing_rad, c.distance_m), c.features) ==
          pr::FeatureStatus::kOk)
        pool_.push_back(c);
    }
  }
  if (pool_.empty()) throw std::invalid_argument("AtlSampler: no candidate fits in the room");
  if (training_domain_.empty())
    throw std::invalid_argument("AtlSampler: no training-domain (SocNav1 dev) scenarios");
  retrain();
}

void AtlSampler::retrain() {
  std::vector<pr::FeatureVector> application;
  application.reserve(pool_.size());
  for (const auto& c : pool_) application.push_back(c.features);
  model_.fit(application, training_domain_);
  for (auto& c : pool_) c.p_application = model_.probability(c.features);
}

std::vector<double> AtlSampler::next_batch(int n) {
  std::map<int, std::pair<double, int>> sums;  // group -> (sum p, count)
  std::map<int, const Candidate*> best;        // group -> most confident candidate
  for (const auto& c : pool_) {
    auto& s = sums[c.group];
    s.first += c.p_application;
    s.second += 1;
    auto& b = best[c.group];
    if (!b || c.p_application > b->p_application) b = &c;
  }
  std::vector<std::pair<double, int>> ranked;  // (mean p, group)
  for (const auto& [g, s] : sums) ranked.emplace_back(s.first / s.second, g);
  std::stable_sort(ranked.begin(), ranked.end(),
                   [](const auto& a, const auto& b) { return a.first > b.first; });
  std::vector<double> out;
  for (int i = 0; i < n; ++i)  // more requests than groups: go round again
    out.push_back(best[ranked[static_cast<std::size_t>(i) % ranked.size()].second]->bearing_rad);
  return out;
}

void AtlSampler::observe(const std::vector<LabelledTrial>& trials) {
  if (trials.empty()) return;
  for (const auto& t : trials) training_domain_.push_back(t.features);
  retrain();
}

// ---- ATL training domain file -----------------------------------------------------------------

namespace {

std::string training_domain_header() {
  std::string h;
  for (int i = 0; i < pr::kFeatureCount; ++i) {
    if (i > 0) h += ',';
    h += pr::kFeatureNames[static_cast<std::size_t>(i)];
  }
  return h;
}

}  // namespace

std::vector<pr::FeatureVector> load_training_domain(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("ATL training domain " + path.string() + ": cannot open");
  const auto fail = [&](int line, const std::string& why) {
    return std::runtime_error("ATL training domain " + path.string() + ":" +
                              std::to_string(line) + ": " + why);
  };
  std::vector<pr::FeatureVector> rows;
  bool header_seen = false;
  int line_number = 0;
  for (std::string line; std::getline(in, line);) {
    ++line_number;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty() || line[0] == '#') continue;
    if (!header_seen) {
      if (line != training_domain_header()) {
        throw fail(line_number, "header is not the 14 feature names in the model's order");
      }
      header_seen = true;
      continue;
    }
    pr::FeatureVector row{};
    std::stringstream ss(line);
    int column = 0;
    for (std::string cell; std::getline(ss, cell, ',');) {
      if (column >= pr::kFeatureCount) throw fail(line_number, "more than 14 columns");
      errno = 0;
      char* end = nullptr;
      const double v = std::strtod(cell.c_str(), &end);
      if (cell.empty() || end != cell.c_str() + cell.size() || errno != 0 || !std::isfinite(v)) {
        throw fail(line_number, "column " + std::to_string(column + 1) + " ('" + cell +
                                    "') is not a finite number");
      }
      row[static_cast<std::size_t>(column++)] = static_cast<float>(v);
    }
    if (column != pr::kFeatureCount) {
      throw fail(line_number, std::to_string(column) + " columns, expected 14");
    }
    rows.push_back(row);
  }
  if (!header_seen || rows.empty()) throw fail(line_number, "no rows");
  return rows;
}

void save_training_domain(const std::vector<pr::FeatureVector>& rows,
                          const std::filesystem::path& path, const std::string& comment) {
  const std::filesystem::path tmp = path.string() + ".tmp";
  {
    std::ofstream out(tmp, std::ios::trunc);
    std::stringstream c(comment);
    for (std::string line; std::getline(c, line);) out << "# " << line << "\n";
    out << training_domain_header() << "\n";
    char buf[32];
    for (const auto& row : rows) {
      for (int i = 0; i < pr::kFeatureCount; ++i) {
        // %.9g: a float survives the round trip exactly.
        std::snprintf(buf, sizeof buf, "%.9g", static_cast<double>(row[static_cast<std::size_t>(i)]));
        out << (i > 0 ? "," : "") << buf;
      }
      out << "\n";
    }
    out.flush();
    if (!out) throw std::runtime_error("cannot write " + tmp.string());
  }
  std::filesystem::rename(tmp, path);
}

}  // namespace proxbase::personalize

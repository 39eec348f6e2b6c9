#include "proxbase/mapping/kde.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <string>

namespace proxbase::mapping {

namespace {

void require_finite(const std::vector<double>& v, const char* what) {
  for (double x : v)
    if (!std::isfinite(x)) throw MappingError(std::string(what) + ": a value is not finite");
}

// log(sum_i exp(a_i)) without overflow or underflow.
double log_sum_exp(const std::vector<double>& a) {
  const double top = *std::max_element(a.begin(), a.end());
  if (!std::isfinite(top)) return top;
  double s = 0;
  for (double v : a) s += std::exp(v - top);
  return top + std::log(s);
}

}  // namespace

GaussianKde::GaussianKde(std::vector<double> points, double bandwidth_m)
    : points_(std::move(points)), h_(bandwidth_m) {
  if (points_.empty()) throw MappingError("GaussianKde: no points");
  require_finite(points_, "GaussianKde");
  if (!(h_ > 0) || !std::isfinite(h_))
    throw MappingError("GaussianKde: bandwidth must be a finite value > 0");
}

double GaussianKde::density(double x) const { return std::exp(log_density(x)); }

double GaussianKde::log_density(double x) const {
  std::vector<double> a;
  a.reserve(points_.size());
  for (double p : points_) {
    const double z = (x - p) / h_;
    a.push_back(-0.5 * z * z);
  }
  const double norm = std::log(static_cast<double>(points_.size()) * h_ *
                               std::sqrt(2.0 * std::numbers::pi));
  return log_sum_exp(a) - norm;
}

double GaussianKde::mode() const {
  const auto [lo_it, hi_it] = std::minmax_element(points_.begin(), points_.end());
  const double lo = *lo_it - 3 * h_, hi = *hi_it + 3 * h_;
  double best_x = lo, best = -std::numeric_limits<double>::infinity();
  for (int i = 0; i < kModeGridPoints; ++i) {
    const double x = lo + (hi - lo) * i / (kModeGridPoints - 1);
    const double v = log_density(x);
    if (v > best) {
      best = v;
      best_x = x;
    }
  }
  // Mean-shift from the best grid point. Weights are taken relative to the nearest point's
  // so that they cannot all underflow to zero.
  double x = best_x;
  for (int it = 0; it < 500; ++it) {
    double nearest = std::numeric_limits<double>::infinity();
    for (double p : points_) nearest = std::min(nearest, (x - p) * (x - p));
    double sw = 0, swx = 0;
    for (double p : points_) {
      const double w = std::exp(-((x - p) * (x - p) - nearest) / (2 * h_ * h_));
      sw += w;
      swx += w * p;
    }
    const double next = swx / sw;
    const bool done = std::abs(next - x) < 1e-10 * std::max(1.0, std::abs(x));
    x = next;
    if (done) break;
  }
  // Mean-shift never descends; keep the grid point should rounding say otherwise.
  return log_density(x) >= best ? x : best_x;
}

double loo_log_likelihood(const std::vector<std::vector<double>>& samples, double h) {
  if (!(h > 0) || !std::isfinite(h))
    throw MappingError("loo_log_likelihood: bandwidth must be a finite value > 0");
  double total = 0;
  int used = 0;
  std::vector<double> a;
  for (const auto& s : samples) {
    require_finite(s, "loo_log_likelihood");
    if (s.size() < 2) continue;
    ++used;
    const double norm = std::log(static_cast<double>(s.size() - 1) * h *
                                 std::sqrt(2.0 * std::numbers::pi));
    for (std::size_t i = 0; i < s.size(); ++i) {
      a.clear();
      for (std::size_t j = 0; j < s.size(); ++j) {
        if (j == i) continue;
        const double z = (s[i] - s[j]) / h;
        a.push_back(-0.5 * z * z);
      }
      total += log_sum_exp(a) - norm;
    }
  }
  if (used == 0)
    throw MappingError("loo_log_likelihood: no sample has two points to leave one out of");
  return total;
}

BandwidthChoice choose_bandwidth_loo(const std::vector<std::vector<double>>& samples, double lo,
                                     double hi, int steps) {
  if (!(lo > 0) || !(hi >= lo) || steps < 1 || !std::isfinite(hi))
    throw MappingError("choose_bandwidth_loo: need 0 < lo <= hi and steps >= 1");
  BandwidthChoice c;
  c.loo_log_likelihood = -std::numeric_limits<double>::infinity();
  for (int i = 0; i < steps; ++i) {
    const double h = steps == 1 ? lo : lo * std::pow(hi / lo, static_cast<double>(i) / (steps - 1));
    const double score = loo_log_likelihood(samples, h);
    c.grid.push_back(h);
    c.scores.push_back(score);
    if (score >= c.loo_log_likelihood) {
      c.loo_log_likelihood = score;
      c.bandwidth_m = h;
    }
  }
  return c;
}

}  // namespace proxbase::mapping

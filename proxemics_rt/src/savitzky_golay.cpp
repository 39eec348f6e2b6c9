#include "proxbase/proxemics/savitzky_golay.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

namespace proxbase::proxemics {

SavitzkyGolay::SavitzkyGolay() noexcept { coefficients_[0] = 1.0f; }

bool SavitzkyGolay::configure(int window, int order, std::string* error) {
  auto fail = [&](const std::string& why) {
    if (error) *error = why;
    return false;
  };
  if (window < 1 || window > kSgMaxWindow || window % 2 == 0) {
    return fail("Savitzky-Golay window must be odd and in [1, " + std::to_string(kSgMaxWindow) +
                "], got " + std::to_string(window));
  }
  if (order < 0 || order >= window) {
    return fail("Savitzky-Golay order must be in [0, window), got order " +
                std::to_string(order) + " for window " + std::to_string(window));
  }
  // Positions scaled to [-1, 1] keep the Vandermonde matrix well conditioned for high orders.
  const int half = (window - 1) / 2;
  Eigen::MatrixXd a(window, order + 1);
  for (int p = 0; p < window; ++p) {
    const double t = half == 0 ? 0.0 : static_cast<double>(p - half) / half;
    double power = 1.0;
    for (int k = 0; k <= order; ++k, power *= t) a(p, k) = power;
  }
  // H = Q1 Q1^T with Q1 the thin Q of A: the orthogonal projector onto the polynomial space.
  Eigen::HouseholderQR<Eigen::MatrixXd> qr(a);
  const Eigen::MatrixXd q1 = qr.householderQ() * Eigen::MatrixXd::Identity(window, order + 1);
  const Eigen::MatrixXd hat = q1 * q1.transpose();
  window_ = window;
  order_ = order;
  coefficients_.fill(0.0f);
  for (int p = 0; p < window; ++p) {
    for (int j = 0; j < window; ++j) {
      coefficients_[static_cast<std::size_t>(p * window + j)] = static_cast<float>(hat(p, j));
    }
  }
  return true;
}

// RT
void SavitzkyGolay::apply(const float* in, float* out, int n) const noexcept {
  std::array<float, kSgMaxWindow> tmp{};  // lets in == out
  if (n <= 0 || n > kSgMaxWindow) return;
  if (n < window_ || window_ == 1) {
    for (int i = 0; i < n; ++i) out[i] = in[i];
    return;
  }
  const int w = window_;
  const int half = (w - 1) / 2;
  auto row_dot = [&](int position, int first) noexcept {
    const float* c = &coefficients_[static_cast<std::size_t>(position * w)];
    float s = 0.0f;
    for (int j = 0; j < w; ++j) s += c[j] * in[first + j];
    return s;
  };
  for (int i = 0; i < half; ++i) tmp[static_cast<std::size_t>(i)] = row_dot(i, 0);
  for (int i = half; i < n - half; ++i) tmp[static_cast<std::size_t>(i)] = row_dot(half, i - half);
  for (int i = n - half; i < n; ++i) {
    tmp[static_cast<std::size_t>(i)] = row_dot(i - (n - w), n - w);
  }
  for (int i = 0; i < n; ++i) out[i] = tmp[static_cast<std::size_t>(i)];
}

void SavitzkyGolay::expectation_weights(int n, double* mass, double* moment) const noexcept {
  for (int j = 0; j < n; ++j) mass[j] = moment[j] = 0.0;
  if (n < window_ || window_ == 1) {
    for (int j = 0; j < n; ++j) {
      mass[j] = 1.0;
      moment[j] = j;
    }
    return;
  }
  const int w = window_;
  const int half = (w - 1) / 2;
  for (int k = 0; k < n; ++k) {
    int position = half;
    int first = k - half;
    if (k < half) {
      position = k;
      first = 0;
    } else if (k >= n - half) {
      position = k - (n - w);
      first = n - w;
    }
    for (int j = 0; j < w; ++j) {
      const double c = coefficient(position, j);
      mass[first + j] += c;
      moment[first + j] += c * k;
    }
  }
}

// RT
float score_from_distribution(const std::array<float, kScoreClasses>& p, ScoreMode mode) noexcept {
  double mass = 0.0;
  double moment = 0.0;
  int best = 0;
  for (int k = 0; k < kScoreClasses; ++k) {
    const float v = p[static_cast<std::size_t>(k)];
    if (!std::isfinite(v)) return std::nanf("");
    mass += v;
    moment += static_cast<double>(k) * v;
    if (v > p[static_cast<std::size_t>(best)]) best = k;
  }
  if (!(mass > 0.0)) return std::nanf("");
  if (mode == ScoreMode::kArgmax) return static_cast<float>(best);
  return static_cast<float>(std::clamp(moment / mass, 0.0, 100.0));
}

}  // namespace proxbase::proxemics

#include "proxbase/mapping/gp.hpp"

#include <cmath>
#include <limits>
#include <numbers>
#include <numeric>
#include <string>

namespace proxbase::mapping {

double RqKernel::operator()(double a, double b) const noexcept {
  const double d = a - b;
  return signal_variance * std::pow(1.0 + d * d / (2.0 * alpha * length_scale * length_scale), -alpha);
}

namespace {

void require_data(const std::vector<double>& x, const std::vector<double>& y, const char* who) {
  if (x.size() != y.size())
    throw MappingError(std::string(who) + ": x and y differ in size");
  if (x.empty()) throw MappingError(std::string(who) + ": no training points");
  for (std::size_t i = 0; i < x.size(); ++i)
    if (!std::isfinite(x[i]) || !std::isfinite(y[i]))
      throw MappingError(std::string(who) + ": a training value is not finite");
}

bool positive_finite(double v) { return v > 0 && std::isfinite(v); }

Eigen::MatrixXd gram(const std::vector<double>& x, const RqKernel& k, double diagonal) {
  const auto n = static_cast<Eigen::Index>(x.size());
  Eigen::MatrixXd m(n, n);
  for (Eigen::Index i = 0; i < n; ++i) {
    for (Eigen::Index j = 0; j <= i; ++j) m(i, j) = m(j, i) = k(x[i], x[j]);
    m(i, i) += diagonal;
  }
  return m;
}

double mean_of(const std::vector<double>& v) {
  return std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size());
}

}  // namespace

GaussianProcess::GaussianProcess(std::vector<double> x, std::vector<double> y, GpHyper hyper)
    : x_(std::move(x)), y_(std::move(y)), hyper_(hyper) {
  require_data(x_, y_, "GaussianProcess");
  const auto& k = hyper_.kernel;
  if (!positive_finite(k.length_scale) || !positive_finite(k.alpha) ||
      !positive_finite(k.signal_variance) || !(hyper_.noise_variance >= 0) ||
      !std::isfinite(hyper_.noise_variance))
    throw MappingError("GaussianProcess: hyper-parameters must be finite and > 0");
  mean_ = mean_of(y_);
  llt_.compute(gram(x_, k, hyper_.noise_variance));
  if (llt_.info() != Eigen::Success)
    throw MappingError("GaussianProcess: the kernel matrix is not positive definite (raise the "
                       "noise variance)");
  const auto n = static_cast<Eigen::Index>(y_.size());
  Eigen::VectorXd r(n);
  for (Eigen::Index i = 0; i < n; ++i) r(i) = y_[static_cast<std::size_t>(i)] - mean_;
  weights_ = llt_.solve(r);
  const Eigen::MatrixXd l = llt_.matrixL();
  const double log_det = 2.0 * l.diagonal().array().log().sum();
  lml_ = -0.5 * r.dot(weights_) - 0.5 * log_det -
         0.5 * static_cast<double>(n) * std::log(2.0 * std::numbers::pi);
}

double GaussianProcess::predict(double x) const {
  double s = mean_;
  for (std::size_t i = 0; i < x_.size(); ++i)
    s += hyper_.kernel(x, x_[i]) * weights_(static_cast<Eigen::Index>(i));
  return s;
}

double GaussianProcess::predict_variance(double x) const {
  const auto n = static_cast<Eigen::Index>(x_.size());
  Eigen::VectorXd k(n);
  for (Eigen::Index i = 0; i < n; ++i) k(i) = hyper_.kernel(x, x_[static_cast<std::size_t>(i)]);
  const Eigen::VectorXd v = llt_.matrixL().solve(k);
  return std::max(0.0, hyper_.kernel(x, x) - v.squaredNorm());
}

GpFit fit_gp_marginal_likelihood(const std::vector<double>& x, const std::vector<double>& y,
                                 const GpGrid& grid) {
  require_data(x, y, "fit_gp_marginal_likelihood");
  if (x.size() < 2) throw MappingError("fit_gp_marginal_likelihood: need at least 2 points");
  const auto n = static_cast<Eigen::Index>(x.size());
  const double m = mean_of(y);
  Eigen::VectorXd r(n);
  for (Eigen::Index i = 0; i < n; ++i) r(i) = y[static_cast<std::size_t>(i)] - m;
  GpFit best;
  best.log_marginal_likelihood = -std::numeric_limits<double>::infinity();
  bool found = false;
  for (double l : grid.length_scales)
    for (double a : grid.alphas)
      for (double ratio : grid.noise_ratios) {
        ++best.candidates;
        RqKernel unit{l, a, 1.0};
        Eigen::LLT<Eigen::MatrixXd> llt(gram(x, unit, ratio));
        if (llt.info() != Eigen::Success) continue;
        const Eigen::VectorXd w = llt.solve(r);
        // All targets equal: any signal variance explains them; keep the smallest that the
        // grid allows instead of dividing by zero.
        const double s2 = std::max(r.dot(w) / static_cast<double>(n), 1e-12);
        const Eigen::MatrixXd lower = llt.matrixL();
        const double log_det_r = 2.0 * lower.diagonal().array().log().sum();
        const double lml = -0.5 * static_cast<double>(n) * (std::log(s2) + 1.0) -
                           0.5 * log_det_r -
                           0.5 * static_cast<double>(n) * std::log(2.0 * std::numbers::pi);
        if (std::isfinite(lml) && lml > best.log_marginal_likelihood) {
          found = true;
          best.log_marginal_likelihood = lml;
          best.hyper.kernel = RqKernel{l, a, s2};
          best.hyper.noise_variance = ratio * s2;
        }
      }
  if (!found)
    throw MappingError("fit_gp_marginal_likelihood: no grid point gave a positive definite kernel");
  return best;
}

}  // namespace proxbase::mapping

// Gaussian process regression in one input with a rational quadratic kernel (the study's
// appendix: scikit-learn's GaussianProcessRegressor with a RationalQuadratic kernel).
//
// Why our own code: Debian ships no well-kept C++ GP library (scikit-learn, the study's, is
// Python; libgp and limbo are not packaged). This is a small implementation on Eigen (Cholesky
// by Eigen::LLT), checked against closed-form cases (tests/mapping/gp_test.cpp).
//
// Model: y = m + f(x) + e, f ~ GP(0, k), e ~ N(0, noise_variance), with
//   k(x, x') = signal_variance * (1 + (x - x')^2 / (2 alpha l^2))^(-alpha)
// (scikit-learn's RationalQuadratic times a ConstantKernel; "alpha" here is the kernel's shape
// parameter, not scikit-learn's GPR `alpha`, which is our noise_variance). The prior mean m is
// a constant: the mean of the training targets. Far from every training input the prediction
// goes back to m, so a mapping never extrapolates a trend it has not seen.
#pragma once

#include <Eigen/Dense>
#include <vector>

#include "proxbase/mapping/kde.hpp"  // MappingError

namespace proxbase::mapping {

struct RqKernel {
  double length_scale = 1.0;    // l, same unit as x (m)
  double alpha = 1.0;           // shape; alpha -> infinity is the squared-exponential kernel
  double signal_variance = 1.0; // m^2
  double operator()(double a, double b) const noexcept;
};

struct GpHyper {
  RqKernel kernel;
  double noise_variance = 1e-2;  // m^2, on the diagonal
};

class GaussianProcess {
 public:
  // Throws MappingError when x and y differ in size, are empty, hold a non-finite value, or the
  // hyper-parameters are not finite and > 0 (noise_variance may be 0 only if K stays positive
  // definite: the factorisation is checked).
  GaussianProcess(std::vector<double> x, std::vector<double> y, GpHyper hyper);

  double predict(double x) const;                // posterior mean
  double predict_variance(double x) const;       // posterior variance of f(x) (no noise)
  // log p(y | x, hyper) with the constant mean subtracted.
  double log_marginal_likelihood() const noexcept { return lml_; }

  const GpHyper& hyper() const noexcept { return hyper_; }
  double prior_mean() const noexcept { return mean_; }
  const std::vector<double>& x() const noexcept { return x_; }
  const std::vector<double>& y() const noexcept { return y_; }

 private:
  std::vector<double> x_, y_;
  GpHyper hyper_;
  double mean_ = 0;
  Eigen::LLT<Eigen::MatrixXd> llt_;
  Eigen::VectorXd weights_;  // K^-1 (y - m)
  double lml_ = 0;
};

struct GpGrid {
  std::vector<double> length_scales = {0.05, 0.1, 0.2, 0.3, 0.5, 1.0, 2.0, 5.0};
  std::vector<double> alphas = {0.1, 0.3, 1.0, 3.0, 10.0, 30.0};
  // noise variance as a fraction of the signal variance (see fit_gp_marginal_likelihood)
  std::vector<double> noise_ratios = {1e-4, 1e-3, 1e-2, 3e-2, 0.1, 0.3, 1.0};
};

struct GpFit {
  GpHyper hyper;
  double log_marginal_likelihood = 0;
  int candidates = 0;  // grid points tried
};

// Chooses the hyper-parameters by the log marginal likelihood over the grid, the signal
// variance profiled out in closed form (for K = s2 (R + r I): s2_hat = y'(R + r I)^-1 y / n).
// Why the marginal likelihood and not cross-validation: it is what scikit-learn's GPR, the
// study's, maximises (the study's "alpha and length 1" are that optimiser's starting values);
// it uses every point instead of folds of a dozen people; and it is one Cholesky per candidate.
// Throws MappingError on fewer than 2 points or non-finite values.
GpFit fit_gp_marginal_likelihood(const std::vector<double>& x, const std::vector<double>& y,
                                 const GpGrid& grid = {});

}  // namespace proxbase::mapping

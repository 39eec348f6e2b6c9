// One-dimensional Gaussian kernel density estimate of a person's stop distances and its mode
// (the study's appendix: "the point corresponding with the maximum density estimated" is the
// estimated stopping distance; Gao et al. before it).
//
// Why our own code: Debian ships no well-kept C++ KDE library (scikit-learn's KernelDensity,
// which the study used, is Python). This is a few lines on the standard library, tested against
// closed-form cases (tests/mapping/kde_test.cpp).
//
// Density: f(x) = 1/(n h sqrt(2 pi)) * sum_i exp(-(x - x_i)^2 / (2 h^2)), bandwidth h in metres.
// Mode: the maximum of f on a grid over [min - 3h, max + 3h] (kModeGridPoints points, so every
// local maximum wider than the grid step is seen), refined by mean-shift from the best grid point.
// For a Gaussian kernel mean-shift is the fixed-point iteration x <- sum w_i x_i / sum w_i,
// w_i = exp(-(x - x_i)^2 / 2h^2), which climbs monotonically to the stationary point of that
// hill, so the refined mode is never lower than the grid's best point.
#pragma once

#include <stdexcept>
#include <vector>

namespace proxbase::mapping {

// Bad input (empty sample, a non-finite value, a bandwidth <= 0, too few people ...), named.
class MappingError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

inline constexpr int kModeGridPoints = 512;

class GaussianKde {
 public:
  // Throws MappingError on an empty sample, a non-finite value or a bandwidth that is not > 0.
  GaussianKde(std::vector<double> points, double bandwidth_m);

  double density(double x) const;
  double log_density(double x) const;  // stable for x far from every point
  double mode() const;

  double bandwidth() const noexcept { return h_; }
  const std::vector<double>& points() const noexcept { return points_; }

 private:
  std::vector<double> points_;
  double h_;
};

// Leave-one-out log-likelihood of the samples under a KDE of bandwidth h: for every sample of
// at least two points, sum over its points of log f_{-i}(x_i), where f_{-i} is the KDE of the
// other points of that sample. Samples with a single point carry no information and are
// skipped. Throws MappingError when no sample has two points, or on non-finite values.
double loo_log_likelihood(const std::vector<std::vector<double>>& samples, double bandwidth_m);

struct BandwidthChoice {
  double bandwidth_m = 0;
  double loo_log_likelihood = 0;
  std::vector<double> grid;    // the bandwidths tried, ascending
  std::vector<double> scores;  // their LOO log-likelihood
};

// Why one bandwidth for all samples: a (person, bearing bin, condition) group holds a handful of
// stops, far too few for a per-group choice; the noise of a stop (reaction time, attention) is
// alike across groups, so the pooled LOO likelihood chooses one h for the whole store.
// The grid: log-spaced, `steps` points from lo to hi (defaults 1 cm .. 1 m, 25 points).
// Ties go to the larger bandwidth (the smoother estimate).
BandwidthChoice choose_bandwidth_loo(const std::vector<std::vector<double>>& samples,
                                     double lo_m = 0.01, double hi_m = 1.0, int steps = 25);

}  // namespace proxbase::mapping

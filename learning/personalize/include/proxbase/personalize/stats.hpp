// Statistics for the study report (the study's Table I and its post-hoc analyses), with the
// distributions from Boost.Math.
#pragma once

#include <vector>

namespace proxbase::personalize {

struct PairedTTest {
  double mean_a = 0, sd_a = 0, mean_b = 0, sd_b = 0;  // sd: sample (n - 1)
  double t = 0;
  int df = 0;
  double p_lower = 0;  // H1: mean(a - b) < 0 (the study's lower-tailed test)
};
PairedTTest paired_t_test_lower(const std::vector<double>& a, const std::vector<double>& b);

struct Correlation {
  double r = 0;
  double p_two_sided = 1;  // t approximation with n - 2 df
  int df = 0;
};
Correlation spearman(const std::vector<double>& x, const std::vector<double>& y);

// Kolmogorov-Smirnov statistics.
double ks_statistic_uniform(std::vector<double> x, double lo, double hi);  // one-sample vs U(lo,hi)
double ks_statistic_two_sample(std::vector<double> a, std::vector<double> b);

double mean(const std::vector<double>& x);
double sample_sd(const std::vector<double>& x);
double median(std::vector<double> x);

}  // namespace proxbase::personalize

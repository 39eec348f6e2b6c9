// Savitzky-Golay smoothing of the 101-class score distribution, and the distribution -> score
// step shared by the RT engine and the offline evaluation (one implementation, so training-side
// dev figures and on-robot predictions agree).
//
// Method: for window w (odd) and polynomial order m < w, the least-squares fit of a degree-m
// polynomial to w consecutive samples is linear in the samples. configure() computes, once and
// off the RT path, the w x w "hat" matrix H = A (A^T A)^-1 A^T (A the Vandermonde matrix of the
// window positions, solved by Householder QR in double precision): row p of H gives the fitted
// value at window position p.
//   * interior outputs (a full window centred on them): row (w-1)/2, the usual SG convolution;
//   * the first (w-1)/2 outputs: the polynomial fitted to the FIRST full window, evaluated at the
//     output's position (rows 0..(w-1)/2-1), and symmetrically for the last (w-1)/2 outputs with
//     the LAST full window. This is scipy.signal.savgol_filter(..., mode='interp').
// Caveat measured on SocNav1 (docs/design.md §5): a wide window with order 1 fits a line over the last
// 61 classes, which can drag a peak near 100 to the edge; the model file chooses the parameters.
#pragma once

#include <array>
#include <cstddef>
#include <string>

#include "proxbase/proxemics/model_file.hpp"

namespace proxbase::proxemics {

inline constexpr int kSgMaxWindow = kScoreClasses;  // 101

class SavitzkyGolay {
 public:
  SavitzkyGolay() noexcept;  // window 1: identity

  // Non-RT (allocates temporaries). window odd, 1 <= window <= kSgMaxWindow, 0 <= order < window.
  // On failure returns false, writes why into *error (when given) and keeps the previous filter.
  bool configure(int window, int order, std::string* error = nullptr);

  // RT. Smooths in[0..n) into out[0..n) (in == out is allowed). n <= kSgMaxWindow. When
  // n < window there is no full window to fit: out = in (documented pass-through).
  void apply(const float* in, float* out, int n) const noexcept;

  int window() const noexcept { return window_; }
  int order() const noexcept { return order_; }
  // Weight of window sample `tap` in the fitted value at window position `position` (both
  // 0..window-1); position (window-1)/2 is the interior convolution kernel.
  float coefficient(int position, int tap) const noexcept {
    return coefficients_[static_cast<std::size_t>(position * window_ + tap)];
  }
  // Non-RT. Column sums of the full n x n smoothing matrix: mass[j] = sum_k H_kj and
  // moment[j] = sum_k k H_kj, so sum_k s_k = mass . p and sum_k k s_k = moment . p.
  void expectation_weights(int n, double* mass, double* moment) const noexcept;

 private:
  int window_ = 1;
  int order_ = 0;
  std::array<float, static_cast<std::size_t>(kSgMaxWindow) * kSgMaxWindow> coefficients_{};
};

// RT. The score (0..100) of a (possibly smoothed) distribution s over the kScoreClasses classes:
//   expectation = sum_k k s_k / sum_k s_k, clamped to [0, 100];  argmax = the first maximal k.
// s is used as it is, negative SG undershoots included: the expectation is then LINEAR in the
// unsmoothed distribution p (s = H p), which lets the engine fold the filter into two dot
// products (Engine computes exactly this, to float rounding). Non-finite entries or
// sum_k s_k <= 0 yield NaN (callers treat it as "unknown").
float score_from_distribution(const std::array<float, kScoreClasses>& p, ScoreMode mode) noexcept;

}  // namespace proxbase::proxemics

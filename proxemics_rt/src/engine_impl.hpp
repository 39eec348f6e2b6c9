// Definitions of the engine's RT members: ISA selection, the forward passes, scoring and
// smoothing (private to proxbase_proxemics_rt; engine.cpp instantiates the default network).
#pragma once

#include "engine_kernels.hpp"
#include "engine_neon_kernels.hpp"
#include "engine_neon_q8_kernels.hpp"
#include "engine_q8_kernels.hpp"

#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wpsabi"

namespace proxbase::proxemics {

template <int... Dims>
bool Engine<Dims...>::force_precision(EnginePrecision precision) noexcept {
  if (!precision_supported(precision)) return false;
  precision_ = precision;
  return true;
}

template <int... Dims>
bool Engine<Dims...>::force_isa(EngineIsa isa) noexcept {
  if (!isa_supported(isa)) return false;
  isa_ = isa;
  return true;
}

template <int... Dims>
template <int W>
void Engine<Dims...>::forward_one(const float* x, float* logits) const noexcept {
  alignas(64) float a[kMaxWidth];
  alignas(64) float b[kMaxWidth];
  const float* in = x;
  [&]<std::size_t... L>(std::index_sequence<L...>) {
    (
        [&] {
          constexpr int l = static_cast<int>(L);
          constexpr int kIn = kDims[L];
          constexpr int kOutPad = padded(l + 1);
          constexpr bool kLast = l + 1 == kLayerCount;
          float* out = kLast ? logits : (l % 2 == 0 ? a : b);
          engine_detail::dense_one<W, kIn, kOutPad, !kLast>(in, params_.data() + weight_offset(l),
                                                            params_.data() + bias_offset(l), out);
          in = out;
        }(),
        ...);
  }(std::make_index_sequence<kLayerCount>{});
}

template <int... Dims>
template <int W, int Rows>
void Engine<Dims...>::forward_tile(const float* x, float* logits) const noexcept {
  alignas(64) float a[Rows * kMaxWidth];
  alignas(64) float b[Rows * kMaxWidth];
  const float* in = x;
  [&]<std::size_t... L>(std::index_sequence<L...>) {
    (
        [&] {
          constexpr int l = static_cast<int>(L);
          constexpr int kIn = kDims[L];
          constexpr int kInStride = padded(l);
          constexpr int kOutPad = padded(l + 1);
          constexpr bool kLast = l + 1 == kLayerCount;
          float* out = kLast ? logits : (l % 2 == 0 ? a : b);
          engine_detail::dense_tile<W, Rows, kIn, kInStride, kOutPad, !kLast>(
              in, params_.data() + weight_offset(l), params_.data() + bias_offset(l), out);
          in = out;
        }(),
        ...);
  }(std::make_index_sequence<kLayerCount>{});
}

template <int... Dims>
template <int W>
void Engine<Dims...>::score_one_impl(const float* x, float* e, float* mass, float* moment,
                                     float* am) const noexcept {
  forward_one<W>(x, e);
  engine_detail::softmax_moments<W, kOutP>(e, mass_.data(), moment_.data(), mass, moment);
  if (score_mode_ == ScoreMode::kArgmax) *am = argmax_fast<W>(e, *mass);
}

// Every row of a tile goes through the same operations in the same order whatever Rows is (the
// register blocking only changes which rows share a weight load), so a row's score does not
// depend on the tile it was batched in.
template <int... Dims>
template <int W, int Rows>
void Engine<Dims...>::score_tile_impl(const float* x, float* e, float* mass, float* moment,
                                      float* am) const noexcept {
  forward_tile<W, Rows>(x, e);
  for (int r = 0; r < Rows; ++r) {
    engine_detail::softmax_moments<W, kOutP>(e + r * kOutP, mass_.data(), moment_.data(),
                                             mass + r, moment + r);
    if (score_mode_ == ScoreMode::kArgmax) am[r] = argmax_fast<W>(e + r * kOutP, mass[r]);
  }
}

// RT. argmax_score's fast check in the ISA's own target: SG(e) over the interior with the
// centre row (vector FMAs; the edges row by row), its first maximum, and the near-tie count
// against argmax_tol_. FMA rounds differently from the full path's multiply-then-add, but by
// less than the (w + 3) 2^-24 A_i that argmax_tol_ / 8 already allows, so a class clear of every
// other by argmax_tol_ is the full path's argmax too; otherwise (a near tie or a non-finite
// class) argmax_score redoes it with the full path's operations, compiled without FMA.
template <int... Dims>
template <int W>
float Engine<Dims...>::argmax_fast(const float* e, float mass) const noexcept {
  using V = engine_detail::Vec<W>;
  using IV = engine_detail::IVec<W>;
  constexpr int n = kScoreClasses;
  if (!(mass > 0.0f)) return std::numeric_limits<float>::quiet_NaN();
  const int w = sg_.window();
  alignas(64) float s[kOutP];
  if (w == 1 || n < w) return argmax_score(e, mass);
  const int half = (w - 1) / 2;
  // e shifted by half, zero around it: the vector loop reads up to ext[kOutP + w - 2].
  alignas(64) float ext[kOutP + kSgMaxWindow];
  for (int k = 0; k < half; ++k) ext[k] = 0.0f;
  std::memcpy(ext + half, e, sizeof(float) * n);
  for (int k = half + n; k < kOutP + w - 1; ++k) ext[k] = 0.0f;
#pragma GCC unroll 8
  for (int v = 0; v < kOutP / W; ++v) {
    V acc = V{};
    for (int j = 0; j < w; ++j) acc += sg_center_[static_cast<std::size_t>(j)] *
                                       engine_detail::load<W>(ext + v * W + j);
    engine_detail::store<W>(s + v * W, acc);
  }
  for (int i = 0; i < half; ++i) {
    float acc = 0.0f;
    for (int j = 0; j < w; ++j) acc += sg_.coefficient(i, j) * e[j];
    s[i] = acc;
  }
  for (int i = n - half; i < n; ++i) {
    float acc = 0.0f;
    for (int j = 0; j < w; ++j) acc += sg_.coefficient(i - (n - w), j) * e[n - w + j];
    s[i] = acc;
  }
  for (int k = n; k < kOutP; ++k) s[k] = std::numeric_limits<float>::lowest();
  // Per lane: its maximum and the first vector that holds it (strictly greater replaces).
  V m = engine_detail::load<W>(s);
  IV first = IV{};
  V total = V{};
#pragma GCC unroll 8
  for (int v = 0; v < kOutP / W; ++v) {
    const V x = engine_detail::load<W>(s + v * W);
    const IV greater = x > m;
    m = greater ? x : m;
    first = greater ? IV{} + v : first;
    total += x - x;  // 0 for a finite lane, NaN for a non-finite one
  }
  float mx = m[0];
  for (int i = 1; i < W; ++i) mx = m[i] > mx ? m[i] : mx;
  if (!(engine_detail::hsum<W>(total) == 0.0f) || !std::isfinite(mx)) return argmax_score(e, mass);
  const V bar = engine_detail::splat<W>(mx - argmax_tol_);
  IV close = IV{};
#pragma GCC unroll 8
  for (int v = 0; v < kOutP / W; ++v) close += engine_detail::load<W>(s + v * W) >= bar;
  int near = 0;  // comparisons give -1 per lane at or above the bar
  for (int i = 0; i < W; ++i) near -= close[i];
  if (near > 1) return argmax_score(e, mass);
  // The first class at the maximum: the least first index over the lanes that reach it.
  int best = n;
  for (int i = 0; i < W; ++i) {
    const int k = first[i] * W + i;
    if (m[i] == mx && k < best) best = k;
  }
  return static_cast<float>(best);
}

// The per-ISA kernel sets: the same generic-vector code, compiled for each target.
template <int... Dims>
void Engine<Dims...>::score_one_portable(const float* x, float* e, float* m, float* mo,
                                         float* am) const noexcept {
  score_one_impl<4>(x, e, m, mo, am);
}
template <int... Dims>
void Engine<Dims...>::score_one_avx2(const float* x, float* e, float* m, float* mo,
                                     float* am) const noexcept {
  score_one_impl<8>(x, e, m, mo, am);
}
template <int... Dims>
void Engine<Dims...>::score_one_avx512(const float* x, float* e, float* m, float* mo,
                                       float* am) const noexcept {
  score_one_impl<16>(x, e, m, mo, am);
}
template <int... Dims>
template <int Rows>
void Engine<Dims...>::score_tile_portable(const float* x, float* e, float* m, float* mo,
                                          float* am) const noexcept {
  score_tile_impl<4, Rows>(x, e, m, mo, am);
}
template <int... Dims>
template <int Rows>
void Engine<Dims...>::score_tile_avx2(const float* x, float* e, float* m, float* mo,
                                      float* am) const noexcept {
  score_tile_impl<8, Rows>(x, e, m, mo, am);
}
template <int... Dims>
template <int Rows>
void Engine<Dims...>::score_tile_avx512(const float* x, float* e, float* m, float* mo,
                                        float* am) const noexcept {
  score_tile_impl<16, Rows>(x, e, m, mo, am);
}

// RT. One tile of Rows rows through the selected kernel set.
template <int... Dims>
template <int Rows>
void Engine<Dims...>::score_tile(const float* x, float* e, float* m, float* mo, float* am,
                                 [[maybe_unused]] bool int8) const noexcept {
#if PROXBASE_ENGINE_HAS_Q8
  if (int8) {
    score_tile_q8<Rows>(x, e, m, mo, am);
    return;
  }
#endif
  switch (isa_) {
    case EngineIsa::kAvx512: score_tile_avx512<Rows>(x, e, m, mo, am); break;
    case EngineIsa::kAvx2: score_tile_avx2<Rows>(x, e, m, mo, am); break;
    case EngineIsa::kNeon: score_tile_neon<Rows>(x, e, m, mo, am); break;
    default: score_tile_portable<Rows>(x, e, m, mo, am); break;
  }
}

#if PROXBASE_ENGINE_HAS_Q8
// int8 entry points: layer 0 through the fp32 kernel, the rest int8, the softmax in fp32.
template <int... Dims>
template <int L>
void Engine<Dims...>::q8_layers_one(const float* in, float* a, float* b, float* e) const noexcept {
  constexpr bool kLast = L + 1 == kLayerCount;
  float* out = kLast ? e : (L % 2 == 0 ? a : b);
  engine_detail::dense_q8_one<padded(L), padded(L + 1), !kLast>(
      in, q8_weights_.data() + q8_weight_offset(L), q8_scales_.data() + q8_scale_offset(L),
      params_.data() + bias_offset(L), out);
  if constexpr (!kLast) q8_layers_one<L + 1>(out, a, b, e);
}

template <int... Dims>
template <int L, int Rows>
void Engine<Dims...>::q8_layers_tile(const float* in, float* a, float* b, float* e) const noexcept {
  constexpr bool kLast = L + 1 == kLayerCount;
  float* out = kLast ? e : (L % 2 == 0 ? a : b);
  engine_detail::dense_q8_tile<Rows, padded(L), padded(L + 1), !kLast>(
      in, q8_weights_.data() + q8_weight_offset(L), q8_scales_.data() + q8_scale_offset(L),
      params_.data() + bias_offset(L), out);
  if constexpr (!kLast) q8_layers_tile<L + 1, Rows>(out, a, b, e);
}

// int8 entry points: layer 0 through the fp32 kernel, the rest int8, the softmax in fp32.
template <int... Dims>
void Engine<Dims...>::score_one_q8(const float* x, float* e, float* m, float* mo,
                                   float* am) const noexcept {
  alignas(64) float a[kMaxWidth];
  alignas(64) float b[kMaxWidth];
  if constexpr (kLayerCount == 1) {
    engine_detail::dense_one<16, kDims[0], padded(1), false>(
        x, params_.data() + weight_offset(0), params_.data() + bias_offset(0), e);
  } else {
    engine_detail::dense_one<16, kDims[0], padded(1), true>(
        x, params_.data() + weight_offset(0), params_.data() + bias_offset(0), b);
    q8_layers_one<1>(b, a, b, e);
  }
  engine_detail::softmax_moments<16, kOutP>(e, mass_.data(), moment_.data(), m, mo);
  if (score_mode_ == ScoreMode::kArgmax) {
    *am = engine_detail::sg_argmax<kOutP, kScoreClasses>(e, sg_center_.data(), sg_);
  }
}

template <int... Dims>
template <int Rows>
void Engine<Dims...>::score_tile_q8(const float* x, float* e, float* m, float* mo,
                                    float* am) const noexcept {
  alignas(64) float a[Rows * kMaxWidth];
  alignas(64) float b[Rows * kMaxWidth];
  if constexpr (kLayerCount == 1) {
    engine_detail::dense_tile<16, Rows, kDims[0], kInP, padded(1), false>(
        x, params_.data() + weight_offset(0), params_.data() + bias_offset(0), e);
  } else {
    engine_detail::dense_tile<16, Rows, kDims[0], kInP, padded(1), true>(
        x, params_.data() + weight_offset(0), params_.data() + bias_offset(0), b);
    q8_layers_tile<1, Rows>(b, a, b, e);
  }
  for (int r = 0; r < Rows; ++r) {
    engine_detail::softmax_moments<16, kOutP>(e + r * kOutP, mass_.data(), moment_.data(), m + r,
                                              mo + r);
    if (score_mode_ == ScoreMode::kArgmax) {
      am[r] = engine_detail::sg_argmax<kOutP, kScoreClasses>(e + r * kOutP, sg_center_.data(), sg_);
    }
  }
}
#endif

// RT. The fp32 argmax score without building the distribution for the caller. The full path
// (finish_score with a distribution) normalises e (a sequential sum, a division per class),
// smooths and takes the first maximum; argmax is scale-free, so this takes the first maximum of
// SG(e) itself (vectorisable, no sum, no division), and must give the full path's answer
// exactly: the two differ only by rounding, at most (w + 3) 2^-24 A_i on class i,
// A_i = sum_j |c_ij| e_j <= argmax_tol_ / 8 (e <= 1), so when another class is within
// argmax_tol_ of the maximum it runs the full path's operations instead (the engine test
// compares the two on every model it loads). The `mass > 0` check uses the SG column sums
// against e (softmax_moments) instead of a double sum of the smoothed distribution: the same
// sign unless the mass is ~0, which a softmax cannot give. (The int8 path takes SG(e)'s first
// maximum as it is, engine_q8.hpp sg_argmax.)
template <int... Dims>
float Engine<Dims...>::argmax_score(const float* e, float mass) const noexcept {
  constexpr int n = kScoreClasses;
  constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
  if (!(mass > 0.0f)) return kNaN;
  alignas(64) float s[kOutP];
  smooth_classes(e, s);
  for (int k = n; k < kOutP; ++k) s[k] = -std::numeric_limits<float>::infinity();
  // Maximum, finiteness (a sum of the classes is finite iff each is: |s| < 10 here) and the
  // near-tie count, 16 lanes at a time; then the first class at the maximum.
  using V = engine_detail::Vec<16>;
  using IV = engine_detail::IVec<16>;
  V m = engine_detail::load<16>(s);
  V total = V{};
  for (int v = 0; v < kOutP / 16; ++v) {
    const V x = engine_detail::load<16>(s + v * 16);
    m = x > m ? x : m;
    if (v * 16 + 16 <= n) total += x;
  }
  float mx = m[0];
  for (int i = 1; i < 16; ++i) mx = m[i] > mx ? m[i] : mx;
  float tail = 0.0f;
  for (int k = n / 16 * 16; k < n; ++k) tail += s[k];
  const bool finite = std::isfinite(engine_detail::hsum<16>(total) + tail) && std::isfinite(mx);
  int best = 0;
  while (best < n - 1 && !(s[best] == mx)) ++best;
  const V bar = engine_detail::splat<16>(mx - argmax_tol_);
  IV close = IV{};
  for (int v = 0; v < kOutP / 16; ++v) close += engine_detail::load<16>(s + v * 16) >= bar;
  int near = 0;  // comparisons give -1 per lane at or above the bar
  for (int i = 0; i < 16; ++i) near -= close[i];
  const bool near_tie = !finite || near > 1;
  if (!near_tie) return static_cast<float>(best);
  // The full path's operations, in its order.
  alignas(64) float p[kOutP];
  float sum = 0.0f;
  for (int k = 0; k < n; ++k) sum += e[k];
  if (!(sum > 0.0f) || !std::isfinite(sum)) return kNaN;
  for (int k = 0; k < n; ++k) p[k] = e[k] / sum;
  smooth_classes(p, s);
  best = 0;
  for (int k = 0; k < n; ++k) {
    if (!std::isfinite(s[k])) return kNaN;
    if (s[k] > s[best]) best = k;
  }
  return static_cast<float>(best);
}

// RT. out = SG(in) over the 101 classes with SavitzkyGolay::apply's float operations (each row
// summed tap by tap from 0), the interior laid out tap-major so it vectorises across classes.
template <int... Dims>
void Engine<Dims...>::smooth_classes(const float* in, float* out) const noexcept {
  constexpr int n = kScoreClasses;
  const int w = sg_.window();
  if (w == 1 || n < w) {
    for (int k = 0; k < n; ++k) out[k] = in[k];
    return;
  }
  const int half = (w - 1) / 2;
  for (int i = half; i < n - half; ++i) out[i] = 0.0f;
  for (int j = 0; j < w; ++j) {
    const float c = sg_.coefficient(half, j);
    for (int i = half; i < n - half; ++i) out[i] += c * in[i - half + j];
  }
  auto edge = [&](int i, int position, int first) noexcept {
    float acc = 0.0f;
    for (int j = 0; j < w; ++j) acc += sg_.coefficient(position, j) * in[first + j];
    out[i] = acc;
  };
  for (int i = 0; i < half; ++i) edge(i, i, 0);
  for (int i = n - half; i < n; ++i) edge(i, i - (n - w), n - w);
}

// RT
template <int... Dims>
float Engine<Dims...>::finish_score(const float* e, float mass, float moment,
                                    std::array<float, kScoreClasses>* distribution) const noexcept {
  if (score_mode_ == ScoreMode::kExpectation && distribution == nullptr) {
    if (!(mass > 0.0f) || !std::isfinite(moment)) return std::numeric_limits<float>::quiet_NaN();
    return std::clamp(moment / mass, 0.0f, 100.0f);
  }
  if (distribution == nullptr) return argmax_score(e, mass);
  std::array<float, kScoreClasses> p;
  float sum = 0.0f;
  for (int k = 0; k < kScoreClasses; ++k) sum += e[k];
  if (!(sum > 0.0f) || !std::isfinite(sum)) return std::numeric_limits<float>::quiet_NaN();
  for (int k = 0; k < kScoreClasses; ++k) p[static_cast<std::size_t>(k)] = e[k] / sum;
  sg_.apply(p.data(), p.data(), kScoreClasses);
  if (distribution) *distribution = p;
  return score_from_distribution(p, score_mode_);
}

// RT
template <int... Dims>
Prediction Engine<Dims...>::predict(const FeatureVector& features,
                                    std::array<float, kScoreClasses>* distribution) const noexcept {
  return predict(features, precision_, distribution);
}

// RT
template <int... Dims>
Prediction Engine<Dims...>::predict(const FeatureVector& features, EnginePrecision precision,
                                    std::array<float, kScoreClasses>* distribution) const noexcept {
  Prediction out;
  if (!loaded_) return out;
  alignas(64) float x[kInP] = {};
  for (int f = 0; f < kFeatureCount; ++f) {
    x[f] = features[static_cast<std::size_t>(f)];
    if (!std::isfinite(x[f])) return out;
  }
  alignas(64) float e[kOutP];
  float mass = 0.0f;
  float moment = 0.0f;
  float argmax = std::numeric_limits<float>::quiet_NaN();
  const bool int8 = effective_precision(precision) == EnginePrecision::kInt8;
#if PROXBASE_ENGINE_HAS_Q8
  if (int8) {
    score_one_q8(x, e, &mass, &moment, &argmax);
  } else
#endif
  {
    switch (isa_) {
      case EngineIsa::kAvx512: score_one_avx512(x, e, &mass, &moment, &argmax); break;
      case EngineIsa::kAvx2: score_one_avx2(x, e, &mass, &moment, &argmax); break;
      case EngineIsa::kNeon: score_one_neon(x, e, &mass, &moment, &argmax); break;
      default: score_one_portable(x, e, &mass, &moment, &argmax); break;
    }
  }
  // The argmax was taken in the kernel set (fp32: argmax_fast, exact; int8: its own maximum).
  out.score = score_mode_ == ScoreMode::kArgmax && distribution == nullptr
                  ? (mass > 0.0f ? argmax : std::numeric_limits<float>::quiet_NaN())
                  : finish_score(e, mass, moment, distribution);
  out.ok = std::isfinite(out.score);
  return out;
}

// RT
template <int... Dims>
void Engine<Dims...>::predict_batch(const FeatureVector* features, int n,
                                    float* scores) const noexcept {
  predict_batch(features, n, scores, precision_);
}

// RT. Tiles of 16 rows, then of 4, then single rows (3 left: one padded tile of 4), so a
// short batch (the coarse-to-fine search's) computes few padding rows.
template <int... Dims>
void Engine<Dims...>::predict_batch(const FeatureVector* features, int n, float* scores,
                                    EnginePrecision precision) const noexcept {
  const bool int8 = effective_precision(precision) == EnginePrecision::kInt8;
  alignas(64) float x[kTile * kInP];
  alignas(64) float e[kTile * kOutP];
  float mass[kTile];
  float moment[kTile];
  float argmax[kTile];
  bool finite[kTile];
  const bool argmax_mode = score_mode_ == ScoreMode::kArgmax;
  for (int start = 0; start < n;) {
    const int left = n - start;
    const int tile = left >= kTile ? kTile : (left >= 3 ? 4 : 1);
    const int rows = std::min(tile, left);
    for (int r = 0; r < tile; ++r) {
      finite[r] = r < rows;
      for (int f = 0; f < kInP; ++f) {
        float v = 0.0f;
        if (r < rows && f < kFeatureCount) {
          v = features[start + r][static_cast<std::size_t>(f)];
          if (!std::isfinite(v)) {
            finite[r] = false;
            v = 0.0f;  // keeps the rest of the tile finite
          }
        }
        x[r * kInP + f] = v;
      }
    }
    if (loaded_) {
      if (tile == kTile) {
        score_tile<kTile>(x, e, mass, moment, argmax, int8);
      } else if (tile == 4) {
        score_tile<4>(x, e, mass, moment, argmax, int8);
      } else {
        score_tile<1>(x, e, mass, moment, argmax, int8);
      }
    }
    for (int r = 0; r < rows; ++r) {
      float score = std::numeric_limits<float>::quiet_NaN();
      if (loaded_ && finite[r]) {
        score = !argmax_mode ? finish_score(e + r * kOutP, mass[r], moment[r], nullptr)
                : mass[r] > 0.0f ? argmax[r]
                                 : score;
      }
      scores[start + r] = score;
    }
    start += rows;
  }
}

}  // namespace proxbase::proxemics

#pragma GCC diagnostic pop

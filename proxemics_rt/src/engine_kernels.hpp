// The fp32 vector kernels of the inference engine (private to proxbase_proxemics_rt): one
// generic-vector implementation that each ISA entry point of engine_impl.hpp inlines under its
// own target. See engine.hpp for the storage layout they assume.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#include "proxbase/proxemics/engine.hpp"

namespace proxbase::proxemics {

// The vector helpers pass vectors by value but are always inlined into one ISA's entry point,
// so the ABI note GCC gives for them does not apply.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wpsabi"

namespace engine_detail {

template <int W>
struct VecOf {
  typedef float type __attribute__((vector_size(W * 4), aligned(4)));
  typedef std::int32_t itype __attribute__((vector_size(W * 4), aligned(4)));
};
template <int W>
using Vec = typename VecOf<W>::type;
template <int W>
using IVec = typename VecOf<W>::itype;

template <int W>
PROXBASE_ENGINE_INLINE Vec<W> load(const float* p) noexcept {
  Vec<W> v;
  std::memcpy(&v, p, sizeof(v));
  return v;
}
template <int W>
PROXBASE_ENGINE_INLINE void store(float* p, Vec<W> v) noexcept {
  std::memcpy(p, &v, sizeof(v));
}
template <int W>
PROXBASE_ENGINE_INLINE Vec<W> splat(float x) noexcept {
  return Vec<W>{} + x;
}
template <int W>
PROXBASE_ENGINE_INLINE float hsum(Vec<W> v) noexcept {
  float s = 0.0f;
  for (int i = 0; i < W; ++i) s += v[i];
  return s;
}

// exp(x) for x <= 0 (Cephes expf polynomial, ~2 ulp); x < -87 flushes to ~0.
template <int W>
PROXBASE_ENGINE_INLINE Vec<W> exp_nonpositive(Vec<W> x) noexcept {
  using V = Vec<W>;
  using I = IVec<W>;
  const V lo = splat<W>(-87.0f);
  x = x < lo ? lo : x;
  const V magic = splat<W>(12582912.0f);  // 1.5 * 2^23: adding it rounds to an integer
  const V t = x * 1.44269504088896341f + magic;
  const V n = t - magic;
  I ni;
  std::memcpy(&ni, &t, sizeof(ni));
  I mi;
  std::memcpy(&mi, &magic, sizeof(mi));
  ni -= mi;
  const V r = x - n * 0.693359375f + n * 2.12194440e-4f;
  V p = splat<W>(1.9875691500e-4f);
  p = p * r + 1.3981999507e-3f;
  p = p * r + 8.3334519073e-3f;
  p = p * r + 4.1665795894e-2f;
  p = p * r + 1.6666665459e-1f;
  p = p * r + 5.0000001201e-1f;
  p = p * r * r + r + 1.0f;
  I pi;
  std::memcpy(&pi, &p, sizeof(pi));
  pi += ni << 23;
  V out;
  std::memcpy(&out, &pi, sizeof(out));
  return out;
}

// y[0..OutP) = act(b + x[0..In) . Wt), Wt in x OutP row-major. Batch 1: enough independent
// accumulator chains to cover the FMA latency (8 chains for 2 FMA pipes x 4 cycles).
template <int W, int In, int OutP, bool Relu>
PROXBASE_ENGINE_INLINE void dense_one(const float* __restrict x, const float* __restrict wt,
                                      const float* __restrict b, float* __restrict y) noexcept {
  using V = Vec<W>;
  constexpr int kNv = OutP / W;
  constexpr int kSplit = kNv >= 7 ? 1 : (kNv >= 4 ? 2 : 4);
  V acc[kSplit][kNv];
#pragma GCC unroll 32
  for (int v = 0; v < kNv; ++v) {
    acc[0][v] = load<W>(b + v * W);
#pragma GCC unroll 4
    for (int s = 1; s < kSplit; ++s) acc[s][v] = V{};
  }
  int i = 0;
  for (; i + kSplit <= In; i += kSplit) {
#pragma GCC unroll 4
    for (int s = 0; s < kSplit; ++s) {
      const V xs = splat<W>(x[i + s]);
      const float* row = wt + (i + s) * OutP;
#pragma GCC unroll 32
      for (int v = 0; v < kNv; ++v) acc[s][v] += xs * load<W>(row + v * W);
    }
  }
  for (; i < In; ++i) {
    const V xs = splat<W>(x[i]);
    const float* row = wt + i * OutP;
#pragma GCC unroll 32
    for (int v = 0; v < kNv; ++v) acc[0][v] += xs * load<W>(row + v * W);
  }
#pragma GCC unroll 32
  for (int v = 0; v < kNv; ++v) {
    V a = acc[0][v];
#pragma GCC unroll 4
    for (int s = 1; s < kSplit; ++s) a += acc[s][v];
    if constexpr (Relu) a = a > V{} ? a : V{};
    store<W>(y + v * W, a);
  }
}

constexpr int largest_divisor_upto(int n, int cap) {
  for (int d = cap; d > 1; --d) {
    if (n % d == 0) return d;
  }
  return 1;
}
constexpr int pow2_floor(int n) {
  int p = 1;
  while (p * 2 <= n) p *= 2;
  return p;
}

// Rows x OutP block GEMM: y[r] = act(b + x[r] . Wt) for kTile rows (stride InStride / OutStride).
// Register block R rows x C vectors: each weight vector is loaded once per R rows.
template <int W, int Tile, int In, int InStride, int OutP, bool Relu>
PROXBASE_ENGINE_INLINE void dense_tile(const float* __restrict x, const float* __restrict wt,
                                       const float* __restrict b, float* __restrict y) noexcept {
  using V = Vec<W>;
  constexpr int kNv = OutP / W;
  constexpr int kBudget = W >= 16 ? 16 : 8;  // accumulators that fit the register file
  constexpr int kC4 = largest_divisor_upto(kNv, 4);
  constexpr int kR = std::min(Tile, pow2_floor(std::max(1, kBudget / kC4)));
  // A short tile (1 or 2 rows) takes more output vectors per pass, so that enough independent
  // chains cover the FMA latency; each accumulator still sums its inputs in the same order.
  constexpr int kC = kR * kC4 >= 8 ? kC4 : largest_divisor_upto(kNv, std::max(1, kBudget / kR));
  static_assert(Tile % kR == 0);
  for (int r0 = 0; r0 < Tile; r0 += kR) {
    for (int c0 = 0; c0 < kNv; c0 += kC) {
      V acc[kR][kC];
#pragma GCC unroll 16
      for (int r = 0; r < kR; ++r) {
#pragma GCC unroll 4
        for (int c = 0; c < kC; ++c) acc[r][c] = load<W>(b + (c0 + c) * W);
      }
      for (int i = 0; i < In; ++i) {
        V w[kC];
#pragma GCC unroll 4
        for (int c = 0; c < kC; ++c) w[c] = load<W>(wt + i * OutP + (c0 + c) * W);
#pragma GCC unroll 16
        for (int r = 0; r < kR; ++r) {
          const V xr = splat<W>(x[(r0 + r) * InStride + i]);
#pragma GCC unroll 4
          for (int c = 0; c < kC; ++c) acc[r][c] += xr * w[c];
        }
      }
#pragma GCC unroll 16
      for (int r = 0; r < kR; ++r) {
#pragma GCC unroll 4
        for (int c = 0; c < kC; ++c) {
          V a = acc[r][c];
          if constexpr (Relu) a = a > V{} ? a : V{};
          store<W>(y + (r0 + r) * OutP + (c0 + c) * W, a);
        }
      }
    }
  }
}

// e = exp(logits - max) over OutP lanes (padding lanes hold -1e30 logits -> 0); returns the
// two dot products the expectation needs.
template <int W, int OutP>
PROXBASE_ENGINE_INLINE void softmax_moments(float* __restrict logits, const float* __restrict mass,
                                            const float* __restrict moment, float* out_mass,
                                            float* out_moment) noexcept {
  using V = Vec<W>;
  constexpr int kNv = OutP / W;
  V m = load<W>(logits);
#pragma GCC unroll 32
  for (int v = 1; v < kNv; ++v) {
    const V l = load<W>(logits + v * W);
    m = l > m ? l : m;
  }
  float mx = m[0];
  for (int i = 1; i < W; ++i) mx = m[i] > mx ? m[i] : mx;
  const V vmx = splat<W>(mx);
  V sm = V{};
  V smo = V{};
#pragma GCC unroll 32
  for (int v = 0; v < kNv; ++v) {
    const V e = exp_nonpositive<W>(load<W>(logits + v * W) - vmx);
    store<W>(logits + v * W, e);
    sm += e * load<W>(mass + v * W);
    smo += e * load<W>(moment + v * W);
  }
  *out_mass = hsum<W>(sm);
  *out_moment = hsum<W>(smo);
}

}  // namespace engine_detail

}  // namespace proxbase::proxemics

#pragma GCC diagnostic pop

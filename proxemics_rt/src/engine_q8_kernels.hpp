// Reduced-precision (int8) kernels of the inference engine, AVX512-VNNI (`vpdpbusd`); private
// to proxbase_proxemics_rt, included by engine_impl.hpp. engine.hpp says when they run.
//
// Scheme (measured accuracy cost: proxemics_rt/README.md):
// * Layer 0 stays fp32 (its inputs are signed, standardised features; 14 x 64 weights = 3.5 KB).
// * Every later layer: weights int8, symmetric per output column (scale_o = max_i |w_oi| / 127);
//   activations (ReLU outputs, >= 0) uint8 with one dynamic scale per vector (max / 255), so no
//   calibration data is needed and no activation ever saturates. acc_o = sum_i q_i w8_oi in int32
//   (exact: 64 x 255 x 127 < 2^31), y_o = acc_o * scale_a * scale_o + b_o in fp32.
// * Weight layout for `vpdpbusd`: for input quad g (inputs 4g..4g+3) one 64-byte vector per 16
//   outputs, lane o holding w8[o][4g..4g+3]; the activation quad is broadcast as one 32-bit word.
//   The default network's int8 weights are 15.4 KB: with layer 0 they fit L1 (the fp32 set,
//   65 KB, streams from L2 on every call).
#pragma once

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>

#include "proxbase/proxemics/savitzky_golay.hpp"

#include "engine_kernels.hpp"

#if PROXBASE_ENGINE_HAS_Q8 && (defined(__x86_64__) || defined(__i386__))
#include <immintrin.h>
#endif


namespace proxbase::proxemics::engine_detail {

// x86 only; aarch64 has the same functions in engine_neon_q8_kernels.hpp.
#if PROXBASE_ENGINE_HAS_Q8 && (defined(__x86_64__) || defined(__i386__))


// GCC 12's unmasked AVX-512 conversion intrinsics start from _mm512_undefined_*(), which
// -Wuninitialized flags once inlined (GCC PR 105593): the all-lanes masked forms say the same
// without it; float arithmetic uses the generic vectors of engine_kernels.hpp.
constexpr __mmask16 kAllLanes = 0xFFFF;
using V16 = Vec<16>;

// The int8 kernels' own 16-lane load, store and sum: engine_kernels.hpp's load<16>() etc. carry no
// target attribute, and clang (unlike GCC, which inlines them regardless) refuses a 512-bit
// vector passed or returned between functions of different targets as an ABI change. The fuzz
// build (fuzz/) is clang. The same operations, so GCC's code is unchanged.
PROXBASE_Q8_INLINE V16 load16(const float* p) noexcept {
  V16 v;
  std::memcpy(&v, p, sizeof(v));
  return v;
}
PROXBASE_Q8_INLINE void store16(float* p, V16 v) noexcept {
  std::memcpy(p, &v, sizeof(v));
}
PROXBASE_Q8_INLINE float hsum16(V16 v) noexcept {
  float s = 0.0f;
  for (int i = 0; i < 16; ++i) s += v[i];
  return s;
}

// q[0..InP) = round(x / scale) as uint8, scale = max(x) / 255 (x >= 0: ReLU outputs; padding
// lanes are 0). Returns scale (0 when x is all zero: then q = 0 and the layer gives its bias).
template <int InP>
PROXBASE_Q8_INLINE float quantize_u8(const float* __restrict x, std::uint8_t* __restrict q) noexcept {
  static_assert(InP % 16 == 0);
  V16 m = load16(x);
#pragma GCC unroll 16
  for (int v = 1; v < InP / 16; ++v) {
    const V16 l = load16(x + v * 16);
    m = l > m ? l : m;
  }
  float mx = m[0];
  for (int i = 1; i < 16; ++i) mx = m[i] > mx ? m[i] : mx;
  const float inv = mx > 0.0f ? 255.0f / mx : 0.0f;
#pragma GCC unroll 16
  for (int v = 0; v < InP / 16; ++v) {
    const V16 scaled = load16(x + v * 16) * inv;
    __m512 f;
    std::memcpy(&f, &scaled, sizeof(f));
    const __m512i i = _mm512_maskz_cvtps_epi32(kAllLanes, f);  // round to nearest even
    _mm_storeu_si128(reinterpret_cast<__m128i*>(q + v * 16),
                     _mm512_maskz_cvtusepi32_epi8(kAllLanes, i));
  }
  return mx > 0.0f ? mx / 255.0f : 0.0f;
}

PROXBASE_Q8_INLINE __m512i broadcast_quad(const std::uint8_t* q) noexcept {
  std::int32_t w;
  std::memcpy(&w, q, 4);
  return _mm512_set1_epi32(w);
}

// y = act(acc * (sa * ws) + b) for one 16-lane group.
template <bool Relu>
PROXBASE_Q8_INLINE void dequant_store(__m512i acc, float sa, const float* ws, const float* b,
                                      float* y) noexcept {
  const __m512 af = _mm512_maskz_cvtepi32_ps(kAllLanes, acc);
  V16 a;
  std::memcpy(&a, &af, sizeof(a));
  V16 out = a * (load16(ws) * sa) + load16(b);
  if constexpr (Relu) out = out > V16{} ? out : V16{};
  store16(y, out);
}

// Batch 1: y[0..OutP) = act(b + dequant(q(x) . W8)). x: InP floats >= 0.
template <int InP, int OutP, bool Relu>
PROXBASE_Q8_INLINE void dense_q8_one(const float* __restrict x, const std::int8_t* __restrict wq,
                                     const float* __restrict ws, const float* __restrict b,
                                     float* __restrict y) noexcept {
  constexpr int kNv = OutP / 16;
  constexpr int kQuads = InP / 4;
  // Independent accumulator chains to cover vpdpbusd's latency.
  constexpr int kSplit = kNv >= 7 ? 1 : (kNv >= 4 ? 2 : 4);
  static_assert(kQuads % kSplit == 0);
  alignas(64) std::uint8_t q[InP];
  const float sa = quantize_u8<InP>(x, q);
  __m512i acc[kSplit][kNv];
#pragma GCC unroll 32
  for (int s = 0; s < kSplit; ++s) {
#pragma GCC unroll 32
    for (int v = 0; v < kNv; ++v) acc[s][v] = _mm512_setzero_si512();
  }
  for (int g = 0; g < kQuads; g += kSplit) {
#pragma GCC unroll 4
    for (int s = 0; s < kSplit; ++s) {
      const __m512i a = broadcast_quad(q + 4 * (g + s));
      const std::int8_t* row = wq + (g + s) * OutP * 4;
#pragma GCC unroll 32
      for (int v = 0; v < kNv; ++v) {
        acc[s][v] = _mm512_dpbusd_epi32(acc[s][v], a, _mm512_load_si512(row + v * 64));
      }
    }
  }
#pragma GCC unroll 32
  for (int v = 0; v < kNv; ++v) {
    __m512i a = acc[0][v];
#pragma GCC unroll 4
    for (int s = 1; s < kSplit; ++s) a = _mm512_add_epi32(a, acc[s][v]);
    dequant_store<Relu>(a, sa, ws + v * 16, b + v * 16, y + v * 16);
  }
}

// Tile rows: y[r] = act(b + dequant(q(x[r]) . W8)), x rows of InP floats, y rows of OutP.
// Register block R rows x C vectors (each weight vector loaded once per R rows).
template <int Tile, int InP, int OutP, bool Relu>
PROXBASE_Q8_INLINE void dense_q8_tile(const float* __restrict x, const std::int8_t* __restrict wq,
                                      const float* __restrict ws, const float* __restrict b,
                                      float* __restrict y) noexcept {
  constexpr int kNv = OutP / 16;
  constexpr int kQuads = InP / 4;
  constexpr int kC = kNv <= 8 ? kNv : largest_divisor_upto(kNv, 4);
  constexpr int kR = std::min(Tile, pow2_floor(std::max(1, 24 / kC)));
  static_assert(Tile % kR == 0);
  alignas(64) std::uint8_t q[Tile][InP];
  float sa[Tile];
#pragma GCC unroll 16
  for (int r = 0; r < Tile; ++r) sa[r] = quantize_u8<InP>(x + r * InP, q[r]);
  for (int r0 = 0; r0 < Tile; r0 += kR) {
    for (int c0 = 0; c0 < kNv; c0 += kC) {
      __m512i acc[kR][kC];
#pragma GCC unroll 32
      for (int r = 0; r < kR; ++r) {
#pragma GCC unroll 8
        for (int c = 0; c < kC; ++c) acc[r][c] = _mm512_setzero_si512();
      }
      for (int g = 0; g < kQuads; ++g) {
        __m512i w[kC];
#pragma GCC unroll 8
        for (int c = 0; c < kC; ++c) w[c] = _mm512_load_si512(wq + (g * OutP + (c0 + c) * 16) * 4);
#pragma GCC unroll 32
        for (int r = 0; r < kR; ++r) {
          const __m512i a = broadcast_quad(q[r0 + r] + 4 * g);
#pragma GCC unroll 8
          for (int c = 0; c < kC; ++c) acc[r][c] = _mm512_dpbusd_epi32(acc[r][c], a, w[c]);
        }
      }
#pragma GCC unroll 32
      for (int r = 0; r < kR; ++r) {
#pragma GCC unroll 8
        for (int c = 0; c < kC; ++c) {
          dequant_store<Relu>(acc[r][c], sa[r0 + r], ws + (c0 + c) * 16, b + (c0 + c) * 16,
                              y + (r0 + r) * OutP + (c0 + c) * 16);
        }
      }
    }
  }
}

// First maximum of SG(e) over the first N classes (argmax is scale-free: no normalisation),
// 16 lanes at a time: the interior rows from `center` (the SG centre row, w taps), the edge rows
// from the filter itself. e has OutP >= N entries (padding 0). NaN when any class is
// non-finite.
template <int OutP, int N>
PROXBASE_Q8_INLINE float sg_argmax(const float* __restrict e, const float* __restrict center,
                                   const SavitzkyGolay& sg) noexcept {
  constexpr float kNegInf = std::numeric_limits<float>::lowest();  // padding: below any class
  const int w = sg.window();
  alignas(64) float s[OutP];
  if (w == 1 || N < w) {
    for (int k = 0; k < OutP; ++k) s[k] = k < N ? e[k] : kNegInf;
  } else {
    const int half = (w - 1) / 2;
    alignas(64) float ext[OutP + kSgMaxWindow + 16] = {};
    std::memcpy(ext + half, e, sizeof(float) * N);
#pragma GCC unroll 8
    for (int v = 0; v < OutP / 16; ++v) {
      V16 acc = V16{};
      for (int j = 0; j < w; ++j) acc += center[j] * load16(ext + v * 16 + j);
      store16(s + v * 16, acc);
    }
    for (int i = 0; i < half; ++i) {
      float acc = 0.0f;
      for (int j = 0; j < w; ++j) acc += sg.coefficient(i, j) * e[j];
      s[i] = acc;
    }
    for (int i = N - half; i < N; ++i) {
      float acc = 0.0f;
      for (int j = 0; j < w; ++j) acc += sg.coefficient(i - (N - w), j) * e[N - w + j];
      s[i] = acc;
    }
    for (int k = N; k < OutP; ++k) s[k] = kNegInf;
  }
  V16 m = load16(s);
  V16 total = V16{};
#pragma GCC unroll 8
  for (int v = 0; v < OutP / 16; ++v) {
    const V16 x = load16(s + v * 16);
    m = x > m ? x : m;
    total += x - x;  // 0 for a finite lane, NaN for a non-finite one
  }
  float mx = m[0];
  for (int i = 1; i < 16; ++i) mx = m[i] > mx ? m[i] : mx;
  if (!(hsum16(total) == 0.0f) || !std::isfinite(mx)) {
    return std::numeric_limits<float>::quiet_NaN();
  }
  int best = 0;
  while (best < N - 1 && !(s[best] == mx)) ++best;
  return static_cast<float>(best);
}

#endif  // PROXBASE_ENGINE_HAS_Q8 on x86

}  // namespace proxbase::proxemics::engine_detail

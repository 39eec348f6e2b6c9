// Reduced-precision (int8) kernels of the inference engine for aarch64 with the dot-product
// instructions (FEAT_DotProd: UDOT/SDOT, AT_HWCAP's HWCAP_ASIMDDP); private to
// proxbase_proxemics_rt, included by engine_impl.hpp in place of the AVX512-VNNI set
// (engine_q8_kernels.hpp) on aarch64, with the same functions, so the engine's int8 entry points
// (score_one_q8, score_tile_q8) are the same code on both. engine.hpp says when they run.
//
// The scheme and the weight layout are the x86 set's (engine_q8_kernels.hpp): layer 0 fp32,
// later layers int8 weights (per output column scale) x uint8 activations (one dynamic scale
// per vector); per input quad g, 4 bytes per output (w8[o][4g..4g+3]), so one 16-byte NEON
// register holds 4 outputs' quads and UDOT's by-lane form broadcasts the activation quad.
//
// The product is uint8 x int8 (vpdpbusd's); the dot-product extension has uint8 x uint8 (UDOT)
// and int8 x int8 (SDOT) only (mixed signs, USDOT, is the later I8MM). So the weights enter
// UDOT as w + 128 (w XOR 0x80: [-127, 127] -> [1, 255]) and acc = UDOT(q, w + 128) - 128 sum(q),
// exact in 32 bits (InP x 255 x 255 < 2^31): the same integer accumulators as vpdpbusd, then the
// same fp32 dequantisation (a * (sa * ws) + b, fused), so the int8 results equal the x86 set's.
#pragma once

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>

#include "proxbase/proxemics/savitzky_golay.hpp"

#include "engine_kernels.hpp"

#if PROXBASE_ENGINE_HAS_Q8 && defined(__aarch64__)
#include <arm_neon.h>
#endif

namespace proxbase::proxemics::engine_detail {

#if PROXBASE_ENGINE_HAS_Q8 && defined(__aarch64__)

// q[0..InP) = round(x / scale) as uint8, scale = max(x) / 255 (x >= 0: ReLU outputs; padding
// lanes are 0); returns scale (0 when x is all zero). Round to nearest even, as vcvtps2dq.
// *sum = sum(q) (UDOT's correction).
template <int InP>
PROXBASE_Q8_INLINE float quantize_u8(const float* __restrict x, std::uint8_t* __restrict q,
                                     std::uint32_t* sum) noexcept {
  static_assert(InP % 16 == 0);
  float32x4_t m = vld1q_f32(x);
#pragma GCC unroll 16
  for (int v = 1; v < InP / 4; ++v) m = vmaxq_f32(m, vld1q_f32(x + v * 4));
  // The x86 set's maximum (its first-lane-wins comparisons agree for finite non-negative x).
  const float mx = vmaxvq_f32(m);
  const float inv = mx > 0.0f ? 255.0f / mx : 0.0f;
  std::uint32_t total = 0;
#pragma GCC unroll 4
  for (int v = 0; v < InP / 16; ++v) {
    uint16x8_t h[2];
#pragma GCC unroll 2
    for (int k = 0; k < 2; ++k) {
      const int32x4_t i0 = vcvtnq_s32_f32(vmulq_n_f32(vld1q_f32(x + v * 16 + k * 8), inv));
      const int32x4_t i1 = vcvtnq_s32_f32(vmulq_n_f32(vld1q_f32(x + v * 16 + k * 8 + 4), inv));
      h[k] = vcombine_u16(vqmovun_s32(i0), vqmovun_s32(i1));
    }
    const uint8x16_t b = vcombine_u8(vqmovn_u16(h[0]), vqmovn_u16(h[1]));
    vst1q_u8(q + v * 16, b);
    total += vaddlvq_u8(b);
  }
  *sum = total;
  return mx > 0.0f ? mx / 255.0f : 0.0f;
}

PROXBASE_Q8_INLINE uint8x16_t weights_u8(const std::int8_t* w) noexcept {
  return veorq_u8(vld1q_u8(reinterpret_cast<const std::uint8_t*>(w)), vdupq_n_u8(0x80));
}

PROXBASE_Q8_INLINE uint32x4_t udot_lane(uint32x4_t acc, uint8x16_t w, uint8x16_t a,
                                        int lane) noexcept {
  switch (lane) {
    case 0: return vdotq_laneq_u32(acc, w, a, 0);
    case 1: return vdotq_laneq_u32(acc, w, a, 1);
    case 2: return vdotq_laneq_u32(acc, w, a, 2);
    default: return vdotq_laneq_u32(acc, w, a, 3);
  }
}

// y = act((acc - 128 sum) * (sa * ws) + b) for 4 outputs.
template <bool Relu>
PROXBASE_Q8_INLINE void dequant_store(uint32x4_t acc, std::uint32_t sum, float sa, const float* ws,
                                      const float* b, float* y) noexcept {
  const int32x4_t exact = vsubq_s32(vreinterpretq_s32_u32(acc),
                                    vdupq_n_s32(static_cast<std::int32_t>(sum * 128u)));
  float32x4_t out = vfmaq_f32(vld1q_f32(b), vcvtq_f32_s32(exact), vmulq_n_f32(vld1q_f32(ws), sa));
  if constexpr (Relu) out = vmaxq_f32(out, vdupq_n_f32(0.0f));
  vst1q_f32(y, out);
}

// Batch 1: y[0..OutP) = act(b + dequant(q(x) . W8)). x: InP floats >= 0. Output blocks of at
// most 16 vectors of 4 (16 accumulators).
template <int InP, int OutP, bool Relu>
PROXBASE_Q8_INLINE void dense_q8_one(const float* __restrict x, const std::int8_t* __restrict wq,
                                     const float* __restrict ws, const float* __restrict b,
                                     float* __restrict y) noexcept {
  static_assert(InP % 16 == 0 && OutP % 16 == 0);
  constexpr int kNv = OutP / 4;
  constexpr int kBlock = largest_divisor_upto(kNv, 16);
  alignas(16) std::uint8_t q[InP];
  std::uint32_t sum = 0;
  const float sa = quantize_u8<InP>(x, q, &sum);
  for (int c0 = 0; c0 < kNv; c0 += kBlock) {
    uint32x4_t acc[kBlock];
#pragma GCC unroll 16
    for (int v = 0; v < kBlock; ++v) acc[v] = vdupq_n_u32(0);
    for (int g0 = 0; g0 < InP / 4; g0 += 4) {
      const uint8x16_t a = vld1q_u8(q + 4 * g0);  // quads g0..g0+3
#pragma GCC unroll 4
      for (int l = 0; l < 4; ++l) {
        const std::int8_t* row = wq + (g0 + l) * OutP * 4 + c0 * 16;
#pragma GCC unroll 16
        for (int v = 0; v < kBlock; ++v) acc[v] = udot_lane(acc[v], weights_u8(row + v * 16), a, l);
      }
    }
#pragma GCC unroll 16
    for (int v = 0; v < kBlock; ++v) {
      const int o = (c0 + v) * 4;
      dequant_store<Relu>(acc[v], sum, sa, ws + o, b + o, y + o);
    }
  }
}

// Tile rows: y[r] = act(b + dequant(q(x[r]) . W8)), x rows of InP floats, y rows of OutP.
// Register block kR rows x kC vectors of 4 outputs (4 x 4: 16 accumulators, 4 weight vectors,
// 4 activation vectors), each weight vector loaded (and offset) once per kR rows.
template <int Tile, int InP, int OutP, bool Relu>
PROXBASE_Q8_INLINE void dense_q8_tile(const float* __restrict x, const std::int8_t* __restrict wq,
                                      const float* __restrict ws, const float* __restrict b,
                                      float* __restrict y) noexcept {
  static_assert(InP % 16 == 0 && OutP % 16 == 0);
  constexpr int kNv = OutP / 4;
  constexpr int kC = largest_divisor_upto(kNv, 4);
  constexpr int kR = Tile >= 4 ? 4 : (Tile >= 2 ? 2 : 1);
  static_assert(Tile % kR == 0);
  alignas(16) std::uint8_t q[Tile][InP];
  float sa[Tile];
  std::uint32_t sum[Tile];
#pragma GCC unroll 16
  for (int r = 0; r < Tile; ++r) sa[r] = quantize_u8<InP>(x + r * InP, q[r], &sum[r]);
  for (int r0 = 0; r0 < Tile; r0 += kR) {
    for (int c0 = 0; c0 < kNv; c0 += kC) {
      uint32x4_t acc[kR][kC];
#pragma GCC unroll 4
      for (int r = 0; r < kR; ++r) {
#pragma GCC unroll 4
        for (int c = 0; c < kC; ++c) acc[r][c] = vdupq_n_u32(0);
      }
      for (int g0 = 0; g0 < InP / 4; g0 += 4) {
        uint8x16_t a[kR];
#pragma GCC unroll 4
        for (int r = 0; r < kR; ++r) a[r] = vld1q_u8(q[r0 + r] + 4 * g0);
#pragma GCC unroll 4
        for (int l = 0; l < 4; ++l) {
          uint8x16_t w[kC];
#pragma GCC unroll 4
          for (int c = 0; c < kC; ++c) w[c] = weights_u8(wq + (g0 + l) * OutP * 4 + (c0 + c) * 16);
#pragma GCC unroll 4
          for (int r = 0; r < kR; ++r) {
#pragma GCC unroll 4
            for (int c = 0; c < kC; ++c) acc[r][c] = udot_lane(acc[r][c], w[c], a[r], l);
          }
        }
      }
#pragma GCC unroll 4
      for (int r = 0; r < kR; ++r) {
#pragma GCC unroll 4
        for (int c = 0; c < kC; ++c) {
          const int o = (c0 + c) * 4;
          dequant_store<Relu>(acc[r][c], sum[r0 + r], sa[r0 + r], ws + o, b + o,
                              y + (r0 + r) * OutP + o);
        }
      }
    }
  }
}

// First maximum of SG(e) over the first N classes: the x86 set's sg_argmax (the same operations,
// on the generic 16-lane vectors of engine_kernels.hpp). NaN when any class is non-finite.
template <int OutP, int N>
PROXBASE_Q8_INLINE float sg_argmax(const float* __restrict e, const float* __restrict center,
                                   const SavitzkyGolay& sg) noexcept {
  using V16 = Vec<16>;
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
      for (int j = 0; j < w; ++j) acc += center[j] * load<16>(ext + v * 16 + j);
      store<16>(s + v * 16, acc);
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
  V16 m = load<16>(s);
  V16 total = V16{};
#pragma GCC unroll 8
  for (int v = 0; v < OutP / 16; ++v) {
    const V16 x = load<16>(s + v * 16);
    m = x > m ? x : m;
    total += x - x;  // 0 for a finite lane, NaN for a non-finite one
  }
  float mx = m[0];
  for (int i = 1; i < 16; ++i) mx = m[i] > mx ? m[i] : mx;
  if (!(hsum<16>(total) == 0.0f) || !std::isfinite(mx)) {
    return std::numeric_limits<float>::quiet_NaN();
  }
  int best = 0;
  while (best < N - 1 && !(s[best] == mx)) ++best;
  return static_cast<float>(best);
}

#endif  // PROXBASE_ENGINE_HAS_Q8 && __aarch64__

}  // namespace proxbase::proxemics::engine_detail

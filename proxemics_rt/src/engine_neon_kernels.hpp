// The fp32 NEON kernel set of the inference engine (aarch64; private to proxbase_proxemics_rt,
// included by engine_impl.hpp): the dense layers written with Advanced SIMD intrinsics (32
// registers: one input quad loaded and broadcast by lane with FMLA, register blocks of 4 rows x
// 4 vectors in a tile), the softmax and the argmax finish the portable set's generic 4-lane code
// (on aarch64 it compiles to NEON too). Selected at run time (EngineIsa::kNeon, AT_HWCAP's
// HWCAP_ASIMD; every aarch64 Linux CPU has it).
//
// Same results as the portable set: every output sums bias + x_0 w_0 + x_1 w_1 + ... in the
// portable kernels' order (their accumulator split for batch 1 included) with fused multiply-adds,
// as GCC contracts the portable code's `acc += x * w` on aarch64 (-ffp-contract=fast, the C++
// default). engine_test checks the agreement (1e-5 against the double reference, sweep = one by
// one) on every kernel set the CPU has.
#pragma once

#include "engine_kernels.hpp"

#if defined(__aarch64__)
#include <arm_neon.h>
#endif

namespace proxbase::proxemics::engine_detail::neon {

#if defined(__aarch64__)

// y[0..OutP) = act(b + x[0..In) . Wt), Wt in x OutP row-major; batch 1. The portable
// dense_one's accumulator chains (kSplit) and their order, with input quads broadcast by lane.
template <int In, int OutP, bool Relu>
PROXBASE_ENGINE_INLINE void dense_one(const float* __restrict x, const float* __restrict wt,
                                      const float* __restrict b, float* __restrict y) noexcept {
  static_assert(OutP % 4 == 0);
  constexpr int kNv = OutP / 4;
  constexpr int kSplit = kNv >= 7 ? 1 : (kNv >= 4 ? 2 : 4);
  // Output blocks of at most 16 vectors (16 accumulators + the loads fit 32 registers); each
  // block sums over every input in the same order, so blocking changes no result.
  constexpr int kBlock = kSplit == 1 ? largest_divisor_upto(kNv, 16) : kNv;
  for (int c0 = 0; c0 < kNv; c0 += kBlock) {
    float32x4_t acc[kSplit][kBlock];
#pragma GCC unroll 16
    for (int v = 0; v < kBlock; ++v) {
      acc[0][v] = vld1q_f32(b + (c0 + v) * 4);
#pragma GCC unroll 4
      for (int s = 1; s < kSplit; ++s) acc[s][v] = vdupq_n_f32(0.0f);
    }
    int i = 0;
    if constexpr (kSplit == 1) {
      for (; i + 4 <= In; i += 4) {
        const float32x4_t xq = vld1q_f32(x + i);
#pragma GCC unroll 4
        for (int l = 0; l < 4; ++l) {
          const float* row = wt + (i + l) * OutP + c0 * 4;
#pragma GCC unroll 16
          for (int v = 0; v < kBlock; ++v) {
            const float32x4_t w = vld1q_f32(row + v * 4);
            switch (l) {
              case 0: acc[0][v] = vfmaq_laneq_f32(acc[0][v], w, xq, 0); break;
              case 1: acc[0][v] = vfmaq_laneq_f32(acc[0][v], w, xq, 1); break;
              case 2: acc[0][v] = vfmaq_laneq_f32(acc[0][v], w, xq, 2); break;
              default: acc[0][v] = vfmaq_laneq_f32(acc[0][v], w, xq, 3); break;
            }
          }
        }
      }
    } else {
      for (; i + kSplit <= In; i += kSplit) {
#pragma GCC unroll 4
        for (int s = 0; s < kSplit; ++s) {
          const float xs = x[i + s];
          const float* row = wt + (i + s) * OutP + c0 * 4;
#pragma GCC unroll 16
          for (int v = 0; v < kBlock; ++v) {
            acc[s][v] = vfmaq_n_f32(acc[s][v], vld1q_f32(row + v * 4), xs);
          }
        }
      }
    }
    for (; i < In; ++i) {
      const float xs = x[i];
      const float* row = wt + i * OutP + c0 * 4;
#pragma GCC unroll 16
      for (int v = 0; v < kBlock; ++v) {
        acc[0][v] = vfmaq_n_f32(acc[0][v], vld1q_f32(row + v * 4), xs);
      }
    }
#pragma GCC unroll 16
    for (int v = 0; v < kBlock; ++v) {
      float32x4_t a = acc[0][v];
#pragma GCC unroll 4
      for (int s = 1; s < kSplit; ++s) a = vaddq_f32(a, acc[s][v]);
      if constexpr (Relu) a = vmaxq_f32(a, vdupq_n_f32(0.0f));
      vst1q_f32(y + (c0 + v) * 4, a);
    }
  }
}

// Rows x OutP block GEMM: y[r] = act(b + x[r] . Wt) for Tile rows (stride InStride / OutP).
// Register block kR rows x kC vectors (at most 4 x 4: 16 accumulators, 4 weight vectors, 4 input
// quads): each weight vector is loaded once per kR rows. Per output the portable dense_tile's
// order (bias, then every input in turn).
template <int Tile, int In, int InStride, int OutP, bool Relu>
PROXBASE_ENGINE_INLINE void dense_tile(const float* __restrict x, const float* __restrict wt,
                                       const float* __restrict b, float* __restrict y) noexcept {
  static_assert(OutP % 4 == 0);
  constexpr int kNv = OutP / 4;
  constexpr int kC = largest_divisor_upto(kNv, 4);
  constexpr int kR = Tile >= 4 ? 4 : (Tile >= 2 ? 2 : 1);
  static_assert(Tile % kR == 0);
  for (int r0 = 0; r0 < Tile; r0 += kR) {
    for (int c0 = 0; c0 < kNv; c0 += kC) {
      float32x4_t acc[kR][kC];
#pragma GCC unroll 4
      for (int r = 0; r < kR; ++r) {
#pragma GCC unroll 4
        for (int c = 0; c < kC; ++c) acc[r][c] = vld1q_f32(b + (c0 + c) * 4);
      }
      int i = 0;
      for (; i + 4 <= In; i += 4) {
        float32x4_t xq[kR];
#pragma GCC unroll 4
        for (int r = 0; r < kR; ++r) xq[r] = vld1q_f32(x + (r0 + r) * InStride + i);
#pragma GCC unroll 4
        for (int l = 0; l < 4; ++l) {
          float32x4_t w[kC];
#pragma GCC unroll 4
          for (int c = 0; c < kC; ++c) w[c] = vld1q_f32(wt + (i + l) * OutP + (c0 + c) * 4);
#pragma GCC unroll 4
          for (int r = 0; r < kR; ++r) {
#pragma GCC unroll 4
            for (int c = 0; c < kC; ++c) {
              switch (l) {
                case 0: acc[r][c] = vfmaq_laneq_f32(acc[r][c], w[c], xq[r], 0); break;
                case 1: acc[r][c] = vfmaq_laneq_f32(acc[r][c], w[c], xq[r], 1); break;
                case 2: acc[r][c] = vfmaq_laneq_f32(acc[r][c], w[c], xq[r], 2); break;
                default: acc[r][c] = vfmaq_laneq_f32(acc[r][c], w[c], xq[r], 3); break;
              }
            }
          }
        }
      }
      for (; i < In; ++i) {
        float32x4_t w[kC];
#pragma GCC unroll 4
        for (int c = 0; c < kC; ++c) w[c] = vld1q_f32(wt + i * OutP + (c0 + c) * 4);
#pragma GCC unroll 4
        for (int r = 0; r < kR; ++r) {
          const float xs = x[(r0 + r) * InStride + i];
#pragma GCC unroll 4
          for (int c = 0; c < kC; ++c) acc[r][c] = vfmaq_n_f32(acc[r][c], w[c], xs);
        }
      }
#pragma GCC unroll 4
      for (int r = 0; r < kR; ++r) {
#pragma GCC unroll 4
        for (int c = 0; c < kC; ++c) {
          float32x4_t a = acc[r][c];
          if constexpr (Relu) a = vmaxq_f32(a, vdupq_n_f32(0.0f));
          vst1q_f32(y + (r0 + r) * OutP + (c0 + c) * 4, a);
        }
      }
    }
  }
}

#else  // not aarch64: the portable kernels (kNeon is never selected; this keeps one interface)

template <int In, int OutP, bool Relu>
PROXBASE_ENGINE_INLINE void dense_one(const float* __restrict x, const float* __restrict wt,
                                      const float* __restrict b, float* __restrict y) noexcept {
  engine_detail::dense_one<4, In, OutP, Relu>(x, wt, b, y);
}
template <int Tile, int In, int InStride, int OutP, bool Relu>
PROXBASE_ENGINE_INLINE void dense_tile(const float* __restrict x, const float* __restrict wt,
                                       const float* __restrict b, float* __restrict y) noexcept {
  engine_detail::dense_tile<4, Tile, In, InStride, OutP, Relu>(x, wt, b, y);
}

#endif

}  // namespace proxbase::proxemics::engine_detail::neon

namespace proxbase::proxemics {

// The NEON set's entry points: score_one_impl / score_tile_impl (engine_impl.hpp) with the
// dense layers above; the softmax and the argmax finish are the generic 4-lane code.
template <int... Dims>
void Engine<Dims...>::score_one_neon(const float* x, float* e, float* m, float* mo,
                                     float* am) const noexcept {
  alignas(64) float a[kMaxWidth];
  alignas(64) float b[kMaxWidth];
  const float* in = x;
  [&]<std::size_t... L>(std::index_sequence<L...>) {
    (
        [&] {
          constexpr int l = static_cast<int>(L);
          constexpr bool kLast = l + 1 == kLayerCount;
          float* out = kLast ? e : (l % 2 == 0 ? a : b);
          engine_detail::neon::dense_one<kDims[L], padded(l + 1), !kLast>(
              in, params_.data() + weight_offset(l), params_.data() + bias_offset(l), out);
          in = out;
        }(),
        ...);
  }(std::make_index_sequence<kLayerCount>{});
  engine_detail::softmax_moments<4, kOutP>(e, mass_.data(), moment_.data(), m, mo);
  if (score_mode_ == ScoreMode::kArgmax) *am = argmax_fast<4>(e, *m);
}

template <int... Dims>
template <int Rows>
void Engine<Dims...>::score_tile_neon(const float* x, float* e, float* m, float* mo,
                                      float* am) const noexcept {
  alignas(64) float a[Rows * kMaxWidth];
  alignas(64) float b[Rows * kMaxWidth];
  const float* in = x;
  [&]<std::size_t... L>(std::index_sequence<L...>) {
    (
        [&] {
          constexpr int l = static_cast<int>(L);
          constexpr bool kLast = l + 1 == kLayerCount;
          float* out = kLast ? e : (l % 2 == 0 ? a : b);
          engine_detail::neon::dense_tile<Rows, kDims[L], padded(l), padded(l + 1), !kLast>(
              in, params_.data() + weight_offset(l), params_.data() + bias_offset(l), out);
          in = out;
        }(),
        ...);
  }(std::make_index_sequence<kLayerCount>{});
  for (int r = 0; r < Rows; ++r) {
    engine_detail::softmax_moments<4, kOutP>(e + r * kOutP, mass_.data(), moment_.data(), m + r,
                                             mo + r);
    if (score_mode_ == ScoreMode::kArgmax) am[r] = argmax_fast<4>(e + r * kOutP, m[r]);
  }
}

}  // namespace proxbase::proxemics


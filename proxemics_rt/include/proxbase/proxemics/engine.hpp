// Fixed-memory inference engine for the proxemics network (DESIGN §3, §5).
//
// * Dimensions are template parameters (RTNeural style): Engine<14, 64, 64, 64, 101> is the
//   default network; every hidden layer is ReLU, the output layer gives logits over the 101
//   score classes, followed by softmax, Savitzky-Golay smoothing and the score.
// * load() (non-RT) checks the ModelData against the compile-time shape and copies the weights
//   into fixed, 64-byte aligned storage. Nothing allocates afterwards: predict(), predict_batch()
//   and everything they call are RT-safe, noexcept, allocation-free.
// * Storage layout, chosen for speed: each layer's weights transposed (in x out, out padded to a
//   multiple of 16 with zeros), so one input value is broadcast against contiguous output lanes
//   (FMA). The input standardisation (x - mean) / std is folded into the first layer at load.
//   The softmax's normalisation and the SG filter followed by the expectation are linear, so the
//   expectation score is (moment . e) / (mass . e) with e = exp(logits - max) and the SG column
//   sums folded into `moment`/`mass` at load (see savitzky_golay.hpp).
// * Kernels: one generic-vector implementation compiled three times (portable SSE2, AVX2+FMA,
//   AVX-512) with GCC function targets; load() picks the best the CPU supports at run time
//   (__builtin_cpu_supports), force_isa() overrides it for tests and benchmarks.
// * predict_batch() runs candidates in tiles of kTile rows through all layers (register-blocked
//   GEMM: each weight vector loaded once per block of rows); scratch lives on the stack (~16 KB).
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <limits>
#include <string>

#include "proxbase/proxemics/features.hpp"
#include "proxbase/proxemics/model_file.hpp"
#include "proxbase/proxemics/savitzky_golay.hpp"

namespace proxbase::proxemics {

enum class EngineIsa : std::uint8_t { kPortable = 0, kAvx2 = 1, kAvx512 = 2 };
const char* to_string(EngineIsa isa) noexcept;
bool isa_supported(EngineIsa isa) noexcept;
EngineIsa best_supported_isa() noexcept;

struct Prediction {
  float score = std::numeric_limits<float>::quiet_NaN();  // 0..100; NaN when !ok
  bool ok = false;  // false: non-finite input, no model loaded, or a non-finite network output
};

// The vector helpers pass vectors by value but are always inlined into one ISA's entry point,
// so the ABI note GCC gives for them does not apply.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wpsabi"

namespace engine_detail {

#define PROXBASE_ENGINE_INLINE [[gnu::always_inline]] inline

constexpr int pad16(int n) { return (n + 15) / 16 * 16; }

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
  constexpr int kC = largest_divisor_upto(kNv, 4);
  constexpr int kBudget = W >= 16 ? 16 : 8;  // accumulators that fit the register file
  constexpr int kR = std::min(Tile, pow2_floor(std::max(1, kBudget / kC)));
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

template <int... Dims>
class Engine {
 public:
  static constexpr int kLayerCount = static_cast<int>(sizeof...(Dims)) - 1;
  static constexpr std::array<int, sizeof...(Dims)> kDims{Dims...};
  static constexpr int kTile = 16;  // predict_batch rows per pass through the network
  static_assert(kLayerCount >= 1);
  static_assert(kDims.front() == kFeatureCount, "the network reads the 14 features");
  static_assert(kDims.back() == kScoreClasses, "the network outputs the 101 score classes");

  // Non-RT. Copies `model` into fixed storage. On error returns false, explains in *error and
  // leaves the engine as it was (a loaded model stays usable).
  bool load(const ModelData& model, std::string* error = nullptr);

  // RT. Score of one feature vector. When `distribution` is given it receives the smoothed
  // distribution s = SG(softmax(logits)) (may hold small negative SG undershoots).
  Prediction predict(const FeatureVector& features,
                     std::array<float, kScoreClasses>* distribution = nullptr) const noexcept;

  // RT. scores[i] = predict(features[i]).score for i < n (NaN where not ok); any n >= 0.
  void predict_batch(const FeatureVector* features, int n, float* scores) const noexcept;

  bool loaded() const noexcept { return loaded_; }
  std::uint32_t model_version_id() const noexcept { return model_version_id_; }
  ScoreMode score_mode() const noexcept { return score_mode_; }
  float tau_default() const noexcept { return tau_default_; }
  const SavitzkyGolay& smoother() const noexcept { return sg_; }
  EngineIsa isa() const noexcept { return isa_; }
  // Selects a kernel set; false (and no change) when the CPU lacks it.
  bool force_isa(EngineIsa isa) noexcept;

 private:
  static constexpr int padded(int layer_dim_index) {
    return engine_detail::pad16(kDims[static_cast<std::size_t>(layer_dim_index)]);
  }
  static constexpr std::size_t weight_offset(int layer) {
    std::size_t off = 0;
    for (int l = 0; l < layer; ++l) {
      off += static_cast<std::size_t>(kDims[static_cast<std::size_t>(l)] * padded(l + 1) +
                                      padded(l + 1));
    }
    return off;
  }
  static constexpr std::size_t bias_offset(int layer) {
    return weight_offset(layer) +
           static_cast<std::size_t>(kDims[static_cast<std::size_t>(layer)] * padded(layer + 1));
  }
  static constexpr int max_width() {
    int m = padded(0);
    for (int l = 1; l <= kLayerCount; ++l) m = std::max(m, padded(l));
    return m;
  }
  static constexpr std::size_t kParamFloats = weight_offset(kLayerCount);
  static constexpr int kInP = padded(0);
  static constexpr int kOutP = padded(kLayerCount);
  static constexpr int kMaxWidth = max_width();

  template <int W>
  PROXBASE_ENGINE_INLINE void forward_one(const float* x, float* logits) const noexcept;
  template <int W>
  PROXBASE_ENGINE_INLINE void forward_tile(const float* x, float* logits) const noexcept;
  template <int W>
  PROXBASE_ENGINE_INLINE void score_one_impl(const float* x, float* e, float* mass,
                                             float* moment) const noexcept;
  template <int W>
  PROXBASE_ENGINE_INLINE void score_tile_impl(const float* x, float* e, float* mass,
                                              float* moment) const noexcept;
  void score_one_portable(const float* x, float* e, float* m, float* mo) const noexcept;
  __attribute__((target("avx2,fma"))) void score_one_avx2(const float* x, float* e, float* m,
                                                          float* mo) const noexcept;
  __attribute__((target("avx512f,avx512vl,avx2,fma"))) void score_one_avx512(
      const float* x, float* e, float* m, float* mo) const noexcept;
  void score_tile_portable(const float* x, float* e, float* m, float* mo) const noexcept;
  __attribute__((target("avx2,fma"))) void score_tile_avx2(const float* x, float* e, float* m,
                                                           float* mo) const noexcept;
  __attribute__((target("avx512f,avx512vl,avx2,fma"))) void score_tile_avx512(
      const float* x, float* e, float* m, float* mo) const noexcept;
  float finish_score(const float* e, float mass, float moment,
                     std::array<float, kScoreClasses>* distribution) const noexcept;

  alignas(64) std::array<float, kParamFloats> params_{};
  alignas(64) std::array<float, kOutP> mass_{};    // SG column sums (0 on padding lanes)
  alignas(64) std::array<float, kOutP> moment_{};  // sum_k k * H_kj
  SavitzkyGolay sg_;
  std::uint32_t model_version_id_ = 0;
  ScoreMode score_mode_ = ScoreMode::kExpectation;
  float tau_default_ = 50.0f;
  EngineIsa isa_ = EngineIsa::kPortable;
  bool loaded_ = false;
};

using DefaultEngine = Engine<kFeatureCount, 64, 64, 64, kScoreClasses>;

// ----------------------------------------------------------------------------------------------
// Implementation (the default network is instantiated once, in engine.cpp, at -O3).

template <int... Dims>
bool Engine<Dims...>::load(const ModelData& model, std::string* error) {
  auto fail = [&](const std::string& why) {
    if (error) *error = "engine: " + why;
    return false;
  };
  if (static_cast<int>(model.layers.size()) != kLayerCount) {
    return fail("model has " + std::to_string(model.layers.size()) + " layers, engine expects " +
                std::to_string(kLayerCount));
  }
  for (int l = 0; l < kLayerCount; ++l) {
    const LayerData& layer = model.layers[static_cast<std::size_t>(l)];
    const int in = kDims[static_cast<std::size_t>(l)];
    const int out = kDims[static_cast<std::size_t>(l + 1)];
    const std::string name = "layer " + std::to_string(l);
    if (layer.in != in || layer.out != out) {
      return fail(name + " is " + std::to_string(layer.in) + "->" + std::to_string(layer.out) +
                  ", engine expects " + std::to_string(in) + "->" + std::to_string(out));
    }
    if (layer.weight.size() != static_cast<std::size_t>(in * out) ||
        layer.bias.size() != static_cast<std::size_t>(out)) {
      return fail(name + " weight/bias sizes do not match its shape");
    }
    const Activation want = l + 1 < kLayerCount ? Activation::kRelu : Activation::kIdentity;
    if (layer.activation != want) {
      return fail(name + (l + 1 < kLayerCount ? " must be ReLU" : " (output) must be identity"));
    }
    for (float v : layer.weight) {
      if (!std::isfinite(v)) return fail(name + " has a non-finite weight");
    }
    for (float v : layer.bias) {
      if (!std::isfinite(v)) return fail(name + " has a non-finite bias");
    }
  }
  for (int f = 0; f < kFeatureCount; ++f) {
    const float m = model.feature_mean[static_cast<std::size_t>(f)];
    const float s = model.feature_std[static_cast<std::size_t>(f)];
    if (!std::isfinite(m) || !std::isfinite(s) || !(s > 0.0f)) {
      return fail(std::string("feature ") + kFeatureNames[static_cast<std::size_t>(f)] +
                  " has a non-finite mean or a non-positive std");
    }
  }
  if (model.score_mode != ScoreMode::kExpectation && model.score_mode != ScoreMode::kArgmax) {
    return fail("unknown score mode");
  }
  SavitzkyGolay sg;
  std::string sg_error;
  if (!sg.configure(model.sg_window, model.sg_order, &sg_error)) return fail(sg_error);

  params_.fill(0.0f);
  for (int l = 0; l < kLayerCount; ++l) {
    const LayerData& layer = model.layers[static_cast<std::size_t>(l)];
    const int in = layer.in;
    const int out = layer.out;
    const int out_p = padded(l + 1);
    float* wt = params_.data() + weight_offset(l);
    float* b = params_.data() + bias_offset(l);
    for (int o = 0; o < out; ++o) {
      double bias = layer.bias[static_cast<std::size_t>(o)];
      for (int i = 0; i < in; ++i) {
        double w = layer.weight[static_cast<std::size_t>(o * in + i)];
        if (l == 0) {  // fold (x - mean) / std into the first layer
          const double s = model.feature_std[static_cast<std::size_t>(i)];
          w /= s;
          bias -= w * model.feature_mean[static_cast<std::size_t>(i)];
        }
        wt[i * out_p + o] = static_cast<float>(w);
      }
      b[o] = static_cast<float>(bias);
    }
    if (l + 1 == kLayerCount) {
      for (int o = out; o < out_p; ++o) b[o] = -1e30f;  // padding logits vanish in the softmax
    }
  }
  std::array<double, kScoreClasses> mass{}, moment{};
  sg.expectation_weights(kScoreClasses, mass.data(), moment.data());
  mass_.fill(0.0f);
  moment_.fill(0.0f);
  for (int k = 0; k < kScoreClasses; ++k) {
    mass_[static_cast<std::size_t>(k)] = static_cast<float>(mass[static_cast<std::size_t>(k)]);
    moment_[static_cast<std::size_t>(k)] = static_cast<float>(moment[static_cast<std::size_t>(k)]);
  }
  sg_ = sg;
  model_version_id_ = model.model_version_id;
  score_mode_ = model.score_mode;
  tau_default_ = model.tau_default;
  isa_ = best_supported_isa();
  loaded_ = true;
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
template <int W>
void Engine<Dims...>::forward_tile(const float* x, float* logits) const noexcept {
  alignas(64) float a[kTile * kMaxWidth];
  alignas(64) float b[kTile * kMaxWidth];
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
          engine_detail::dense_tile<W, kTile, kIn, kInStride, kOutPad, !kLast>(
              in, params_.data() + weight_offset(l), params_.data() + bias_offset(l), out);
          in = out;
        }(),
        ...);
  }(std::make_index_sequence<kLayerCount>{});
}

template <int... Dims>
template <int W>
void Engine<Dims...>::score_one_impl(const float* x, float* e, float* mass,
                                     float* moment) const noexcept {
  forward_one<W>(x, e);
  engine_detail::softmax_moments<W, kOutP>(e, mass_.data(), moment_.data(), mass, moment);
}

template <int... Dims>
template <int W>
void Engine<Dims...>::score_tile_impl(const float* x, float* e, float* mass,
                                      float* moment) const noexcept {
  forward_tile<W>(x, e);
  for (int r = 0; r < kTile; ++r) {
    engine_detail::softmax_moments<W, kOutP>(e + r * kOutP, mass_.data(), moment_.data(),
                                             mass + r, moment + r);
  }
}

// The per-ISA entry points: the same generic-vector code, compiled for each target.
template <int... Dims>
void Engine<Dims...>::score_one_portable(const float* x, float* e, float* m,
                                         float* mo) const noexcept {
  score_one_impl<4>(x, e, m, mo);
}
template <int... Dims>
void Engine<Dims...>::score_one_avx2(const float* x, float* e, float* m, float* mo) const noexcept {
  score_one_impl<8>(x, e, m, mo);
}
template <int... Dims>
void Engine<Dims...>::score_one_avx512(const float* x, float* e, float* m,
                                       float* mo) const noexcept {
  score_one_impl<16>(x, e, m, mo);
}
template <int... Dims>
void Engine<Dims...>::score_tile_portable(const float* x, float* e, float* m,
                                          float* mo) const noexcept {
  score_tile_impl<4>(x, e, m, mo);
}
template <int... Dims>
void Engine<Dims...>::score_tile_avx2(const float* x, float* e, float* m,
                                      float* mo) const noexcept {
  score_tile_impl<8>(x, e, m, mo);
}
template <int... Dims>
void Engine<Dims...>::score_tile_avx512(const float* x, float* e, float* m,
                                        float* mo) const noexcept {
  score_tile_impl<16>(x, e, m, mo);
}

// RT
template <int... Dims>
float Engine<Dims...>::finish_score(const float* e, float mass, float moment,
                                    std::array<float, kScoreClasses>* distribution) const noexcept {
  if (score_mode_ == ScoreMode::kExpectation && distribution == nullptr) {
    if (!(mass > 0.0f) || !std::isfinite(moment)) return std::numeric_limits<float>::quiet_NaN();
    return std::clamp(moment / mass, 0.0f, 100.0f);
  }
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
  switch (isa_) {
    case EngineIsa::kAvx512: score_one_avx512(x, e, &mass, &moment); break;
    case EngineIsa::kAvx2: score_one_avx2(x, e, &mass, &moment); break;
    default: score_one_portable(x, e, &mass, &moment); break;
  }
  out.score = finish_score(e, mass, moment, distribution);
  out.ok = std::isfinite(out.score);
  return out;
}

// RT
template <int... Dims>
void Engine<Dims...>::predict_batch(const FeatureVector* features, int n,
                                    float* scores) const noexcept {
  alignas(64) float x[kTile * kInP];
  alignas(64) float e[kTile * kOutP];
  float mass[kTile];
  float moment[kTile];
  bool finite[kTile];
  for (int start = 0; start < n; start += kTile) {
    const int rows = std::min(kTile, n - start);
    for (int r = 0; r < kTile; ++r) {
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
      switch (isa_) {
        case EngineIsa::kAvx512: score_tile_avx512(x, e, mass, moment); break;
        case EngineIsa::kAvx2: score_tile_avx2(x, e, mass, moment); break;
        default: score_tile_portable(x, e, mass, moment); break;
      }
    }
    for (int r = 0; r < rows; ++r) {
      scores[start + r] = loaded_ && finite[r]
                              ? finish_score(e + r * kOutP, mass[r], moment[r], nullptr)
                              : std::numeric_limits<float>::quiet_NaN();
    }
  }
}

extern template class Engine<kFeatureCount, 64, 64, 64, kScoreClasses>;

#pragma GCC diagnostic pop

}  // namespace proxbase::proxemics

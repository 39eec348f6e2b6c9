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
// * Precision: EnginePrecision::kFp32 (the default after load(); the kernels above, unchanged)
//   or kInt8 (engine_q8.hpp: layer 0 fp32, later layers int8 weights x uint8 activations with
//   AVX512-VNNI, ~4x fewer weight bytes, fits L1). load() fills both; force_precision() sets the
//   engine's default, and predict()/predict_batch() overloads take a precision per call (an
//   unsupported kInt8 falls back to fp32, so callers may ask for it on any CPU). The int8 path
//   ignores force_isa() (it has one kernel set). Its accuracy cost is measured in the README.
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

enum class EnginePrecision : std::uint8_t { kFp32 = 0, kInt8 = 1 };
const char* to_string(EnginePrecision precision) noexcept;
// kInt8 needs AVX512-F/BW/VL/DQ and AVX512-VNNI (checked with __builtin_cpu_supports).
bool precision_supported(EnginePrecision precision) noexcept;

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

}  // namespace proxbase::proxemics

#include "proxbase/proxemics/engine_q8.hpp"

namespace proxbase::proxemics {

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

  // RT. The same at an explicit precision (kInt8 on a CPU without it runs fp32).
  Prediction predict(const FeatureVector& features, EnginePrecision precision,
                     std::array<float, kScoreClasses>* distribution = nullptr) const noexcept;
  void predict_batch(const FeatureVector* features, int n, float* scores,
                     EnginePrecision precision) const noexcept;

  bool loaded() const noexcept { return loaded_; }
  std::uint32_t model_version_id() const noexcept { return model_version_id_; }
  ScoreMode score_mode() const noexcept { return score_mode_; }
  float tau_default() const noexcept { return tau_default_; }
  const SavitzkyGolay& smoother() const noexcept { return sg_; }
  EngineIsa isa() const noexcept { return isa_; }
  // Selects a kernel set; false (and no change) when the CPU lacks it.
  bool force_isa(EngineIsa isa) noexcept;
  // The precision predict()/predict_batch() use without one (kFp32 after load()).
  EnginePrecision precision() const noexcept { return precision_; }
  // Sets it; false (and no change) when the CPU lacks it.
  bool force_precision(EnginePrecision precision) noexcept;
  // What a request for `precision` runs at on this CPU.
  EnginePrecision effective_precision(EnginePrecision precision) const noexcept {
    return precision == EnginePrecision::kInt8 && int8_supported_ ? EnginePrecision::kInt8
                                                                   : EnginePrecision::kFp32;
  }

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
  // int8 weights of layers 1.. (padded in x padded out bytes each) and their column scales.
  static constexpr std::size_t q8_weight_offset(int layer) {
    std::size_t off = 0;
    for (int l = 1; l < layer; ++l) off += static_cast<std::size_t>(padded(l) * padded(l + 1));
    return off;
  }
  static constexpr std::size_t q8_scale_offset(int layer) {
    std::size_t off = 0;
    for (int l = 1; l < layer; ++l) off += static_cast<std::size_t>(padded(l + 1));
    return off;
  }
  static constexpr std::size_t kQ8Bytes = std::max<std::size_t>(64, q8_weight_offset(kLayerCount));
  static constexpr std::size_t kQ8Scales = std::max<std::size_t>(16, q8_scale_offset(kLayerCount));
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
  float argmax_score(const float* e, float mass) const noexcept;
  void smooth_classes(const float* in, float* out) const noexcept;
  void quantize_weights();
#if PROXBASE_ENGINE_HAS_Q8
  // Layers L.. of the int8 path (a template, not a lambda: lambdas would not inherit the target).
  template <int L>
  PROXBASE_Q8_INLINE void q8_layers_one(const float* in, float* a, float* b,
                                        float* e) const noexcept;
  template <int L>
  PROXBASE_Q8_INLINE void q8_layers_tile(const float* in, float* a, float* b,
                                         float* e) const noexcept;
  // am: the argmax score (score_mode_ kArgmax only), taken in the same target.
  __attribute__((target(PROXBASE_Q8_TARGET))) void score_one_q8(const float* x, float* e,
                                                                float* m, float* mo,
                                                                float* am) const noexcept;
  __attribute__((target(PROXBASE_Q8_TARGET))) void score_tile_q8(const float* x, float* e,
                                                                 float* m, float* mo,
                                                                 float* am) const noexcept;
#endif

  alignas(64) std::array<float, kParamFloats> params_{};
  alignas(64) std::array<float, kOutP> mass_{};    // SG column sums (0 on padding lanes)
  alignas(64) std::array<float, kOutP> moment_{};  // sum_k k * H_kj
  alignas(64) std::array<std::int8_t, kQ8Bytes> q8_weights_{};
  alignas(64) std::array<float, kQ8Scales> q8_scales_{};  // per padded output column
  SavitzkyGolay sg_;
  std::uint32_t model_version_id_ = 0;
  ScoreMode score_mode_ = ScoreMode::kExpectation;
  float tau_default_ = 50.0f;
  std::array<float, kSgMaxWindow> sg_center_{};  // the SG centre row (int8 argmax)
  float argmax_tol_ = 0.0f;  // near-tie margin of argmax_score, 8 x 2^-24 (w + 3) max_i sum_j |c_ij|
  EngineIsa isa_ = EngineIsa::kPortable;
  EnginePrecision precision_ = EnginePrecision::kFp32;
  bool int8_supported_ = false;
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
  double abs_row = 0.0;
  for (int position = 0; position < sg.window(); ++position) {
    double row = 0.0;
    for (int j = 0; j < sg.window(); ++j) row += std::fabs(sg.coefficient(position, j));
    abs_row = std::max(abs_row, row);
  }
  argmax_tol_ = static_cast<float>(8.0 * (sg.window() + 3) * 0x1p-24 * abs_row);
  sg_center_.fill(0.0f);
  for (int j = 0; j < sg.window(); ++j) {
    sg_center_[static_cast<std::size_t>(j)] = sg.coefficient((sg.window() - 1) / 2, j);
  }
  model_version_id_ = model.model_version_id;
  score_mode_ = model.score_mode;
  tau_default_ = model.tau_default;
  isa_ = best_supported_isa();
  precision_ = EnginePrecision::kFp32;
  int8_supported_ = precision_supported(EnginePrecision::kInt8);
  quantize_weights();
  loaded_ = true;
  return true;
}

// Non-RT. From the fp32 storage (layer 0's standardisation fold does not reach later layers,
// so layers >= 1 hold the model's weights as they are).
template <int... Dims>
void Engine<Dims...>::quantize_weights() {
  q8_weights_.fill(0);
  q8_scales_.fill(0.0f);
  for (int l = 1; l < kLayerCount; ++l) {
    const int in = kDims[static_cast<std::size_t>(l)];
    const int in_p = padded(l);
    const int out_p = padded(l + 1);
    const float* wt = params_.data() + weight_offset(l);  // in x out_p, transposed
    std::int8_t* wq = q8_weights_.data() + q8_weight_offset(l);
    float* ws = q8_scales_.data() + q8_scale_offset(l);
    for (int o = 0; o < out_p; ++o) {
      float amax = 0.0f;
      for (int i = 0; i < in; ++i) amax = std::max(amax, std::fabs(wt[i * out_p + o]));
      const float scale = amax > 0.0f ? amax / 127.0f : 0.0f;
      ws[o] = scale;
      for (int i = 0; i < in_p; ++i) {
        const float w = i < in ? wt[i * out_p + o] : 0.0f;
        const long q = scale > 0.0f ? std::lround(w / scale) : 0;
        wq[((i / 4) * out_p + o) * 4 + i % 4] = static_cast<std::int8_t>(std::clamp(q, -127L, 127L));
      }
    }
  }
}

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
template <int L>
void Engine<Dims...>::q8_layers_tile(const float* in, float* a, float* b, float* e) const noexcept {
  constexpr bool kLast = L + 1 == kLayerCount;
  float* out = kLast ? e : (L % 2 == 0 ? a : b);
  engine_detail::dense_q8_tile<kTile, padded(L), padded(L + 1), !kLast>(
      in, q8_weights_.data() + q8_weight_offset(L), q8_scales_.data() + q8_scale_offset(L),
      params_.data() + bias_offset(L), out);
  if constexpr (!kLast) q8_layers_tile<L + 1>(out, a, b, e);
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
void Engine<Dims...>::score_tile_q8(const float* x, float* e, float* m, float* mo,
                                    float* am) const noexcept {
  alignas(64) float a[kTile * kMaxWidth];
  alignas(64) float b[kTile * kMaxWidth];
  if constexpr (kLayerCount == 1) {
    engine_detail::dense_tile<16, kTile, kDims[0], kInP, padded(1), false>(
        x, params_.data() + weight_offset(0), params_.data() + bias_offset(0), e);
  } else {
    engine_detail::dense_tile<16, kTile, kDims[0], kInP, padded(1), true>(
        x, params_.data() + weight_offset(0), params_.data() + bias_offset(0), b);
    q8_layers_tile<1>(b, a, b, e);
  }
  for (int r = 0; r < kTile; ++r) {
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
      case EngineIsa::kAvx512: score_one_avx512(x, e, &mass, &moment); break;
      case EngineIsa::kAvx2: score_one_avx2(x, e, &mass, &moment); break;
      default: score_one_portable(x, e, &mass, &moment); break;
    }
  }
  out.score = int8 && score_mode_ == ScoreMode::kArgmax && distribution == nullptr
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

// RT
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
  const bool int8_argmax = int8 && score_mode_ == ScoreMode::kArgmax;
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
#if PROXBASE_ENGINE_HAS_Q8
      if (int8) {
        score_tile_q8(x, e, mass, moment, argmax);
      } else
#endif
      {
        switch (isa_) {
          case EngineIsa::kAvx512: score_tile_avx512(x, e, mass, moment); break;
          case EngineIsa::kAvx2: score_tile_avx2(x, e, mass, moment); break;
          default: score_tile_portable(x, e, mass, moment); break;
        }
      }
    }
    for (int r = 0; r < rows; ++r) {
      float score = std::numeric_limits<float>::quiet_NaN();
      if (loaded_ && finite[r]) {
        score = !int8_argmax ? finish_score(e + r * kOutP, mass[r], moment[r], nullptr)
                : mass[r] > 0.0f ? argmax[r]
                                 : score;
      }
      scores[start + r] = score;
    }
  }
}

extern template class Engine<kFeatureCount, 64, 64, 64, kScoreClasses>;

#pragma GCC diagnostic pop

}  // namespace proxbase::proxemics

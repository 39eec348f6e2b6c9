// Fixed-memory inference engine for the proxemics network (docs/design.md §3, §5).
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
//   (__builtin_cpu_supports), force_isa() overrides it for tests and benchmarks. On aarch64:
//   portable (the generic code, NEON by default there) and kNeon, written with NEON intrinsics
//   (src/engine_neon_kernels.hpp; int8 with the dot-product instructions:
//   src/engine_neon_q8_kernels.hpp), chosen from getauxval(AT_HWCAP).
// * predict_batch() runs candidates in tiles of kTile rows through all layers (register-blocked
//   GEMM: each weight vector loaded once per block of rows); scratch lives on the stack (~16 KB).
// * The kernels, loading and quantising are private to the library (src/engine_kernels.hpp,
//   src/engine_q8_kernels.hpp, src/engine_impl.hpp, src/engine_load.hpp); the default network
//   is instantiated once, in src/engine.cpp and src/engine_load.cpp, at -O3. Code that needs
//   another shape (the engine's tests) includes those private headers itself.
// * Precision: EnginePrecision::kFp32 (the default after load(); the kernels above, unchanged)
//   or kInt8 (src/engine_q8_kernels.hpp: layer 0 fp32, later layers int8 weights x uint8 activations with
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

// kNeon: aarch64 Advanced SIMD (src/engine_neon_kernels.hpp); the x86 sets exist on x86 only.
enum class EngineIsa : std::uint8_t { kPortable = 0, kAvx2 = 1, kAvx512 = 2, kNeon = 3 };
const char* to_string(EngineIsa isa) noexcept;
bool isa_supported(EngineIsa isa) noexcept;
EngineIsa best_supported_isa() noexcept;

enum class EnginePrecision : std::uint8_t { kFp32 = 0, kInt8 = 1 };
const char* to_string(EnginePrecision precision) noexcept;
// kInt8 needs AVX512-F/BW/VL/DQ and AVX512-VNNI (checked with __builtin_cpu_supports); on
// aarch64 the dot-product instructions (getauxval(AT_HWCAP) & HWCAP_ASIMDDP).
bool precision_supported(EnginePrecision precision) noexcept;

struct Prediction {
  float score = std::numeric_limits<float>::quiet_NaN();  // 0..100; NaN when !ok
  bool ok = false;  // false: non-finite input, no model loaded, or a non-finite network output
};

#if defined(__x86_64__) || defined(__i386__) || defined(__aarch64__)
#define PROXBASE_ENGINE_HAS_Q8 1
#else
#define PROXBASE_ENGINE_HAS_Q8 0
#endif
// The x86 kernel sets' function targets; elsewhere those entry points are plain (never selected).
#if defined(__x86_64__) || defined(__i386__)
#define PROXBASE_X86_TARGET(isa) __attribute__((target(isa)))
#else
#define PROXBASE_X86_TARGET(isa)
#endif

// Attributes the member kernels are declared with (defined in the private headers).
#define PROXBASE_ENGINE_INLINE [[gnu::always_inline]] inline
// The target the int8 entry points are compiled for (and every helper inlined into them).
#if defined(__aarch64__)
#define PROXBASE_Q8_TARGET "arch=armv8.2-a+dotprod"  // src/engine_neon_q8_kernels.hpp
#else
#define PROXBASE_Q8_TARGET "avx512f,avx512vl,avx512bw,avx512dq,avx512vnni,avx2,fma"
#endif
#define PROXBASE_Q8_INLINE [[gnu::always_inline]] __attribute__((target(PROXBASE_Q8_TARGET))) inline

namespace engine_detail {
constexpr int pad16(int n) { return (n + 15) / 16 * 16; }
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

  // RT. The same at an explicit precision (kInt8 on a CPU without it runs fp32).
  Prediction predict(const FeatureVector& features, EnginePrecision precision,
                     std::array<float, kScoreClasses>* distribution = nullptr) const noexcept;
  void predict_batch(const FeatureVector* features, int n, float* scores,
                     EnginePrecision precision) const noexcept;

  bool loaded() const noexcept { return loaded_; }
  std::uint32_t model_version_id() const noexcept { return model_version_id_; }
  ScoreMode score_mode() const noexcept { return score_mode_; }
  float tau_default() const noexcept { return tau_default_; }
  // RT. The model's bearing correction at this bearing (model_file.hpp), m; 0 without one.
  double bearing_correction_m(double bearing_rad) const noexcept {
    if (!has_correction_ || !std::isfinite(bearing_rad)) return 0.0;
    constexpr double kStep = 6.283185307179586 / kBearingCorrectionKnots;
    double u = std::fmod(bearing_rad, 6.283185307179586);
    if (u < 0) u += 6.283185307179586;
    const double x = u / kStep;
    const int k = static_cast<int>(x) % kBearingCorrectionKnots;
    const double f = x - std::floor(x);
    const double a = correction_[static_cast<std::size_t>(k)];
    const double b = correction_[static_cast<std::size_t>((k + 1) % kBearingCorrectionKnots)];
    return a + f * (b - a);
  }
  bool has_bearing_correction() const noexcept { return has_correction_; }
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
  template <int W, int Rows>
  PROXBASE_ENGINE_INLINE void forward_tile(const float* x, float* logits) const noexcept;
  // am: the argmax score (score_mode_ kArgmax only), taken inside the ISA's target.
  template <int W>
  PROXBASE_ENGINE_INLINE void score_one_impl(const float* x, float* e, float* mass,
                                             float* moment, float* am) const noexcept;
  template <int W, int Rows>
  PROXBASE_ENGINE_INLINE void score_tile_impl(const float* x, float* e, float* mass,
                                              float* moment, float* am) const noexcept;
  template <int W>
  PROXBASE_ENGINE_INLINE float argmax_fast(const float* e, float mass) const noexcept;
  // The per-ISA kernel sets (engine_impl.hpp): batch 1, and tiles of Rows = 16, 4 or 1 rows.
  void score_one_portable(const float* x, float* e, float* m, float* mo,
                          float* am) const noexcept;
  PROXBASE_X86_TARGET("avx2,fma") void score_one_avx2(const float* x, float* e, float* m,
                                                      float* mo, float* am) const noexcept;
  PROXBASE_X86_TARGET("avx512f,avx512vl,avx2,fma") void score_one_avx512(
      const float* x, float* e, float* m, float* mo, float* am) const noexcept;
  template <int Rows>
  void score_tile_portable(const float* x, float* e, float* m, float* mo,
                           float* am) const noexcept;
  template <int Rows>
  PROXBASE_X86_TARGET("avx2,fma") void score_tile_avx2(const float* x, float* e, float* m,
                                                       float* mo, float* am) const noexcept;
  template <int Rows>
  PROXBASE_X86_TARGET("avx512f,avx512vl,avx2,fma") void score_tile_avx512(
      const float* x, float* e, float* m, float* mo, float* am) const noexcept;
  // The NEON set (aarch64; src/engine_neon_kernels.hpp; elsewhere the portable one).
  void score_one_neon(const float* x, float* e, float* m, float* mo, float* am) const noexcept;
  template <int Rows>
  void score_tile_neon(const float* x, float* e, float* m, float* mo, float* am) const noexcept;
  template <int Rows>
  void score_tile(const float* x, float* e, float* m, float* mo, float* am,
                  bool int8) const noexcept;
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
  template <int L, int Rows>
  PROXBASE_Q8_INLINE void q8_layers_tile(const float* in, float* a, float* b,
                                         float* e) const noexcept;
  // am: the argmax score (score_mode_ kArgmax only), taken in the same target.
  __attribute__((target(PROXBASE_Q8_TARGET))) void score_one_q8(const float* x, float* e,
                                                                float* m, float* mo,
                                                                float* am) const noexcept;
  template <int Rows>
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
  std::array<float, kBearingCorrectionKnots> correction_{};
  bool has_correction_ = false;
  std::array<float, kSgMaxWindow> sg_center_{};  // the SG centre row (int8 argmax)
  float argmax_tol_ = 0.0f;  // near-tie margin of argmax_score, 8 x 2^-24 (w + 3) max_i sum_j |c_ij|
  EngineIsa isa_ = EngineIsa::kPortable;
  EnginePrecision precision_ = EnginePrecision::kFp32;
  bool int8_supported_ = false;
  bool loaded_ = false;
};

using DefaultEngine = Engine<kFeatureCount, 64, 64, 64, kScoreClasses>;

extern template class Engine<kFeatureCount, 64, 64, 64, kScoreClasses>;

}  // namespace proxbase::proxemics

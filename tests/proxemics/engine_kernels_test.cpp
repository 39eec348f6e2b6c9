// The engine's kernel sets against each other, on every CPU it runs on: the portable set is the
// reference each other set (AVX2, AVX-512, NEON; int8 VNNI or dot product) is held to. On arm64
// ctest runs this binary under qemu twice (tests/proxemics/CMakeLists.txt): qemu's default CPU
// (with the dot product: the NEON fp32 and int8 sets) and a Cortex-A57 (NEON only, int8 falls
// back to fp32). engine_test's agreement tests cover every set too (against a double-precision
// reference, batch = one by one, the same bits in a tile of any size).
#include "proxbase/proxemics/engine.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "random_model.hpp"

namespace proxbase::proxemics {
namespace {

using testing::random_features;
using testing::random_model;

const std::vector<int> kDefaultDims = {14, 64, 64, 64, 101};
constexpr EngineIsa kAllIsas[] = {EngineIsa::kPortable, EngineIsa::kAvx2, EngineIsa::kAvx512,
                                  EngineIsa::kNeon};

// PROXBASE_EXPECT_KERNELS names the sets the run must have ("neon", "int8", "avx2", ...; comma
// separated, "no-<set>" for one it must not have): the qemu runs set it, so that a CPU model
// without the dot product, or a detection that fails, cannot pass by skipping the int8 tests.
TEST(EngineKernels, the_cpu_has_the_kernel_sets_the_run_expects) {
  std::printf("kernel sets: best %s, int8 %s\n", to_string(best_supported_isa()),
              precision_supported(EnginePrecision::kInt8) ? "yes" : "no");
  const char* expect = std::getenv("PROXBASE_EXPECT_KERNELS");
  if (expect == nullptr) GTEST_SKIP() << "PROXBASE_EXPECT_KERNELS not set";
  const std::string list = expect;
  std::size_t start = 0;
  while (start < list.size()) {
    const std::size_t comma = std::min(list.find(',', start), list.size());
    std::string name = list.substr(start, comma - start);
    start = comma + 1;
    const bool want = name.rfind("no-", 0) != 0;
    if (!want) name = name.substr(3);
    bool has = false;
    if (name == "int8") {
      has = precision_supported(EnginePrecision::kInt8);
    } else {
      bool known = false;
      for (EngineIsa isa : kAllIsas) {
        if (name == to_string(isa)) {
          known = true;
          has = isa_supported(isa);
        }
      }
      ASSERT_TRUE(known) << "unknown kernel set " << name;
    }
    EXPECT_EQ(has, want) << name;
  }
  auto engine = std::make_unique<DefaultEngine>();
  ASSERT_TRUE(engine->load(random_model(kDefaultDims, 3)));
  EXPECT_EQ(engine->isa(), best_supported_isa()) << "load() picks the best set";
}

// Scores and smoothed probabilities of one-by-one and batched predictions, argmax and
// expectation scoring, of every fp32 set against the portable set on the same inputs.
TEST(EngineKernels, every_fp32_kernel_set_agrees_with_the_portable_set) {
  struct Case {
    int window;
    int order;
    ScoreMode mode;
  };
  for (Case c : {Case{5, 3, ScoreMode::kArgmax}, Case{11, 3, ScoreMode::kExpectation}}) {
    auto engine = std::make_unique<DefaultEngine>();
    ASSERT_TRUE(engine->load(random_model(kDefaultDims, 41, c.window, c.order, c.mode)));
    std::mt19937 rng(42);
    std::vector<FeatureVector> xs(233);
    for (auto& x : xs) x = random_features(rng);
    const int n = static_cast<int>(xs.size());
    ASSERT_TRUE(engine->force_isa(EngineIsa::kPortable));
    std::vector<float> ref_batch(xs.size());
    engine->predict_batch(xs.data(), n, ref_batch.data());
    std::vector<std::array<float, kScoreClasses>> ref_p(xs.size());
    std::vector<float> ref_one(xs.size());
    for (std::size_t i = 0; i < xs.size(); ++i) ref_one[i] = engine->predict(xs[i], &ref_p[i]).score;
    for (EngineIsa isa : kAllIsas) {
      if (!engine->force_isa(isa)) continue;
      std::vector<float> batch(xs.size());
      engine->predict_batch(xs.data(), n, batch.data());
      double worst_score = 0.0;
      double worst_p = 0.0;
      int argmax_differs = 0;
      for (std::size_t i = 0; i < xs.size(); ++i) {
        std::array<float, kScoreClasses> p{};
        const float one = engine->predict(xs[i], &p).score;
        ASSERT_TRUE(std::isfinite(one) && std::isfinite(batch[i])) << to_string(isa) << " " << i;
        if (c.mode == ScoreMode::kArgmax) {
          argmax_differs += (one != ref_one[i]) + (batch[i] != ref_batch[i]);
        } else {
          worst_score = std::max({worst_score, static_cast<double>(std::abs(one - ref_one[i])),
                                  static_cast<double>(std::abs(batch[i] - ref_batch[i]))});
        }
        for (std::size_t k = 0; k < p.size(); ++k) {
          worst_p = std::max(worst_p, static_cast<double>(std::abs(p[k] - ref_p[i][k])));
        }
      }
      std::printf("%-9s vs portable (%s, window %d): max |score diff| %.2e, max |p diff| %.2e, "
                  "argmax differs %d of %d\n",
                  to_string(isa), c.mode == ScoreMode::kArgmax ? "argmax" : "expectation",
                  c.window, worst_score, worst_p, argmax_differs, 2 * n);
      // engine_test's tolerances for a kernel set (1e-5 on p against the double reference).
      EXPECT_LT(worst_score, 1e-4) << to_string(isa);
      EXPECT_LT(worst_p, 2e-5) << to_string(isa);
      EXPECT_LE(argmax_differs, 2) << to_string(isa) << ": near-ties only";
    }
  }
}

// int8 (VNNI or the dot product) against fp32 where the CPU has it: engine_test's
// int8_tracks_the_fp32_engine_within_the_measured_tolerance bound on the expectation score, here
// on one model, batched and one by one, so the arm64 runs compare the same figure as x86.
TEST(EngineKernels, int8_tracks_fp32_batched_and_one_by_one) {
  if (!precision_supported(EnginePrecision::kInt8)) {
    GTEST_SKIP() << "CPU without int8 kernels (AVX512-VNNI; aarch64: dot product)";
  }
  auto engine = std::make_unique<DefaultEngine>();
  ASSERT_TRUE(engine->load(random_model(kDefaultDims, 8, 5, 3)));
  std::mt19937 rng(108);
  std::vector<FeatureVector> xs(226);
  for (auto& x : xs) x = random_features(rng);
  const int n = static_cast<int>(xs.size());
  std::vector<float> b32(xs.size()), b8(xs.size());
  engine->predict_batch(xs.data(), n, b32.data(), EnginePrecision::kFp32);
  engine->predict_batch(xs.data(), n, b8.data(), EnginePrecision::kInt8);
  double worst = 0.0;
  double worst_one = 0.0;
  for (std::size_t i = 0; i < xs.size(); ++i) {
    worst = std::max(worst, static_cast<double>(std::abs(b8[i] - b32[i])));
    const float one = engine->predict(xs[i], EnginePrecision::kInt8).score;
    worst_one = std::max(worst_one, static_cast<double>(std::abs(one - b32[i])));
  }
  std::printf("int8 vs fp32: max |score diff| batched %.3f, one by one %.3f\n", worst, worst_one);
  EXPECT_LT(worst, 0.6);
  EXPECT_LT(worst_one, 0.6);
}

}  // namespace
}  // namespace proxbase::proxemics

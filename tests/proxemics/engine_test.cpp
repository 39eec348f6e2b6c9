// Engine<14, 16, 101> is instantiated here: GCC notes -Wpsabi for the inlined vector helpers.
#pragma GCC diagnostic ignored "-Wpsabi"
#include "proxbase/proxemics/engine.hpp"
// A network of the test's own shape needs the engine's private definitions.
#include "engine_impl.hpp"
#include "engine_load.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cstdio>
#include <memory>
#include <random>

#include "limit_malloc.hpp"
#include "random_model.hpp"

namespace proxbase::proxemics {
namespace {

using testing::random_features;
using testing::random_model;
using testing::reference_predict;

const std::vector<int> kDefaultDims = {14, 64, 64, 64, 101};

std::vector<EngineIsa> supported_isas() {
  std::vector<EngineIsa> out;
  for (EngineIsa isa :
       {EngineIsa::kPortable, EngineIsa::kAvx2, EngineIsa::kAvx512, EngineIsa::kNeon}) {
    if (isa_supported(isa)) out.push_back(isa);
  }
  return out;
}

struct SmoothingCase {
  int window;
  int order;
  ScoreMode mode;
};

TEST(Engine, agrees_with_a_double_precision_reference_forward_to_1e_5_on_every_kernel_set) {
  for (SmoothingCase c : {SmoothingCase{1, 0, ScoreMode::kExpectation},
                          SmoothingCase{61, 1, ScoreMode::kExpectation},
                          SmoothingCase{11, 3, ScoreMode::kExpectation},
                          SmoothingCase{21, 2, ScoreMode::kArgmax}}) {
    const ModelData model = random_model(kDefaultDims, 7, c.window, c.order, c.mode);
    auto engine = std::make_unique<DefaultEngine>();
    std::string error;
    ASSERT_TRUE(engine->load(model, &error)) << error;
    for (EngineIsa isa : supported_isas()) {
      ASSERT_TRUE(engine->force_isa(isa));
      std::mt19937 rng(3);
      double worst_p = 0.0, worst_score = 0.0;
      for (int trial = 0; trial < 200; ++trial) {
        const FeatureVector x = random_features(rng);
        std::vector<double> ref_p;
        const double ref = reference_predict(model, x, &ref_p);
        std::array<float, kScoreClasses> p{};
        const Prediction with_p = engine->predict(x, &p);
        const Prediction plain = engine->predict(x);
        ASSERT_TRUE(with_p.ok && plain.ok);
        for (int k = 0; k < kScoreClasses; ++k) {
          worst_p = std::max(worst_p, std::abs(p[k] - ref_p[k]));
        }
        if (c.mode == ScoreMode::kExpectation) {
          worst_score = std::max(worst_score, std::abs(plain.score - ref) / 100.0);
          worst_score = std::max(worst_score, std::abs(with_p.score - ref) / 100.0);
        } else {
          EXPECT_EQ(with_p.score, plain.score);
        }
      }
      EXPECT_LT(worst_p, 1e-5) << to_string(isa) << " window " << c.window;
      EXPECT_LT(worst_score, 1e-5) << to_string(isa) << " window " << c.window;
    }
  }
}

TEST(Engine, batched_sweep_equals_one_by_one_for_any_length_and_marks_non_finite_rows) {
  const ModelData model = random_model(kDefaultDims, 11, 61, 1);
  auto engine = std::make_unique<DefaultEngine>();
  ASSERT_TRUE(engine->load(model));
  std::mt19937 rng(5);
  std::vector<FeatureVector> xs(300);
  for (auto& x : xs) x = random_features(rng);
  xs[17][4] = std::numeric_limits<float>::quiet_NaN();
  xs[40][0] = std::numeric_limits<float>::infinity();
  for (EngineIsa isa : supported_isas()) {
    ASSERT_TRUE(engine->force_isa(isa));
    for (int n : {0, 1, 15, 16, 17, 226, 300}) {
      std::vector<float> scores(static_cast<std::size_t>(n) + 1, -7.0f);
      engine->predict_batch(xs.data(), n, scores.data());
      for (int i = 0; i < n; ++i) {
        const Prediction one = engine->predict(xs[static_cast<std::size_t>(i)]);
        if (!one.ok) {
          EXPECT_TRUE(std::isnan(scores[i])) << i;
        } else {
          EXPECT_NEAR(scores[i], one.score, 1e-4) << to_string(isa) << " row " << i;
        }
      }
      EXPECT_EQ(scores[static_cast<std::size_t>(n)], -7.0f) << "wrote past n";
    }
  }
}

// predict_batch runs tiles of 16, 4 and 1 rows; the coarse-to-fine search relies on a row's
// score being the same bits whichever tile it lands in (its answers must not depend on how
// its batches were cut).
TEST(Engine, a_rows_batched_score_is_the_same_bits_in_a_tile_of_any_size) {
  for (const SmoothingCase c : {SmoothingCase{5, 3, ScoreMode::kArgmax},
                                SmoothingCase{61, 1, ScoreMode::kExpectation}}) {
    auto engine = std::make_unique<DefaultEngine>();
    ASSERT_TRUE(engine->load(random_model(kDefaultDims, 31, c.window, c.order, c.mode)));
    std::mt19937 rng(8);
    std::vector<FeatureVector> xs(40);
    for (auto& x : xs) x = random_features(rng);
    for (EngineIsa isa : supported_isas()) {
      ASSERT_TRUE(engine->force_isa(isa));
      for (EnginePrecision precision : {EnginePrecision::kFp32, EnginePrecision::kInt8}) {
        std::vector<float> all(xs.size());
        engine->predict_batch(xs.data(), static_cast<int>(xs.size()), all.data(), precision);
        for (int start = 0; start < 8; ++start) {
          for (int n = 1; start + n <= static_cast<int>(xs.size()); n += 1 + n / 3) {
            std::vector<float> part(static_cast<std::size_t>(n));
            engine->predict_batch(xs.data() + start, n, part.data(), precision);
            for (int i = 0; i < n; ++i) {
              ASSERT_EQ(std::bit_cast<std::uint32_t>(part[static_cast<std::size_t>(i)]),
                        std::bit_cast<std::uint32_t>(all[static_cast<std::size_t>(start + i)]))
                  << to_string(isa) << " " << to_string(precision) << " start " << start
                  << " n " << n << " row " << i;
            }
          }
        }
      }
    }
  }
}

// The RT contract: after load() and one pass of the same calls (which touches the code and stack
// pages the calls use; the daemon's mlockall and stack pre-fault do this on the robot), the
// calls allocate nothing and fault no page in. Every kernel set the CPU has is checked, so that a
// CI machine with another set than this one's cannot find what this machine did not.
template <typename Body>
void expect_no_allocation_after_one_pass(DefaultEngine& engine, const Body& body) {
  for (EngineIsa isa : supported_isas()) {
    ASSERT_TRUE(engine.force_isa(isa));
    float sink = body(0);
    ::proxbase::testing::AllocationGuard guard;
    for (int i = 0; i < 1000; ++i) sink += body(i);
    const ::proxbase::testing::AllocationCounts counts = guard.counts();
    EXPECT_EQ(counts.allocations, 0) << to_string(isa);
    EXPECT_EQ(counts.minor_page_faults, 0) << to_string(isa);
    EXPECT_TRUE(std::isfinite(sink)) << to_string(isa);
  }
}

TEST(Engine, predict_and_sweep_make_no_heap_allocation_after_load) {
  auto engine = std::make_unique<DefaultEngine>();
  ASSERT_TRUE(engine->load(random_model(kDefaultDims, 1, 61, 1)));
  std::mt19937 rng(1);
  std::vector<FeatureVector> xs(226);
  for (auto& x : xs) x = random_features(rng);
  std::vector<float> scores(xs.size());
  std::array<float, kScoreClasses> p{};
  expect_no_allocation_after_one_pass(*engine, [&](int i) {
    float sink = engine->predict(xs[static_cast<std::size_t>(i % 226)]).score;
    sink += engine->predict(xs[0], &p).score;
    if (i % 50 == 0) engine->predict_batch(xs.data(), 226, scores.data());
    return sink;
  });
}

TEST(Engine, non_finite_features_or_no_model_give_not_ok_and_nan) {
  auto engine = std::make_unique<DefaultEngine>();
  FeatureVector x{};
  EXPECT_FALSE(engine->predict(x).ok);
  ASSERT_TRUE(engine->load(random_model(kDefaultDims, 2)));
  EXPECT_TRUE(engine->predict(x).ok);
  x[6] = std::numeric_limits<float>::quiet_NaN();
  const Prediction p = engine->predict(x);
  EXPECT_FALSE(p.ok);
  EXPECT_TRUE(std::isnan(p.score));
}

TEST(Engine, load_refuses_mismatched_models_with_a_reason_and_keeps_the_previous_one) {
  auto engine = std::make_unique<DefaultEngine>();
  ModelData good = random_model(kDefaultDims, 3);
  good.model_version_id = 42;
  ASSERT_TRUE(engine->load(good));
  const FeatureVector x = [] { std::mt19937 r(9); return random_features(r); }();
  const float before = engine->predict(x).score;

  auto expect_refused = [&](ModelData m, const std::string& needle) {
    std::string error;
    EXPECT_FALSE(engine->load(m, &error));
    EXPECT_NE(error.find(needle), std::string::npos) << error;
    EXPECT_EQ(engine->model_version_id(), 42u);
    EXPECT_EQ(engine->predict(x).score, before);
  };
  expect_refused(random_model({14, 32, 64, 64, 101}, 3), "layer 0 is 14->32");
  expect_refused(random_model({14, 64, 64, 101}, 3), "3 layers");
  ModelData m = good;
  m.layers[3].activation = Activation::kRelu;
  expect_refused(m, "identity");
  m = good;
  m.layers[1].weight[5] = std::numeric_limits<float>::infinity();
  expect_refused(m, "non-finite weight");
  m = good;
  m.feature_std[13] = 0.0f;
  expect_refused(m, "feature a");
  m = good;
  m.sg_window = 60;
  expect_refused(m, "odd");
  m = good;
  m.layers[2].bias.pop_back();
  expect_refused(m, "sizes");
}

TEST(Engine, a_smaller_compile_time_network_loads_a_model_of_its_own_shape) {
  auto engine = std::make_unique<Engine<14, 16, 101>>();
  const ModelData m = random_model({14, 16, 101}, 4, 5, 2);
  std::string error;
  ASSERT_TRUE(engine->load(m, &error)) << error;
  std::mt19937 rng(2);
  for (int i = 0; i < 20; ++i) {
    const FeatureVector x = random_features(rng);
    EXPECT_NEAR(engine->predict(x).score, reference_predict(m, x), 1e-3);
  }
}

// ---- Reduced precision (int8, AVX512-VNNI) -----------------------------------------------

TEST(EnginePrecision, fp32_stays_the_default_and_int8_runs_only_where_the_cpu_has_it) {
  auto engine = std::make_unique<DefaultEngine>();
  ASSERT_TRUE(engine->load(random_model(kDefaultDims, 5, 5, 3)));
  EXPECT_EQ(engine->precision(), EnginePrecision::kFp32);
  const bool has_int8 = precision_supported(EnginePrecision::kInt8);
  EXPECT_EQ(engine->effective_precision(EnginePrecision::kInt8),
            has_int8 ? EnginePrecision::kInt8 : EnginePrecision::kFp32);
  EXPECT_EQ(engine->force_precision(EnginePrecision::kInt8), has_int8);
  EXPECT_EQ(engine->precision(), has_int8 ? EnginePrecision::kInt8 : EnginePrecision::kFp32);
  ASSERT_TRUE(engine->force_precision(EnginePrecision::kFp32));
  std::mt19937 rng(8);
  for (int i = 0; i < 50; ++i) {
    const FeatureVector x = random_features(rng);
    EXPECT_EQ(engine->predict(x).score, engine->predict(x, EnginePrecision::kFp32).score);
  }
  EXPECT_EQ(engine->load(random_model(kDefaultDims, 6)), true);
  EXPECT_EQ(engine->precision(), EnginePrecision::kFp32) << "load() resets to fp32";
}

// The fp32 argmax score skips building the distribution: it must equal the full path (the
// score predict() gives when asked for the distribution) exactly, on the committed model's
// smoothing (window 5, order 3) and others.
TEST(EnginePrecision, fp32_argmax_without_the_distribution_equals_the_full_path_exactly) {
  for (SmoothingCase c : {SmoothingCase{5, 3, ScoreMode::kArgmax},
                          SmoothingCase{1, 0, ScoreMode::kArgmax},
                          SmoothingCase{61, 1, ScoreMode::kArgmax}}) {
    for (unsigned seed : {21u, 22u}) {
      auto engine = std::make_unique<DefaultEngine>();
      ASSERT_TRUE(engine->load(random_model(kDefaultDims, seed, c.window, c.order, c.mode)));
      std::mt19937 rng(seed);
      std::vector<FeatureVector> xs(500);
      for (auto& x : xs) x = random_features(rng);
      std::vector<float> batch(xs.size());
      engine->predict_batch(xs.data(), static_cast<int>(xs.size()), batch.data());
      for (std::size_t i = 0; i < xs.size(); ++i) {
        std::array<float, kScoreClasses> p{};
        const float full = engine->predict(xs[i], &p).score;
        ASSERT_EQ(engine->predict(xs[i]).score, full) << "window " << c.window << " item " << i;
        ASSERT_EQ(batch[i], full) << "window " << c.window << " item " << i;
      }
    }
  }
}

// int8 against the fp32 engine on random networks (expectation scores, 0..100). Measured on
// these 9 models x 300 inputs: max |int8 - fp32| 0.18 score points (mean 0.04) and 7.2e-3 on a
// smoothed class probability (weights int8 per column, activations uint8 per vector: steps of
// 0.4 % of each range); the bounds leave ~3x. The committed model's figures (SocNav1: MAE,
// argmax flips, comfort distances) are in proxemics_rt/README.md.
TEST(EnginePrecision, int8_tracks_the_fp32_engine_within_the_measured_tolerance) {
  if (!precision_supported(EnginePrecision::kInt8)) GTEST_SKIP() << "CPU without int8 kernels";
  double worst_score = 0.0, worst_p = 0.0, sum = 0.0;
  int count = 0;
  for (SmoothingCase c : {SmoothingCase{1, 0, ScoreMode::kExpectation},
                          SmoothingCase{5, 3, ScoreMode::kExpectation},
                          SmoothingCase{61, 1, ScoreMode::kExpectation}}) {
    for (unsigned seed : {7u, 8u, 9u}) {
      auto engine = std::make_unique<DefaultEngine>();
      ASSERT_TRUE(engine->load(random_model(kDefaultDims, seed, c.window, c.order, c.mode)));
      std::mt19937 rng(seed + 100);
      for (int trial = 0; trial < 300; ++trial) {
        const FeatureVector x = random_features(rng);
        std::array<float, kScoreClasses> p32{}, p8{};
        const Prediction a = engine->predict(x, EnginePrecision::kFp32, &p32);
        const Prediction b = engine->predict(x, EnginePrecision::kInt8, &p8);
        const Prediction b_plain = engine->predict(x, EnginePrecision::kInt8);
        ASSERT_TRUE(a.ok && b.ok && b_plain.ok);
        EXPECT_NEAR(b.score, b_plain.score, 1e-3);
        const double d = std::abs(a.score - b.score);
        worst_score = std::max(worst_score, d);
        sum += d;
        ++count;
        for (int k = 0; k < kScoreClasses; ++k) {
          worst_p = std::max(worst_p, static_cast<double>(std::abs(p32[k] - p8[k])));
        }
      }
    }
  }
  std::printf("int8 vs fp32 on random networks: max |score diff| %.3f, mean %.4f, max |p diff| "
              "%.2e\n", worst_score, sum / count, worst_p);
  EXPECT_LT(worst_score, 0.6);
  EXPECT_LT(worst_p, 2e-2);
}

// Argmax at int8 takes the first maximum of the unnormalised smoothed distribution in the
// kernel's own target; it must name a maximum of the distribution the full path builds.
TEST(EnginePrecision, int8_argmax_names_a_maximum_of_its_own_distribution) {
  if (!precision_supported(EnginePrecision::kInt8)) GTEST_SKIP() << "CPU without int8 kernels";
  auto engine = std::make_unique<DefaultEngine>();
  ASSERT_TRUE(engine->load(random_model(kDefaultDims, 31, 5, 3, ScoreMode::kArgmax)));
  std::mt19937 rng(4);
  std::vector<FeatureVector> xs(400);
  for (auto& x : xs) x = random_features(rng);
  std::vector<float> batch(xs.size());
  engine->predict_batch(xs.data(), static_cast<int>(xs.size()), batch.data(),
                        EnginePrecision::kInt8);
  int exact = 0;
  for (std::size_t i = 0; i < xs.size(); ++i) {
    std::array<float, kScoreClasses> p{};
    const float full = engine->predict(xs[i], EnginePrecision::kInt8, &p).score;
    const float fast = engine->predict(xs[i], EnginePrecision::kInt8).score;
    ASSERT_TRUE(std::isfinite(fast));
    const float top = *std::max_element(p.begin(), p.end());
    EXPECT_GE(p[static_cast<std::size_t>(fast)], top - 1e-5f) << i;
    EXPECT_GE(p[static_cast<std::size_t>(batch[i])], top - 1e-5f) << i;
    exact += fast == full;
  }
  EXPECT_GE(exact, 396) << "near-ties only";
}

TEST(EnginePrecision, int8_sweep_equals_int8_one_by_one_and_marks_non_finite_rows) {
  if (!precision_supported(EnginePrecision::kInt8)) GTEST_SKIP() << "CPU without int8 kernels";
  auto engine = std::make_unique<DefaultEngine>();
  ASSERT_TRUE(engine->load(random_model(kDefaultDims, 11, 61, 1)));
  std::mt19937 rng(5);
  std::vector<FeatureVector> xs(230);
  for (auto& x : xs) x = random_features(rng);
  xs[3][2] = std::numeric_limits<float>::quiet_NaN();
  for (int n : {0, 1, 17, 226}) {
    std::vector<float> scores(static_cast<std::size_t>(n) + 1, -7.0f);
    engine->predict_batch(xs.data(), n, scores.data(), EnginePrecision::kInt8);
    for (int i = 0; i < n; ++i) {
      const Prediction one = engine->predict(xs[static_cast<std::size_t>(i)], EnginePrecision::kInt8);
      if (!one.ok) {
        EXPECT_TRUE(std::isnan(scores[i])) << i;
      } else {
        // Batch and batch-1 sum layer 0 in different orders; a uint8 rounding may flip.
        EXPECT_NEAR(scores[i], one.score, 0.05) << "row " << i;
      }
    }
    EXPECT_EQ(scores[static_cast<std::size_t>(n)], -7.0f) << "wrote past n";
  }
}

TEST(EnginePrecision, int8_predict_and_sweep_make_no_heap_allocation) {
  auto engine = std::make_unique<DefaultEngine>();
  ASSERT_TRUE(engine->load(random_model(kDefaultDims, 1, 5, 3, ScoreMode::kArgmax)));
  std::mt19937 rng(1);
  std::vector<FeatureVector> xs(226);
  for (auto& x : xs) x = random_features(rng);
  std::vector<float> scores(xs.size());
  std::array<float, kScoreClasses> p{};
  expect_no_allocation_after_one_pass(*engine, [&](int i) {
    float sink = engine->predict(xs[static_cast<std::size_t>(i % 226)], EnginePrecision::kInt8).score;
    sink += engine->predict(xs[0], EnginePrecision::kInt8, &p).score;
    sink += engine->predict(xs[1]).score;
    if (i % 50 == 0) {
      engine->predict_batch(xs.data(), 226, scores.data(), EnginePrecision::kInt8);
      engine->predict_batch(xs.data(), 226, scores.data());
    }
    return sink;
  });
}

TEST(EnginePrecision, a_smaller_network_runs_int8_too) {
  auto engine = std::make_unique<Engine<14, 16, 101>>();
  const ModelData m = random_model({14, 16, 101}, 4, 5, 2);
  ASSERT_TRUE(engine->load(m));
  std::mt19937 rng(2);
  for (int i = 0; i < 20; ++i) {
    const FeatureVector x = random_features(rng);
    EXPECT_NEAR(engine->predict(x, EnginePrecision::kInt8).score, reference_predict(m, x), 1.0);
  }
}

}  // namespace
}  // namespace proxbase::proxemics

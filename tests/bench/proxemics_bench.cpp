// Proxemics speed table (goals in the README). Run:
//   build/tests/bench/proxemics_bench --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
// Every row is built with the same flags (-O3, the compiler's default arch); the engine picks its
// kernel set at run time. After the Google Benchmark output a summary prints each median beside
// its floor: FLOPs / the single-core peak FLOP rate measured by BM_PeakFlops in this binary.
#pragma GCC diagnostic ignored "-Wpsabi"  // engine.hpp vector helpers
#include <benchmark/benchmark.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "proxbase/proxemics/comfort_predictor.hpp"
#include "proxbase/proxemics/engine.hpp"
#include "engine_kernels.hpp"  // the vector helpers, for the peak-FLOP/s probe
#include "proxbase/proxemics/model_file.hpp"
#include "proxbase/proxemics/ray_features.hpp"
#include "random_model.hpp"

namespace pr = proxbase::proxemics;

namespace {

constexpr double kNetFlops = 2.0 * (14 * 64 + 64 * 64 + 64 * 64 + 64 * 101);  // multiply-adds x2
constexpr int kRay = 226;
#if defined(__aarch64__)
constexpr const char* kInt8Label = "int8 dotprod";
#else
constexpr const char* kInt8Label = "int8 vnni";
#endif

const pr::ModelData& model() {
  static const pr::ModelData m = [] {
    const std::filesystem::path file = std::filesystem::path(PROXBASE_SOURCE_DIR) / "models/default.pxbm";
    if (std::filesystem::exists(file)) {
      std::printf("model: %s\n", file.c_str());
      return pr::load_model_file(file);
    }
    std::printf("model: random 14-64-64-64-101 (models/default.pxbm not found; speed does not "
                "depend on the weights)\n");
    return pr::testing::random_model({14, 64, 64, 64, 101}, 1, 61, 1);
  }();
  return m;
}

std::vector<pr::FeatureVector> inputs(int n) {
  std::mt19937 rng(3);
  std::vector<pr::FeatureVector> v(static_cast<std::size_t>(n));
  for (auto& x : v) x = pr::testing::random_features(rng);
  return v;
}

// ---- Peak: 16 independent FMA chains per ISA (latency x pipes covered).
template <int W>
[[gnu::always_inline]] inline float fma_chains(long iters) {
  using V = pr::engine_detail::Vec<W>;
  V acc[16];
  for (int i = 0; i < 16; ++i) acc[i] = pr::engine_detail::splat<W>(1.0f + 0.001f * static_cast<float>(i));
  const V a = pr::engine_detail::splat<W>(0.999999f);
  const V b = pr::engine_detail::splat<W>(1e-7f);
  for (long it = 0; it < iters; ++it) {
#pragma GCC unroll 16
    for (int i = 0; i < 16; ++i) acc[i] = acc[i] * a + b;
    asm volatile("" ::: "memory");
  }
  V s = acc[0];
  for (int i = 1; i < 16; ++i) s += acc[i];
  return s[0];
}
PROXBASE_X86_TARGET("avx512f,avx512vl,avx2,fma") float peak_avx512(long n) { return fma_chains<16>(n); }
PROXBASE_X86_TARGET("avx2,fma") float peak_avx2(long n) { return fma_chains<8>(n); }
float peak_neon(long n) { return fma_chains<4>(n); }  // aarch64: 4-lane FMLA

int peak_width() {
  if (pr::isa_supported(pr::EngineIsa::kAvx512)) return 16;
  if (pr::isa_supported(pr::EngineIsa::kAvx2)) return 8;
  if (pr::isa_supported(pr::EngineIsa::kNeon)) return 4;
  return 0;
}

void BM_PeakFlops(benchmark::State& state) {
  const int w = peak_width();
  constexpr long kIters = 1 << 16;
  for (auto _ : state) {
    benchmark::DoNotOptimize(w == 16 ? peak_avx512(kIters)
                             : w == 8 ? peak_avx2(kIters)
                                      : peak_neon(kIters));
  }
  const double flops = 16.0 * w * 2.0 * kIters;
  state.counters["FLOP/s"] = benchmark::Counter(flops, benchmark::Counter::kIsIterationInvariantRate);
  state.SetLabel(w == 16 ? "avx512 fma" : w == 8 ? "avx2 fma" : "neon fma");
}
BENCHMARK(BM_PeakFlops);

// ---- Plain fixed-size Eigen implementation of the same network (standardise, 3 ReLU layers,
// logits, softmax, expectation).
struct EigenNet {
  Eigen::Matrix<float, 14, 1> mean, inv_std;
  Eigen::Matrix<float, 64, 14> w1;
  Eigen::Matrix<float, 64, 64> w2, w3;
  Eigen::Matrix<float, 101, 64> w4;
  Eigen::Matrix<float, 64, 1> b1, b2, b3;
  Eigen::Matrix<float, 101, 1> b4, k;
  explicit EigenNet(const pr::ModelData& m) {
    for (int f = 0; f < 14; ++f) { mean(f) = m.feature_mean[f]; inv_std(f) = 1.0f / m.feature_std[f]; }
    auto fill = [&](auto& w, auto& b, int l) {
      const auto& L = m.layers[static_cast<std::size_t>(l)];
      for (int o = 0; o < L.out; ++o) {
        b(o) = L.bias[static_cast<std::size_t>(o)];
        for (int i = 0; i < L.in; ++i) w(o, i) = L.weight[static_cast<std::size_t>(o * L.in + i)];
      }
    };
    fill(w1, b1, 0); fill(w2, b2, 1); fill(w3, b3, 2); fill(w4, b4, 3);
    for (int i = 0; i < 101; ++i) k(i) = static_cast<float>(i);
  }
  float score(const pr::FeatureVector& x) const {
    const Eigen::Matrix<float, 14, 1> z =
        (Eigen::Map<const Eigen::Matrix<float, 14, 1>>(x.data()) - mean).cwiseProduct(inv_std);
    const Eigen::Matrix<float, 64, 1> h1 = (w1 * z + b1).cwiseMax(0.0f);
    const Eigen::Matrix<float, 64, 1> h2 = (w2 * h1 + b2).cwiseMax(0.0f);
    const Eigen::Matrix<float, 64, 1> h3 = (w3 * h2 + b3).cwiseMax(0.0f);
    Eigen::Matrix<float, 101, 1> l = w4 * h3 + b4;
    const Eigen::Matrix<float, 101, 1> e = (l.array() - l.maxCoeff()).exp().matrix();
    return k.dot(e) / e.sum();
  }
};

void BM_EigenPlain_Batch1(benchmark::State& state) {
  auto net = std::make_unique<EigenNet>(model());
  const auto xs = inputs(64);
  std::size_t i = 0;
  for (auto _ : state) benchmark::DoNotOptimize(net->score(xs[i++ & 63]));
  state.counters["FLOP"] = kNetFlops;
}
BENCHMARK(BM_EigenPlain_Batch1);

void BM_Engine_Batch1(benchmark::State& state) {
  const auto isa = static_cast<pr::EngineIsa>(state.range(0));
  auto engine = std::make_unique<pr::DefaultEngine>();
  engine->load(model());
  if (!engine->force_isa(isa)) {
    state.SkipWithError("ISA not supported on this CPU");
    return;
  }
  const auto xs = inputs(64);
  std::size_t i = 0;
  for (auto _ : state) benchmark::DoNotOptimize(engine->predict(xs[i++ & 63]).score);
  state.SetLabel(pr::to_string(isa));
  state.counters["FLOP"] = kNetFlops;
}
BENCHMARK(BM_Engine_Batch1)->Arg(0)->Arg(1)->Arg(2)->Arg(3);

void BM_EngineInt8_Batch1(benchmark::State& state) {
  auto engine = std::make_unique<pr::DefaultEngine>();
  engine->load(model());
  if (!engine->force_precision(pr::EnginePrecision::kInt8)) {
    state.SkipWithError("int8 (AVX512-VNNI / dot product) not supported on this CPU");
    return;
  }
  const auto xs = inputs(64);
  std::size_t i = 0;
  for (auto _ : state) benchmark::DoNotOptimize(engine->predict(xs[i++ & 63]).score);
  state.SetLabel(kInt8Label);
  state.counters["FLOP"] = kNetFlops;
}
BENCHMARK(BM_EngineInt8_Batch1);

void BM_EngineInt8_Sweep226(benchmark::State& state) {
  auto engine = std::make_unique<pr::DefaultEngine>();
  engine->load(model());
  if (!engine->force_precision(pr::EnginePrecision::kInt8)) {
    state.SkipWithError("int8 (AVX512-VNNI / dot product) not supported on this CPU");
    return;
  }
  const auto xs = inputs(kRay);
  std::vector<float> scores(kRay);
  for (auto _ : state) {
    engine->predict_batch(xs.data(), kRay, scores.data());
    benchmark::DoNotOptimize(scores.data());
  }
  state.SetLabel(kInt8Label);
  state.counters["FLOP"] = kNetFlops * kRay;
}
BENCHMARK(BM_EngineInt8_Sweep226);

void BM_Engine_Sweep226(benchmark::State& state) {
  auto engine = std::make_unique<pr::DefaultEngine>();
  engine->load(model());
  if (!engine->force_isa(static_cast<pr::EngineIsa>(state.range(0)))) {
    state.SkipWithError("ISA not supported on this CPU");
    return;
  }
  const auto xs = inputs(kRay);
  std::vector<float> scores(kRay);
  for (auto _ : state) {
    engine->predict_batch(xs.data(), kRay, scores.data());
    benchmark::DoNotOptimize(scores.data());
  }
  state.SetLabel(pr::to_string(engine->isa()));
  state.counters["FLOP"] = kNetFlops * kRay;
}
BENCHMARK(BM_Engine_Sweep226)->Arg(1)->Arg(2)->Arg(3);

pr::RoomPolygon room() {
  pr::RoomPolygon r;
  const pr::Vec2 v[] = {{-3, -2.5}, {3.5, -2.5}, {3.5, 3}, {0.5, 3}, {0.5, 4}, {-3, 4}};
  for (int i = 0; i < 6; ++i) r.vertices[static_cast<std::size_t>(i)] = v[i];
  r.count = 6;
  return r;
}

void BM_Features226(benchmark::State& state) {
  const pr::RoomPolygon r = room();
  pr::FeatureVector f{};
  for (auto _ : state) {
    for (int i = 0; i < kRay; ++i) {
      const pr::Scene s = pr::ComfortPredictor::scene_on_ray({0.2, 0.5}, 0.3, r, 0.7, 2.5 - 0.01 * i);
      benchmark::DoNotOptimize(pr::compute_features(s, f));
    }
  }
  state.counters["FLOP"] = 0;
}
BENCHMARK(BM_Features226);

// The same 226 candidates incrementally (ray_features.hpp): the walls prepared once per scene,
// the ray once, then per candidate its in-room test and features (what BM_Features226 gives).
void BM_RayFeatures226(benchmark::State& state) {
  const pr::RoomPolygon r = room();
  pr::FeatureVector f{};
  pr::SceneWalls walls;
  pr::RayFeatures ray;
  bool inside[kRay];
  for (auto _ : state) {
    walls.prepare({0.2, 0.5}, 0.3, r);
    ray.begin(walls, 0.7);
    ray.inside_along(2.5, 0.01, kRay, inside);
    for (int i = 0; i < kRay; ++i) {
      if (inside[i]) ray.features_at(2.5 - 0.01 * i, f);
      benchmark::DoNotOptimize(f);
    }
  }
  state.counters["FLOP"] = 0;
}
BENCHMARK(BM_RayFeatures226);

// Ray and profile rows: arg 0 = search (0 exhaustive, 1 coarse-to-fine, stride 8), arg 1 =
// precision (0 fp32, 1 int8). FLOP counts the network evaluations the predictor actually made.
std::unique_ptr<pr::ComfortPredictor> predictor_for(const benchmark::State& state) {
  auto predictor = std::make_unique<pr::ComfortPredictor>();
  pr::ComfortConfig c;
  c.search = static_cast<pr::ComfortSearch>(state.range(0));
  c.precision = static_cast<pr::EnginePrecision>(state.range(1));
  predictor->configure(c);
  return predictor;
}
std::string mode_label(const benchmark::State& state, const pr::DefaultEngine& engine) {
  const auto precision = engine.effective_precision(static_cast<pr::EnginePrecision>(state.range(1)));
  return std::string(pr::to_string(static_cast<pr::ComfortSearch>(state.range(0)))) + " " +
         pr::to_string(precision) +
         (precision == pr::EnginePrecision::kFp32 ? std::string(" ") + pr::to_string(engine.isa()) : "");
}

void BM_ComfortRay(benchmark::State& state) {
  auto engine = std::make_unique<pr::DefaultEngine>();
  engine->load(model());
  auto predictor = predictor_for(state);
  const pr::RoomPolygon r = room();
  double bearing = 0.0;
  double evaluations = 0.0;
  for (auto _ : state) {
    const pr::ComfortResult res = predictor->comfort_distance(*engine, {0.2, 0.5}, 0.3, r, bearing);
    benchmark::DoNotOptimize(res);
    evaluations += res.evaluations;
    bearing += 0.1;
  }
  state.SetLabel(mode_label(state, *engine));
  state.counters["FLOP"] = kNetFlops * evaluations / static_cast<double>(state.iterations());
}
BENCHMARK(BM_ComfortRay)->ArgsProduct({{0, 1}, {0, 1}});

void BM_ComfortProfile36(benchmark::State& state) {
  auto engine = std::make_unique<pr::DefaultEngine>();
  engine->load(model());
  auto predictor = predictor_for(state);
  auto profile = std::make_unique<pr::ComfortProfile>();
  const pr::RoomPolygon r = room();
  double evaluations = 0.0;
  for (auto _ : state) {
    predictor->profile(*engine, {0.2, 0.5}, 0.3, r, *profile);
    benchmark::DoNotOptimize(profile->rays[0].distance_m);
    for (const pr::ComfortResult& ray : profile->rays) evaluations += ray.evaluations;
  }
  state.SetLabel(mode_label(state, *engine));
  state.counters["FLOP"] = kNetFlops * evaluations / static_cast<double>(state.iterations());
}
BENCHMARK(BM_ComfortProfile36)->ArgsProduct({{0, 1}, {0, 1}})->Unit(benchmark::kMicrosecond);

// Collects the median (or single-run) time of each row for the summary.
class SummaryReporter : public benchmark::ConsoleReporter {
 public:
  void ReportRuns(const std::vector<Run>& runs) override {
    ConsoleReporter::ReportRuns(runs);
    for (const Run& run : runs) {
      if (run.error_occurred) continue;
      const bool aggregate = run.run_type == Run::RT_Aggregate;
      if (aggregate && run.aggregate_name != "median") continue;
      const std::string name = run.run_name.str();
      Row& row = rows_[name];
      if (!aggregate && row.from_median) continue;
      row.from_median = aggregate;
      row.seconds = run.GetAdjustedRealTime() / benchmark::GetTimeUnitMultiplier(run.time_unit);
      const auto flop = run.counters.find("FLOP");
      row.flop = flop != run.counters.end() ? flop->second.value : 0.0;
      row.label = run.report_label;
      const auto rate = run.counters.find("FLOP/s");
      if (rate != run.counters.end()) peak_ = rate->second.value;
      if (order_.empty() || std::find(order_.begin(), order_.end(), name) == order_.end()) {
        order_.push_back(name);
      }
    }
  }
  void Finalize() override {
    ConsoleReporter::Finalize();
    std::printf("\nSummary (medians when repeated). Peak: %.1f GFLOP/s single core; floor = the "
                "row's network FLOPs / peak.\n", peak_ / 1e9);
    std::printf("%-26s %-28s %12s %12s %8s %8s  %s\n", "row", "kernels / mode", "time", "floor",
                "x floor", "x Eigen", "goal");
    const double eigen = rows_.count("BM_EigenPlain_Batch1") ? rows_["BM_EigenPlain_Batch1"].seconds : 0;
    for (const std::string& name : order_) {
      const Row& r = rows_[name];
      if (name == "BM_PeakFlops") continue;
      const double floor = peak_ > 0 && r.flop > 0 ? r.flop / peak_ : 0.0;
      char goal[96] = "";
      auto verdict = [](bool met) { return met ? "met" : "NOT met"; };
      // Goals of issue 27 (fp32 rows; int8 rows are shown against the same figures).
      const bool fp32 = r.label.find("int8") == std::string::npos;
      if ((name.rfind("BM_Engine_Batch1", 0) == 0 || name == "BM_EngineInt8_Batch1") && eigen > 0) {
        const double ratio = r.seconds / eigen;
        std::snprintf(goal, sizeof goal, "<= 0.5x Eigen: %s", verdict(ratio <= 0.5));
      } else if (name.rfind("BM_ComfortRay/1", 0) == 0) {
        std::snprintf(goal, sizeof goal, "<= 12 us%s: %s", fp32 ? "" : " (fp32 goal)",
                      verdict(r.seconds <= 12e-6));
      } else if (name.rfind("BM_ComfortProfile36/1", 0) == 0) {
        std::snprintf(goal, sizeof goal, "<= 0.4 ms%s: %s", fp32 ? "" : " (fp32 goal)",
                      verdict(r.seconds <= 0.4e-3));
      } else if (name == "BM_RayFeatures226") {
        std::snprintf(goal, sizeof goal, "<= 40 us: %s; %.1fx faster than compute_features",
                      verdict(r.seconds <= 40e-6),
                      rows_.count("BM_Features226") ? rows_["BM_Features226"].seconds / r.seconds : 0.0);
      } else if (name == "BM_EigenPlain_Batch1") {
        std::snprintf(goal, sizeof goal, "baseline");
      }
      // x Eigen: against the plain Eigen network run once per evaluation the row made.
      char eigen_text[32] = "-";
      if (eigen > 0 && r.flop > 0) {
        std::snprintf(eigen_text, sizeof eigen_text, "%.2f", r.seconds / (eigen * r.flop / kNetFlops));
      }
      char floor_text[32] = "-";
      char ratio_text[32] = "-";
      if (floor > 0) {
        std::snprintf(floor_text, sizeof floor_text, "%.3f us", floor * 1e6);
        std::snprintf(ratio_text, sizeof ratio_text, "%.2f", r.seconds / floor);
      }
      std::printf("%-26s %-28s %9.3f us %12s %8s %8s  %s\n", name.c_str(), r.label.c_str(),
                  r.seconds * 1e6, floor_text, ratio_text, eigen_text, goal);
    }
  }

 private:
  struct Row {
    double seconds = 0;
    double flop = 0;
    std::string label;
    bool from_median = false;
  };
  std::map<std::string, Row> rows_;
  std::vector<std::string> order_;
  double peak_ = 0;
};

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  (void)model();
  SummaryReporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  benchmark::Shutdown();
  return 0;
}

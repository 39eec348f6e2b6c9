// Accuracy cost of the predictor's speed choices, measured with the committed model on
// SocNav1 (not a test: prints figures). Run:
//   build/tests/bench/proxemics_accuracy [--data DIR] [--model FILE] [--bearings N]
// 1. Scores: the engine's fp32 and int8 scores of the single-person test items (MAE against the
//    labels, beside the trainer's own forward pass), and |fp32 - int8| over every filtered item.
// 2. Comfort distances: every filtered SocNav1 scene (room and person as recorded, mirrors
//    included) at N random bearings; each search mode / precision against the exhaustive fp32
//    answer: fraction identical, p99 and max |difference| in cm, mean network evaluations.
#pragma GCC diagnostic ignored "-Wpsabi"  // engine.hpp vector helpers
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "proxbase/proxemics/comfort_predictor.hpp"
#include "proxbase/proxemics/engine.hpp"
#include "proxbase/learn/socnav1.hpp"
#include "proxbase/learn/trainer.hpp"
#include "proxbase/proxemics/model_file.hpp"

namespace pr = proxbase::proxemics;
namespace pl = proxbase::learn;

namespace {

struct Scene {
  pr::Vec2 person;
  double orientation;
  pr::RoomPolygon room;
  double bearing;
};

struct Variant {
  const char* name;
  pr::ComfortSearch search;
  int stride;
  pr::EnginePrecision precision;
};

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const std::size_t i = static_cast<std::size_t>(std::ceil(q * static_cast<double>(v.size()))) - 1;
  return v[std::min(i, v.size() - 1)];
}

void score_figures(const pr::ModelData& model, const pr::DefaultEngine& engine,
                   const pl::SocNavDataset& data) {
  // Test split: trainer forward pass vs engine fp32 vs engine int8.
  const int n = static_cast<int>(data.test.size());
  Eigen::MatrixXd x(pr::kFeatureCount, n);
  std::vector<pr::FeatureVector> f(static_cast<std::size_t>(n));
  for (int j = 0; j < n; ++j) {
    f[static_cast<std::size_t>(j)] = pl::item_features(data.test[static_cast<std::size_t>(j)]);
    for (int k = 0; k < pr::kFeatureCount; ++k) x(k, j) = f[static_cast<std::size_t>(j)][k];
  }
  const Eigen::VectorXd trainer = pl::model_scores(model, x);
  double mae_trainer = 0, mae_fp32 = 0, mae_int8 = 0, max_test_diff = 0;
  for (int j = 0; j < n; ++j) {
    const double label = data.test[static_cast<std::size_t>(j)].score;
    const float s32 = engine.predict(f[static_cast<std::size_t>(j)], pr::EnginePrecision::kFp32).score;
    const float s8 = engine.predict(f[static_cast<std::size_t>(j)], pr::EnginePrecision::kInt8).score;
    mae_trainer += std::abs(trainer(j) - label);
    mae_fp32 += std::abs(s32 - label);
    mae_int8 += std::abs(s8 - label);
    max_test_diff = std::max(max_test_diff, static_cast<double>(std::abs(s32 - s8)));
  }
  std::printf("test split (%d items): MAE trainer %.3f | engine fp32 %.3f | engine int8 %.3f; "
              "max |fp32 - int8| %.2f\n",
              n, mae_trainer / n, mae_fp32 / n, mae_int8 / n, max_test_diff);
  // Every filtered item (train with mirrors, dev, test): score differences.
  std::vector<double> diffs;
  int differ = 0;
  for (const auto* split : {&data.train, &data.dev, &data.test}) {
    for (const pl::SocNavItem& item : *split) {
      const pr::FeatureVector v = pl::item_features(item);
      const float s32 = engine.predict(v, pr::EnginePrecision::kFp32).score;
      const float s8 = engine.predict(v, pr::EnginePrecision::kInt8).score;
      diffs.push_back(std::abs(s32 - s8));
      differ += s32 != s8;
    }
  }
  std::printf("all %zu filtered items: int8 score differs from fp32 on %d (%.1f %%); "
              "|diff| mean %.3f, p99 %.2f, max %.2f (score points, 0..100)\n",
              diffs.size(), differ, 100.0 * differ / static_cast<double>(diffs.size()),
              [&] { double s = 0; for (double d : diffs) s += d; return s / static_cast<double>(diffs.size()); }(),
              percentile(diffs, 0.99), percentile(diffs, 1.0));
}

std::vector<Scene> scenes(const pl::SocNavDataset& data, int bearings, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-M_PI, M_PI);
  std::vector<Scene> out;
  for (const auto* split : {&data.train, &data.dev, &data.test}) {
    for (const pl::SocNavItem& item : *split) {
      const pr::Scene s = pl::to_scene(item);
      for (int b = 0; b < bearings; ++b) out.push_back({s.person, s.person_orientation, s.room, u(rng)});
    }
  }
  return out;
}

void comfort_figures(const pr::DefaultEngine& engine, const std::vector<Scene>& all) {
  auto run = [&](pr::ComfortSearch search, int stride, pr::EnginePrecision precision,
                 std::vector<pr::ComfortResult>& out) {
    auto predictor = std::make_unique<pr::ComfortPredictor>();
    pr::ComfortConfig c;
    c.search = search;
    c.coarse_stride = stride;
    c.precision = precision;
    predictor->configure(c);
    out.clear();
    for (const Scene& s : all) {
      out.push_back(predictor->comfort_distance(engine, s.person, s.orientation, s.room, s.bearing));
    }
  };
  std::vector<pr::ComfortResult> reference, got;
  run(pr::ComfortSearch::kExhaustive, 1, pr::EnginePrecision::kFp32, reference);
  int ok = 0;
  for (const auto& r : reference) ok += r.flag == pr::ComfortFlag::kOk;
  std::printf("\ncomfort distance, %zu SocNav1 scenes x random bearing (%d with flag ok), "
              "reference: exhaustive fp32\n",
              all.size(), ok);
  std::printf("%-30s %10s %10s %9s %9s %9s %7s\n", "variant", "identical", "same flag", "p99 cm",
              "max cm", "mean cm", "evals");
  const Variant variants[] = {
      {"exhaustive int8", pr::ComfortSearch::kExhaustive, 1, pr::EnginePrecision::kInt8},
      {"coarse_to_fine/4 fp32", pr::ComfortSearch::kCoarseToFine, 4, pr::EnginePrecision::kFp32},
      {"coarse_to_fine/8 fp32", pr::ComfortSearch::kCoarseToFine, 8, pr::EnginePrecision::kFp32},
      {"coarse_to_fine/12 fp32", pr::ComfortSearch::kCoarseToFine, 12, pr::EnginePrecision::kFp32},
      {"coarse_to_fine/16 fp32", pr::ComfortSearch::kCoarseToFine, 16, pr::EnginePrecision::kFp32},
      {"coarse_to_fine/4 int8", pr::ComfortSearch::kCoarseToFine, 4, pr::EnginePrecision::kInt8},
      {"coarse_to_fine/8 int8", pr::ComfortSearch::kCoarseToFine, 8, pr::EnginePrecision::kInt8},
      {"coarse_to_fine/16 int8", pr::ComfortSearch::kCoarseToFine, 16, pr::EnginePrecision::kInt8},
  };
  for (const Variant& v : variants) {
    run(v.search, v.stride, v.precision, got);
    int identical = 0, same_flag = 0;
    double evals = 0;
    std::vector<double> diff_cm;
    for (std::size_t i = 0; i < all.size(); ++i) {
      same_flag += got[i].flag == reference[i].flag;
      identical += got[i].flag == reference[i].flag && got[i].distance_m == reference[i].distance_m;
      diff_cm.push_back(100.0 * std::abs(got[i].distance_m - reference[i].distance_m));
      evals += got[i].evaluations;
    }
    double mean = 0;
    for (double d : diff_cm) mean += d;
    const double n = static_cast<double>(all.size());
    std::printf("%-30s %9.2f%% %9.2f%% %9.1f %9.1f %9.3f %7.1f\n", v.name, 100.0 * identical / n,
                100.0 * same_flag / n, percentile(diff_cm, 0.99), percentile(diff_cm, 1.0),
                mean / n, evals / n);
  }
  double evals = 0;
  for (const auto& r : reference) evals += r.evaluations;
  std::printf("%-30s %9.2f%% %9.2f%% %9.1f %9.1f %9.3f %7.1f\n", "exhaustive fp32 (reference)",
              100.0, 100.0, 0.0, 0.0, 0.0, evals / static_cast<double>(all.size()));
}

}  // namespace

int main(int argc, char** argv) {
  std::string data_dir, model_path = std::string(PROXBASE_SOURCE_DIR) + "/models/default.pxbm";
  int bearings = 2;
  for (int i = 1; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--data")) data_dir = argv[i + 1];
    else if (!std::strcmp(argv[i], "--model")) model_path = argv[i + 1];
    else if (!std::strcmp(argv[i], "--bearings")) bearings = std::atoi(argv[i + 1]);
    else {
      std::fprintf(stderr, "usage: %s [--data DIR] [--model FILE] [--bearings N]\n", argv[0]);
      return 2;
    }
  }
  try {
    const pr::ModelData model = pr::load_model_file(model_path);
    auto engine = std::make_unique<pr::DefaultEngine>();
    std::string error;
    if (!engine->load(model, &error)) {
      std::fprintf(stderr, "%s\n", error.c_str());
      return 1;
    }
    if (!pr::precision_supported(pr::EnginePrecision::kInt8)) {
      std::printf("note: this CPU has no AVX512-VNNI; int8 rows run fp32\n");
    }
    const pl::SocNavDataset data = pl::load_socnav1(pl::resolve_socnav1_dir(data_dir));
    std::printf("model %s (score mode %s, SG window %d order %d)\n", model_path.c_str(),
                model.score_mode == pr::ScoreMode::kArgmax ? "argmax" : "expectation",
                model.sg_window, model.sg_order);
    score_figures(model, *engine, data);
    comfort_figures(*engine, scenes(data, bearings, 1));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "proxemics_accuracy: %s\n", e.what());
    return 1;
  }
  return 0;
}

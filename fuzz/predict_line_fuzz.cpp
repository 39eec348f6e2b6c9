// libFuzzer harness: one `proxbase predict` JSONL line (learn/predict_line.hpp
// predict_jsonl_line: SocNav1 parse, features, engine, comfort distance along the ray) with the
// committed model.
// Oracles: it never throws; its output is one valid JSON object (valid UTF-8, whatever the
// input) that is either the result or {"line", "error"}, as `ok` says.
#pragma GCC diagnostic ignored "-Wpsabi"  // engine.hpp vector helpers
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "fuzz_check.hpp"
#include "proxbase/learn/predict_line.hpp"
#include "proxbase/proxemics/model_file.hpp"

namespace pr = proxbase::proxemics;

namespace {

pr::DefaultEngine* engine = nullptr;
pr::ComfortPredictor* predictor = nullptr;

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  const std::string path = PROXBASE_SOURCE_DIR "/models/default.pxbm";
  try {
    const pr::ModelData model = pr::load_model_file(path);
    engine = new pr::DefaultEngine();
    predictor = new pr::ComfortPredictor();
    std::string error;
    if (!engine->load(model, &error) || !predictor->configure(pr::ComfortConfig{}, &error)) {
      std::fprintf(stderr, "predict_line_fuzz: %s\n", error.c_str());
      std::abort();
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "predict_line_fuzz: %s\n", e.what());
    std::abort();
  }
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string line(reinterpret_cast<const char*>(data), size);
  const proxbase::learn::PredictLineResult r =
      proxbase::learn::predict_jsonl_line(line, 7, "<stdin>", *engine, *predictor);
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(r.json);  // throws on invalid UTF-8 too
  } catch (const nlohmann::json::exception& e) {
    FUZZ_CHECK(false, e.what());
  }
  FUZZ_CHECK(j.is_object() && j.value("line", 0) == 7, r.json.c_str());
  FUZZ_CHECK(r.ok == !j.contains("error"), r.json.c_str());
  if (!r.ok) FUZZ_CHECK(!r.error.empty() && j["error"] == r.error, r.json.c_str());
  if (r.ok)
    FUZZ_CHECK(j.contains("comfort_distance_m") && j["features"].size() == 14, r.json.c_str());
  return 0;
}

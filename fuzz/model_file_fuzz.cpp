// libFuzzer harness: the model file parser (parse_model_bytes, what load_model_file() runs on
// the file's bytes), then the engine's load() and one prediction, at fp32 and int8.
// Mutated bytes almost never keep the CRC right, which would leave everything behind the CRC
// check to the seeds alone; so each input is parsed twice, as given and with its last 4 bytes
// replaced by the CRC of the rest.
// Oracles: an accepted file serialises back to exactly its bytes, and a loaded engine's ok
// prediction is a score in 0..100.
#pragma GCC diagnostic ignored "-Wpsabi"  // engine.hpp vector helpers
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "fuzz_check.hpp"
#include "proxbase/proxemics/engine.hpp"
#include "proxbase/proxemics/model_file.hpp"

namespace pr = proxbase::proxemics;

namespace {

void check_model_bytes(std::span<const std::uint8_t> bytes) {
  pr::ModelData model;
  try {
    model = pr::parse_model_bytes(bytes);
  } catch (const pr::ModelFileError& e) {
    FUZZ_CHECK(e.what()[0] != '\0', "refused without a reason");
    return;
  }
  const std::vector<std::uint8_t> again = pr::serialize_model(model);
  FUZZ_CHECK(
      again.size() == bytes.size() && std::memcmp(again.data(), bytes.data(), bytes.size()) == 0,
      "an accepted model file does not serialise back to its bytes");

  auto engine = std::make_unique<pr::DefaultEngine>();
  std::string error;
  if (!engine->load(model, &error)) {
    FUZZ_CHECK(!error.empty(), "engine refused a model without a reason");
    return;
  }
  // A plausible scene's features: 1.2 m in front of the person, walls 1-3 m away.
  const pr::FeatureVector features = {1.2f, 0.0f, 1.0f, 0.0f, -1.0f, 2.0f, 1.5f,
                                      3.0f, 1.0f, 2.5f, 1.0f, 2.0f,  1.5f, 24.0f};
  for (const auto precision : {pr::EnginePrecision::kFp32, pr::EnginePrecision::kInt8}) {
    const pr::Prediction p = engine->predict(features, precision);
    if (p.ok) FUZZ_CHECK(p.score >= 0.0f && p.score <= 100.0f, "score outside 0..100");
    std::array<float, pr::kScoreClasses> distribution{};
    const pr::Prediction d = engine->predict(features, precision, &distribution);
    if (d.ok) FUZZ_CHECK(d.score >= 0.0f && d.score <= 100.0f, "score outside 0..100");
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  check_model_bytes({data, size});
  if (size >= 8) {
    std::vector<std::uint8_t> fixed(data, data + size);
    const std::uint32_t crc = pr::crc32(fixed.data(), size - 4);
    std::memcpy(fixed.data() + size - 4, &crc, 4);
    check_model_bytes(fixed);
  }
  return 0;
}

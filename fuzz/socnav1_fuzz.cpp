// libFuzzer harness: the SocNav1 line parser (learn/socnav1.hpp parse_socnav_line: one scene per
// JSON line) and what every loaded item goes through: mirror(), to_scene(), item_features().
// Oracles: the only exception is SocNavError naming the file and line; mirroring twice gives
// back the positions; features of an accepted scene are finite.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>

#include "fuzz_check.hpp"
#include "proxbase/learn/socnav1.hpp"

namespace pl = proxbase::learn;

namespace {

void check_features(const pl::SocNavItem& item) {
  try {
    const proxbase::proxemics::FeatureVector f = pl::item_features(item);
    for (const float v : f) FUZZ_CHECK(std::isfinite(v), "a feature is not finite");
  } catch (const pl::SocNavError& e) {
    FUZZ_CHECK(std::string(e.what()).rfind("fuzz.json:1: ", 0) == 0, e.what());
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string line(reinterpret_cast<const char*>(data), size);
  pl::SocNavItem item;
  try {
    item = pl::parse_socnav_line(line, "fuzz.json", 1);
  } catch (const pl::SocNavError& e) {
    FUZZ_CHECK(std::string(e.what()).rfind("fuzz.json:1: ", 0) == 0, e.what());
    return 0;
  }
  FUZZ_CHECK(item.score >= 0 && item.score <= 100, "score outside 0..100");
  (void)pl::is_single_person(item);
  const pl::SocNavItem mirrored = pl::mirror(item);
  const pl::SocNavItem back = pl::mirror(mirrored);
  FUZZ_CHECK(back.humans.size() == item.humans.size() && back.room_cm.size() == item.room_cm.size(),
             "mirroring changed the scene's size");
  for (std::size_t i = 0; i < item.humans.size(); ++i) {
    FUZZ_CHECK(back.humans[i].x_cm == item.humans[i].x_cm || std::isnan(item.humans[i].x_cm),
               "mirroring twice moved a person");
  }
  check_features(item);
  check_features(mirrored);
  return 0;
}

// `proxbase predict`'s per-line work (predict_line.hpp).
#pragma GCC diagnostic ignored "-Wpsabi"  // engine.hpp vector helpers
#include "proxbase/learn/predict_line.hpp"
#include "proxbase/common/angles.hpp"

#include <cmath>
#include <exception>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "proxbase/learn/socnav1.hpp"

namespace proxbase::learn {
namespace {

using nlohmann::json;

// dump() throws type_error 316 on invalid UTF-8 (nlohmann's parse errors quote the bytes they
// read, so the error text of a line with invalid UTF-8 has them too): replace them instead.
std::string dump_utf8(const json& j) {
  return j.dump(-1, ' ', false, json::error_handler_t::replace);
}

std::string valid_utf8(const std::string& text) {
  return json::parse(dump_utf8(json(text))).get<std::string>();
}

json predict(const std::string& line, int line_number, const std::string& source,
             const proxemics::DefaultEngine& engine, proxemics::ComfortPredictor& predictor) {
  const SocNavItem item = parse_socnav_line(line, source, line_number);
  const proxemics::Scene scene = to_scene(item);
  proxemics::FeatureVector f{};
  const proxemics::FeatureStatus status = proxemics::compute_features(scene, f);
  if (status != proxemics::FeatureStatus::kOk) {
    throw std::runtime_error(std::string("features: ") + to_string(status));
  }
  const proxemics::Prediction p = engine.predict(f);
  const double bearing =
      std::atan2(f[static_cast<int>(proxemics::Feature::kHrSin)], f[static_cast<int>(proxemics::Feature::kHrCos)]);
  const proxemics::ComfortResult c = predictor.comfort_distance(engine, scene.person, scene.person_orientation,
                                                     scene.room, bearing);
  json out;
  out["line"] = line_number;
  out["identifier"] = item.identifier;
  out["score"] = p.ok ? json(p.score) : json(nullptr);
  json features = json::object();
  for (int i = 0; i < proxemics::kFeatureCount; ++i) features[proxemics::kFeatureNames[i]] = f[i];
  out["features"] = features;
  out["bearing_deg"] = rad_to_deg(bearing);
  out["comfort_distance_m"] = c.distance_m;
  out["comfort_flag"] = to_string(c.flag);
  out["comfort_reached_near_limit"] = c.reached_near_limit;
  return out;
}

}  // namespace

PredictLineResult predict_jsonl_line(const std::string& line, int line_number,
                                     const std::string& source, const proxemics::DefaultEngine& engine,
                                     proxemics::ComfortPredictor& predictor) {
  PredictLineResult r;
  try {
    r.json = dump_utf8(predict(line, line_number, source, engine, predictor));
    r.ok = true;
    return r;
  } catch (const std::exception& e) {
    r.error = valid_utf8(e.what());
  }
  r.json = dump_utf8(json{{"line", line_number}, {"error", r.error}});
  return r;
}

}  // namespace proxbase::learn

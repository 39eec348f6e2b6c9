#include "proxbase/daemon/model_gate.hpp"

#include <cmath>
#include <cstdio>
#include <memory>
#include <numbers>

#include "proxbase/common/angles.hpp"
#include "proxbase/daemon/daemon.hpp"
#include "proxbase/daemon/loop_body.hpp"

namespace proxbase::daemon {
namespace px = proxemics;

namespace {

// IDL bearings (CCW from the person's facing): the study's nine, and from behind.
constexpr double kProbeBearingsDeg[] = {-90, -67.5, -45, -22.5, 0, 22.5, 45, 67.5, 90, 180};
constexpr double kProbeRoomHalfSizeM = 3.0;  // a 6 m x 6 m room centred on the person

std::string text(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.2f", v);
  return b;
}

}  // namespace

std::string check_model_plausibility(const px::ModelData& model, const px::ComfortConfig& comfort,
                                     const ModelGateParams& params) {
  auto engine = std::make_unique<px::DefaultEngine>();
  std::string error;
  if (!engine->load(model, &error)) return "engine refused the model: " + error;
  px::ComfortPredictor predictor;
  if (!predictor.configure(comfort, &error)) return "comfort configuration: " + error;
  const px::WorldPose person{};  // at the origin, facing +x
  const px::RoomPolygon room = default_room_around(person, kProbeRoomHalfSizeM);
  for (const double bearing_deg : kProbeBearingsDeg) {
    const px::ComfortResult r =
        px::comfort_distance_in_world(predictor, *engine, person, room, deg_to_rad(bearing_deg));
    const std::string name = "probe 'bearing " + text(bearing_deg) + " deg': ";
    if (r.flag != px::ComfortFlag::kOk) return name + "no comfort distance (" + px::to_string(r.flag) + ")";
    if (r.reached_near_limit || r.distance_m < params.min_comfort_m) {
      return name + "comfort distance " + text(r.distance_m) + " m below the plausible minimum " +
             text(params.min_comfort_m) + " m" +
             (r.reached_near_limit ? " (comfortable all the way to the near limit)" : "");
    }
    if (r.distance_m > params.max_comfort_m) {
      return name + "comfort distance " + text(r.distance_m) + " m above the plausible maximum " +
             text(params.max_comfort_m) + " m";
    }
  }
  return "";
}

std::function<std::string(const px::ModelData&)> model_gate(const control::RobotConfig& config) {
  const px::ComfortConfig comfort = comfort_config(config);
  const ModelGateParams params{config.safety.model_min_comfort_m, config.safety.model_max_comfort_m};
  return [comfort, params](const px::ModelData& model) {
    return check_model_plausibility(model, comfort, params);
  };
}

}  // namespace proxbase::daemon

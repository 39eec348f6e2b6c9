// ModelGate: the plausibility check every model passes before it may drive the base, at start
// and at every hot swap (non-RT; the loop never sees a refused model).
//
// A model file can be well formed (valid CRC, right shape) and still be harmful: one that
// predicts "comfortable everywhere" would send the base to the distance floor of everybody.
// The gate runs the daemon's own predictor on a FIXED probe set - a person in the middle of a
// 6 m x 6 m room, approached from the study's nine bearings (-90..90 deg) and from behind
// (180 deg) - and refuses
// the model when any probe's comfort distance is not a valid crossing inside
// [min_comfort_m, max_comfort_m] (reached the near limit, never comfortable, no answer).
// The distance floor (safety.*) still bounds whatever a passed model predicts on other scenes.
#pragma once

#include <functional>
#include <string>

#include "proxbase/control/config.hpp"
#include "proxbase/proxemics/comfort_predictor.hpp"
#include "proxbase/proxemics/model_file.hpp"

namespace proxbase::daemon {

struct ModelGateParams {
  double min_comfort_m = 0.4;   // m, safety.model_min_comfort_m
  double max_comfort_m = 3.0;   // m, safety.model_max_comfort_m
};

// "" when the model passes; else which probe failed and how, e.g. "probe 'centre, bearing
// 45 deg': comfort distance 0.25 m below the plausible minimum 0.40 m (comfortable all the way
// to the near limit)". Throws nothing.
std::string check_model_plausibility(const proxemics::ModelData& model,
                                     const proxemics::ComfortConfig& comfort,
                                     const ModelGateParams& params);

// The gate exactly as a daemon with this configuration applies it (its comfort settings and
// safety.model_min/max_comfort_m), for whoever makes models for it: personalisation keeps only
// epochs that pass (personalize::FineTuneOptions::gate), so the hot swap does not refuse them.
std::function<std::string(const proxemics::ModelData&)> model_gate(const control::RobotConfig& config);

}  // namespace proxbase::daemon

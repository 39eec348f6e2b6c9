// `proxbase-sim rig`: the HIL rig kept up for outside clients, so that `proxbase session`,
// `proxbase personalize` and any DDS consumer of ComfortRadius run against it exactly as they
// would against the robot.
//
// The rig is HilRig (drive simulator on vcan, the daemon, a simulated person on DDS). The
// person is one simulated person of the population (hil_sim/person) who:
//   - is placed for every ApproachCommand seen on DDS: start_distance ahead of the base, so
//     that the base stands at the command's bearing (the simulated stand-in for the robot
//     driving to its start pose; the daemon reads the command in the same cycles and has not
//     moved measurably when the new pose reaches it);
//   - presses Stop over DDS when the simulator's TRUE pose crosses their intended distance for
//     that bearing plus their reaction delay (VirtualUser), unless the command asks the base to
//     halt at the comfort distance, which it then does by itself;
//   - answers every SessionPrompt on the tablet topic (answer 0).
// With `person_on_tablet` the simulated person only stands where they are placed and is tracked
// (PersonPose, Room): a real person presses Stop and answers on the companion's tablet.
// The daemon watches its model file (model_path): `proxbase personalize --out <that file>`
// hot-swaps the personal model into the running loop.
#pragma once

#include <atomic>
#include <cstdint>
#include <string>

#include "proxbase/hil_sim/hil_rig.hpp"

namespace proxbase::hil_sim {

struct RigServeOptions {
  RigOptions rig;                      // rig.model_path "" = out_dir/daemon_model.pxbm
  std::string base_model;              // copied to the daemon's model file at start
  int person = 0;                      // which person of the population (0-based)
  std::uint64_t population_seed = 1;   // the population draw (as `proxbase-sim study --seed`)
  std::string ready_file;              // written ("domain <D>\nmodel <path>\n") once serving
  double serve_seconds = 0;            // 0 = until *cancel
  bool person_on_tablet = false;       // no simulated Stop or answers: a person on the companion
  const std::atomic<bool>* cancel = nullptr;
};

// Runs until *cancel (or serve_seconds). Returns 0, or HilRig::start()'s code (3/4), or 5 when
// the base could not be made ready for the first client.
int serve_rig(const RigServeOptions& options);

}  // namespace proxbase::hil_sim

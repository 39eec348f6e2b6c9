// The personalisation study on the HIL rig (`proxbase-sim study`, its default mode).
// The protocol, evaluation and report are run_study()'s; this is its trial source:
//   - trials: for each set (RS validation, RS test, RS training, each ATL batch) one preference
//     session through proxbase::session::run_session() (the code of `proxbase session`): an
//     ApproachCommand over DDS to the daemon (`proxbase run`, a child process driving the
//     simulated CiA 402 drives on vcan), the person's VirtualUser pressing Stop over DDS when the
//     simulator's TRUE pose crosses their intended distance (+ reaction delay), the StopEvent
//     back, the trial recorded in the SQLite preference store, the dialogue prompt answered by
//     the simulated person, Reset after the latched user stop. Before each approach the person
//     is placed start_distance ahead of the base (HilRig::place_person_ahead): no travel back;
//   - outliers and fine-tuning: personalize::outlier_stop_ids() / personalize_person() (the code
//     of `proxbase personalize`) on the store, the FT-ATL and FT-RS training sessions each, the
//     validation session held out; a model_versions row each;
//   - the person's FT-ATL model is written where the daemon watches its model file; the study
//     waits until the daemon's ComfortRadius reports that model version (hot swap on the robot).
#pragma once

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "proxbase/hil_sim/hil_rig.hpp"
#include "proxbase/hil_sim/study.hpp"

namespace proxbase::hil_sim {

struct HilStudyOptions {
  RigOptions rig;                      // rig.model_path is set by run_hil_study
  std::filesystem::path out_dir = "study_report";  // store, models, bus log live here
  std::filesystem::path db;            // "" = out_dir/study.db (a fresh store every run)
  std::filesystem::path questions;     // dialogue question set (data/questions.json)
  double start_distance_m = 2.0;
  double speed_mps = 0.3;              // = StudyOptions::approach.speed_mps
  double min_distance_m = 0.3;
  std::chrono::milliseconds stop_timeout{60'000};
  std::chrono::milliseconds answer_timeout{10'000};
  std::chrono::milliseconds ready_timeout{30'000};   // base ready + the person's pose arrived
  std::chrono::milliseconds swap_timeout{30'000};    // model file written -> ComfortRadius
  bool progress = true;                // one line per trial
};

// A room given in the scene frame around the person (e.g. default_study_room()) in
// the person's frame of the rig (x = the facing direction, y = the person's left), so that the
// daemon sees the same room around the person wherever the rig places them.
std::vector<WorldPoint> room_in_person_frame(const proxemics::Scene& scene);

// Starts the rig, runs the study, stops the rig. Returns 0, or the rig's exit code (3/4) when it
// did not start, or 5 when the run failed (message on stderr); `result` is filled on 0.
int run_hil_study(const proxemics::ModelData& general,
                  const std::vector<proxemics::FeatureVector>& training_domain,
                  const StudyOptions& options, HilStudyOptions hil,
                  StudyResult& result);

}  // namespace proxbase::hil_sim

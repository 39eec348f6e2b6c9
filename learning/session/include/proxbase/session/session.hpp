// A preference session against the running daemon over DDS (docs/design.md §6): the
// logic behind `proxbase session`. Per trial:
//   1. the sampler's bearing -> ApproachCommand (HALT_ON_USER_STOP, trial id, sequence number);
//   2. wait for the StopEvent echoing that sequence. USER_STOP is the person's preference;
//      COMFORT_DISTANCE / MIN_DISTANCE / SAFETY_FLOOR are the base's own halts
//      (personalize::StopSource::kComfortHalt; MIN_DISTANCE and SAFETY_FLOOR are censored
//      trials, "wants it closer than where it halted", and the session goes on), a
//      CANCELLED one is kOperator, no event within stop_timeout is kTimeout (a CANCEL is then
//      sent so the base does not keep going), anything else (watchdogs, faults) kAborted and the
//      session ends: a fault needs an operator, not an automatic Reset;
//   3. record the trial with the full scenario and what happened at the press (committed before
//      the next step): the daemon's trigger distance and speed, the link latency from the Stop's
//      own stamp (the companion stamps the tablet's tap) to the trigger, the press distance =
//      trigger distance + speed x latency, the Stop's sender, and a press before the base had
//      travelled kEarlyPressWindowS censored as "wants more room than this" (labels.hpp);
//   4. publish a SessionPrompt from the question set, wait for the SessionAnswer (or the timeout)
//      and store the answer text ("" = none) on the recorded trial;
//   5. after a USER_STOP publish Reset: the user's stop is latched and would block the next
//      approach.
// Cancellation (`cancel` set, e.g. from a SIGINT handler) is checked every poll (~10 ms): an
// approach in flight is cancelled and recorded as kAborted, the session ends "interrupted".
// Bearings: samplers and the store use the scene convention (scenario.hpp); the IDL bearing is
// its negation (the scene frame is mirrored, see daemon/loop_body.hpp).
// Not for the RT thread (allocates, blocks, does I/O).
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "proxbase/comms/participant.hpp"
#include "proxbase/comms/types.hpp"
#include "proxbase/personalize/preference_store.hpp"
#include "proxbase/personalize/questions.hpp"
#include "proxbase/personalize/samplers.hpp"
#include "proxbase/personalize/scenario.hpp"

namespace proxbase::session {

struct SessionOptions {
  std::string person;               // external id (store) and ApproachCommand.person_id
  int trials = 10;
  double start_distance_m = 2.0;    // m, where each approach starts without a room
  // The room the approaches run in (scene frame, the person's pose): when set, each trial starts
  // as far out as the room allows along its bearing, up to max_start_distance_m
  // (personalize::start_distance_in_room), so a person who wants much room can show it.
  std::optional<proxemics::Scene> room;
  double max_start_distance_m = personalize::kMaxStartDistanceM;
  double speed_mps = 0.33;          // m/s, the study's approach speed
  double min_distance_m = 0.3;      // m, safety floor: the base halts here (MIN_DISTANCE)
  // The slow last stretch (ApproachCommand.slow_zone/slow_speed; docs/personalization.md):
  // from this far beyond the running model's comfort distance, at most this speed. 0 = none.
  double slow_zone_m = 0.6;
  double slow_speed_mps = 0.15;
  std::chrono::milliseconds connect_timeout{10'000};  // wait for the daemon's readers
  std::chrono::milliseconds stop_timeout{60'000};     // approach -> StopEvent
  std::chrono::milliseconds answer_timeout{20'000};   // prompt -> SessionAnswer
  std::chrono::milliseconds release_timeout{5'000};   // Reset -> BaseState with the stop released
  std::string source = "session";   // Reset.source
  std::uint64_t seed = 1;           // dialogue order
  const std::atomic<bool>* cancel = nullptr;  // optional; true = stop as soon as possible
  // Optional hooks for a scripted rig (the HIL study): before_approach(index, bearing) runs
  // before each ApproachCommand (place the person, wait for the base; false ends the session
  // "interrupted"); approach_sent(index) right after it is written (arm a virtual user).
  // A Stop whose source is this is not the person's preference: the companion's fail-safe link
  // sends it when the tablet goes quiet mid-approach; the trial is recorded as aborted.
  std::string link_loss_source = "link-lost";
  // When set, only a Stop with this source is the person's: a user Stop from any other source
  // (the companion names an unpaired browser's Stop "browser", another tablet's "tablet-other")
  // is someone else's, recorded as the operator's, never learnt; it stays latched and the
  // session ends "stopped_by_someone_else". Empty: every user Stop is the person's (the CLI).
  std::string person_stop_source;
  // Virtual condition: the robot shown on the tablet halts with this deceleration after the
  // press, as the base would (limits.decel).
  double virtual_decel_mps2 = 0.5;
  std::function<bool(int index, double bearing_rad, double start_m)> before_approach;
  std::function<void(int index)> approach_sent;
  // The household object the robot fetches for trial `index` (the study's activity), told
  // before the approach: the object whose question follows the stop (the dialogue's next item).
  std::function<void(int index, const personalize::DialogueItem& object)> object_fetched;
};

// One finished trial, as reported to the progress callback.
struct SessionTrialReport {
  int index = 0;                    // 0-based
  int planned = 0;
  double bearing_rad = 0;           // scene convention, as stored
  personalize::StopSource source = personalize::StopSource::kTimeout;
  std::optional<double> stop_distance_m;
  double start_distance_m = 0;      // where this approach started
  std::optional<double> press_distance_m;  // TrialRecord's (person stops)
  std::optional<double> press_speed_mps;
  personalize::Censoring censoring = personalize::Censoring::kNone;
  std::uint8_t stop_reason = 0;     // StopEvent.reason (0 on timeout)
  std::optional<double> predicted_comfort_m;  // the robot's model along this bearing, m
  std::optional<std::uint32_t> model_version; // ... and its version
  std::int64_t trial_row = 0;       // id in the trials table
  std::string object;               // the prompt's object
  std::string answer;               // "" = no answer / timed out
  bool answered = false;
  bool reset_sent = false;
  bool released = true;             // after reset_sent: the base reported the stop released
  std::string scenario_json = "{}";  // as recorded
  // Timing (s): the whole trial step (hook, approach, record, dialogue, Reset); the approach
  // (ApproachCommand written -> StopEvent.stamp, the base at rest: the robot's travel time).
  double trial_s = 0;
  double travel_s = 0;
};

struct SessionResult {
  std::int64_t session_id = 0;
  std::string end_reason;           // "completed", "interrupted", "base_fault"
  std::vector<SessionTrialReport> trials;
  int person_stops = 0;
};

using SessionProgress = std::function<void(const SessionTrialReport&)>;

// Runs the session on `participant`'s domain. Throws std::runtime_error when the daemon's
// approach reader does not match within connect_timeout (nothing is stored then) or on store
// errors. The session row is ended ("completed"/"interrupted"/"base_fault") before returning.
SessionResult run_session(comms::Participant& participant, personalize::PreferenceStore& store,
                          personalize::BearingSampler& sampler, const std::vector<personalize::DialogueItem>& questions,
                          const SessionOptions& options, const SessionProgress& progress = {});

// StopEvent reason -> what the store records (see the list above).
personalize::StopSource stop_source_for_reason(std::uint8_t reason) noexcept;

// The person's side of a virtual-condition session (the tablet): the base stays still and the
// approach is played on the screen. Called from the session's thread.
class VirtualPerson {
 public:
  virtual ~VirtualPerson() = default;
  // A new approach from start_m at bearing (scene convention, rad).
  virtual void approach_started(int index, double bearing_rad, double start_m) = 0;
  // The virtual robot is distance_m from the person (every kVirtualTick).
  virtual void robot_at(double distance_m) = 0;
  // True once per press of Stop since the approach started.
  virtual bool take_stop() = 0;
  // Asks the object's question; the answer index (0 or 1), or empty when the session is
  // cancelled meanwhile. No time limit.
  virtual std::optional<int> ask(const personalize::DialogueItem& item, int index) = 0;
};
inline constexpr std::chrono::milliseconds kVirtualTick{50};

// The same protocol as run_session with the virtual robot: sampler, dialogue, the store (every
// trial with Condition::kVirtual, its scene on the ray at the stop, features), the same trial
// report. `room` is the scene (person, room) the approaches are played in.
SessionResult run_virtual_session(personalize::PreferenceStore& store,
                                  personalize::BearingSampler& sampler,
                                  const std::vector<personalize::DialogueItem>& questions,
                                  const SessionOptions& options, const proxemics::Scene& room,
                                  VirtualPerson& person, const SessionProgress& progress = {});

// The scene of a StopEvent (world/REP-103 -> scene frame), JSON as in scenario.hpp.
proxemics::Scene scene_from_stop_event(const comms::msg::StopEvent& event) noexcept;

}  // namespace proxbase::session

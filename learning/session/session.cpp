#include "proxbase/session/session.hpp"

#include <sqlite3.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <thread>

#include "proxbase/comms/endpoint.hpp"
#include "proxbase/personalize/personalize.hpp"
#include "proxbase/personalize/reaction_time.hpp"
#include "proxbase/personalize/scenario.hpp"
#include "proxbase/proxemics/world_frame.hpp"

namespace proxbase::session {

using namespace personalize;
namespace {

namespace msg = comms::msg;
using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;

constexpr auto kPoll = 10ms;

bool cancelled(const SessionOptions& o) {
  return o.cancel != nullptr && o.cancel->load(std::memory_order_relaxed);
}

// The store commits the trial before the dialogue; the answer arrives later and is set on the
// committed row (PreferenceStore has no per-column update, the handle is its escape hatch).
void store_answer(PreferenceStore& store, std::int64_t trial_row, const std::string& answer) {
  sqlite3_stmt* stmt = nullptr;
  if (sqlite3_prepare_v2(store.handle(), "UPDATE trials SET answer = ?1 WHERE id = ?2", -1, &stmt,
                         nullptr) != SQLITE_OK) {
    throw StoreError(std::string("store answer: ") + sqlite3_errmsg(store.handle()));
  }
  sqlite3_bind_text(stmt, 1, answer.c_str(), -1, SQLITE_TRANSIENT);
  sqlite3_bind_int64(stmt, 2, trial_row);
  const int rc = sqlite3_step(stmt);
  sqlite3_finalize(stmt);
  if (rc != SQLITE_DONE) {
    throw StoreError(std::string("store answer: ") + sqlite3_errmsg(store.handle()));
  }
}

class SessionLink {
 public:
  SessionLink(comms::Participant& p, const SessionOptions& o)
      : options_(o), secure_(p.secure()), commands_(p), resets_(p), prompts_(p), events_(p),
        answers_(p), states_(p) {}

  void connect() {
    if (!commands_.wait_for_readers(1, options_.connect_timeout)) {
      throw std::runtime_error(
          "session: no daemon on this DDS domain (nobody reads rt/proxemics/approach_command)");
    }
    // Other readers of the commands (a logger, a UI, the HIL rig's person) are discovered on
    // their own schedule, and the command topic is volatile: one written before a reader matched
    // never reaches it. Wait until the count of matched readers has settled.
    wait_readers_settled();
    // The event reader must be matched before the first approach or its StopEvent may be missed.
    const auto deadline = Clock::now() + options_.connect_timeout;
    while (events_.matched_writers() < 1 && Clock::now() < deadline) std::this_thread::sleep_for(kPoll);
    if (events_.matched_writers() < 1) {
      throw std::runtime_error("session: the daemon publishes no rt/proxemics/stop_event");
    }
    // StopEvent is transient-local: a new reader is handed the daemon's earlier events, whose
    // approach_sequence numbers an earlier session (or process) used too. Drop that history and
    // number this session's commands from the wall clock (ms), so no old event can match.
    msg::StopEvent old{};
    while (events_.take(old)) {
    }
    command_sequence_ = static_cast<std::uint32_t>(wall_clock_ns() / 1'000'000);
    prompt_sequence_ = command_sequence_;  // the same for answers to earlier prompts
  }

  void wait_readers_settled() {
    // With DDS Security every remote participant first completes its own authentication
    // handshake (measured ~130 ms each on the host, seconds in a loaded UML guest), so readers
    // match one by one: a longer quiet time before the count is taken as settled.
    const auto kSettle = std::chrono::milliseconds(secure_ ? 2500 : 500);
    const auto deadline = Clock::now() + options_.connect_timeout;
    auto count = commands_.matched_readers();
    auto since = Clock::now();
    while (Clock::now() - since < kSettle && Clock::now() < deadline) {
      std::this_thread::sleep_for(kPoll);
      const auto now_count = commands_.matched_readers();
      if (now_count != count) count = now_count, since = Clock::now();
    }
  }

  std::uint32_t approach(double idl_bearing, std::uint32_t trial_id, msg::HaltPolicy policy,
                         double start_m) {
    msg::ApproachCommand c{};
    c.stamp = comms::now_stamp();
    comms::set_string(c.person_id, options_.person);
    c.bearing = static_cast<float>(idl_bearing);
    c.start_distance = static_cast<float>(start_m);
    c.speed_limit = static_cast<float>(options_.speed_mps);
    c.min_distance = static_cast<float>(options_.min_distance_m);
    c.slow_zone = static_cast<float>(options_.slow_zone_m);
    c.slow_speed = static_cast<float>(options_.slow_speed_mps);
    c.halt_policy = static_cast<std::uint8_t>(policy);
    c.trial_id = trial_id;
    c.sequence_number = ++command_sequence_;
    if (!commands_.write(c)) throw std::runtime_error("session: ApproachCommand not written");
    return command_sequence_;
  }

  // The StopEvent of `sequence`; nullopt on timeout or cancellation (cancel_seen tells which).
  std::optional<msg::StopEvent> wait_event(std::uint32_t sequence, std::chrono::milliseconds timeout,
                                           bool honour_cancel, bool* cancel_seen) {
    const auto deadline = Clock::now() + timeout;
    msg::StopEvent e{};
    while (Clock::now() < deadline) {
      while (events_.take(e)) {
        if (e.approach_sequence == sequence) return e;
      }
      if (honour_cancel && cancelled(options_)) {
        if (cancel_seen != nullptr) *cancel_seen = true;
        return std::nullopt;
      }
      events_.wait(kPoll);
    }
    return std::nullopt;
  }

  std::uint32_t prompt(const DialogueItem& item, std::uint32_t trial_id) {
    msg::SessionPrompt p{};
    p.stamp = comms::now_stamp();
    comms::set_string(p.person_id, options_.person);
    p.trial_id = trial_id;
    p.prompt_id = ++prompt_sequence_;
    comms::set_string(p.object, item.object);
    comms::set_string(p.question, item.question);
    for (std::size_t i = 0; i < 2; ++i) {
      comms::set_string(p.answers[i], item.answers[i]);
      comms::set_string(p.replies[i], item.replies[i]);
    }
    p.timeout = static_cast<float>(
        std::chrono::duration<double>(options_.answer_timeout).count());
    if (!prompts_.write(p)) throw std::runtime_error("session: SessionPrompt not written");
    return prompt_sequence_;
  }

  // Answer index 0/1, -1 for an explicit NO_ANSWER, nullopt on timeout / cancellation.
  std::optional<int> wait_answer(std::uint32_t prompt_id) {
    const auto deadline = Clock::now() + options_.answer_timeout;
    msg::SessionAnswer a{};
    while (Clock::now() < deadline && !cancelled(options_)) {
      while (answers_.take(a)) {
        if (a.prompt_id == prompt_id) return a.answer_index;
      }
      answers_.wait(kPoll);
    }
    return std::nullopt;
  }

  void reset() {
    msg::BaseState old{};
    while (states_.take(old)) {
    }  // states from before this Reset (see wait_released)
    msg::Reset r{};
    r.stamp = comms::now_stamp();
    comms::set_string(r.source, options_.source);
    r.sequence_number = ++reset_sequence_;
    if (!resets_.write(r)) throw std::runtime_error("session: Reset not written");
  }

  // A person who presses Stop just after the base halted by itself (at the comfort or minimum
  // distance) latches a stop after the trial has ended; the next approach would be refused.
  // Release it before the next approach. False when a Reset does not release it.
  bool release_stale_stop(std::chrono::milliseconds timeout) {
    if (states_.matched_writers() < 1) return true;
    msg::BaseState s{};
    bool latched = false, seen = false;
    while (states_.take(s)) latched = s.stop_latched, seen = true;
    if (!seen || !latched) return true;
    reset();
    return wait_released(timeout);
  }

  // After a Reset the daemon releases the latched stop a cycle or two later, and DDS does not
  // order Reset and ApproachCommand (two topics): a command that overtakes the Reset is refused
  // by the still-latched base. So wait until the base reports the latch released (every state
  // taken here was published after the stop latched: reset() dropped the older ones). True at
  // once against a peer that publishes no BaseState (a scripted test daemon).
  bool wait_released(std::chrono::milliseconds timeout) {
    if (states_.matched_writers() < 1) return true;
    const auto deadline = Clock::now() + timeout;
    msg::BaseState s{};
    while (Clock::now() < deadline) {
      while (states_.take(s)) {
        if (!s.stop_latched) return true;
      }
      states_.wait(kPoll);
    }
    return false;
  }

 private:
  const SessionOptions& options_;
  bool secure_;
  comms::Writer<msg::ApproachCommand> commands_;
  comms::Writer<msg::Reset> resets_;
  comms::Writer<msg::SessionPrompt> prompts_;
  comms::Reader<msg::StopEvent> events_;
  comms::Reader<msg::SessionAnswer> answers_;
  comms::Reader<msg::BaseState> states_;
  std::uint32_t command_sequence_ = 0, prompt_sequence_ = 0, reset_sequence_ = 0;
};

// The start of trial i, the same in both conditions: the next bearing, the caller's hook, the
// report and the store row to fill. Empty when the session is cancelled or the hook declines.
struct TrialStart {
  double bearing = 0;
  Clock::time_point begin;
  SessionTrialReport report;
  TrialRecord record;
};
std::optional<TrialStart> begin_trial(int i, BearingSampler& sampler, std::vector<double>& bearings,
                                      DialoguePicker& picker, const SessionOptions& o,
                                      std::int64_t session_id) {
  if (cancelled(o)) return std::nullopt;
  if (bearings.empty()) bearings = sampler.next_batch(1);
  TrialStart s;
  s.bearing = bearings.front();
  bearings.erase(bearings.begin());
  s.begin = Clock::now();
  const double start_m =
      o.room ? start_distance_in_room(*o.room, s.bearing, o.max_start_distance_m) : o.start_distance_m;
  if (o.before_approach && !o.before_approach(i, s.bearing, start_m)) return std::nullopt;
  if (o.object_fetched) o.object_fetched(i, picker.peek());
  s.report.index = i;
  s.report.planned = o.trials;
  s.report.bearing_rad = s.bearing;
  s.record.session_id = session_id;
  s.record.trial_index = i;
  s.record.bearing_rad = s.bearing;
  s.record.start_distance_m = s.report.start_distance_m = start_m;
  s.record.speed_mps = o.speed_mps;
  return s;
}

// What the StopEvent says about the press (TrialRecord's v6 fields; see the header, step 3).
void record_press(const msg::StopEvent& e, StopSource source, const SessionOptions& o,
                  TrialRecord& t) {
  t.stop_sender = comms::get_string(e.stop_source);
  const auto reason = static_cast<msg::StopReason>(e.reason);
  if (reason == msg::StopReason::kMinDistance || reason == msg::StopReason::kSafetyFloor) {
    t.censoring = Censoring::kCloserThan;  // halted at the floor before the person pressed
    return;
  }
  if (source != StopSource::kPerson) return;
  if (!std::isfinite(e.trigger_distance) || e.trigger_distance <= 0) return;
  t.trigger_distance_m = e.trigger_distance;
  const double v = std::isfinite(e.trigger_speed) ? std::max(0.0f, e.trigger_speed) : 0.0;
  t.press_speed_mps = v;
  double press = e.trigger_distance;
  const std::int64_t tapped = comms::to_nanoseconds(e.stop_stamp);
  const std::int64_t triggered = comms::to_nanoseconds(e.trigger_stamp);
  // Both stamps are the robot's wall clock when the companion runs on it. A sender on another
  // machine (or none) gives a latency outside 0..1 s: unknown, and the press is the trigger.
  if (tapped > 0 && triggered >= tapped && triggered - tapped <= 1'000'000'000) {
    t.link_latency_s = 1e-9 * static_cast<double>(triggered - tapped);
    press += v * *t.link_latency_s;
  }
  t.press_distance_m = press;
  t.censoring = press_censoring(t.start_distance_m, press, o.speed_mps);
}

bool is_base_fault(std::uint8_t reason) {
  const auto s = stop_source_for_reason(reason);
  return s == StopSource::kAborted;
}

}  // namespace

StopSource stop_source_for_reason(std::uint8_t reason) noexcept {
  switch (static_cast<msg::StopReason>(reason)) {
    case msg::StopReason::kUserStop: return StopSource::kPerson;
    case msg::StopReason::kComfortDistance:
    case msg::StopReason::kMinDistance:
    case msg::StopReason::kSafetyFloor: return StopSource::kComfortHalt;
    case msg::StopReason::kCancelled: return StopSource::kOperator;
    default: return StopSource::kAborted;
  }
}

proxemics::Scene scene_from_stop_event(const msg::StopEvent& e) noexcept {
  const int n = static_cast<int>(std::min<std::uint32_t>(e.room_vertex_count, msg::kRoomMaxVertices));
  proxemics::Vec2 room[msg::kRoomMaxVertices];
  for (int i = 0; i < n; ++i) room[i] = {e.room[i].x, e.room[i].y};
  return proxemics::scene_from_world({e.person_pose.x, e.person_pose.y, e.person_pose.theta},
                                     {e.robot_pose.x, e.robot_pose.y, e.robot_pose.theta},
                                     proxemics::scene_room_from_world(room, n));
}

SessionResult run_session(comms::Participant& participant, PreferenceStore& store,
                          BearingSampler& sampler, const std::vector<DialogueItem>& questions,
                          const SessionOptions& o, const SessionProgress& progress) {
  if (o.trials <= 0) throw std::invalid_argument("session: --trials must be > 0");
  if (questions.empty()) throw std::invalid_argument("session: empty question set");
  SessionLink link(participant, o);
  link.connect();
  DialoguePicker picker(questions, o.seed);

  const auto person = store.ensure_person(o.person);
  const auto measured = store.latest_reaction_test(person.id);
  const double reaction_s =
      reaction_time_or_prior(measured ? std::optional<double>(measured->reaction_time_s) : std::nullopt);
  SessionResult result;
  result.session_id = store.begin_session(person.id, sampler.name(), o.trials,
                                          o.room ? scene_to_json(*o.room) : std::string("{}"));
  result.end_reason = "completed";
  std::vector<double> bearings;
  for (int i = 0; i < o.trials; ++i) {
    auto start = begin_trial(i, sampler, bearings, picker, o, result.session_id);
    if (!start) {
      result.end_reason = "interrupted";
      break;
    }
    const double bearing = start->bearing;
    const auto trial_begin = start->begin;
    SessionTrialReport& r = start->report;
    TrialRecord& t = start->record;
    const auto trial_id = static_cast<std::uint32_t>(i + 1);
    t.started_at_ns = wall_clock_ns();
    if (!link.release_stale_stop(o.release_timeout)) {
      result.end_reason = "base_fault";  // latched and a Reset does not release it
      break;
    }
    const double start_m = t.start_distance_m;
    const auto seq = link.approach(-bearing, trial_id, msg::HaltPolicy::kHaltOnUserStop, start_m);
    const std::int64_t sent_ns = wall_clock_ns();
    if (o.approach_sent) o.approach_sent(i);
    bool interrupted = false, stopped_by_other = false;
    auto event = link.wait_event(seq, o.stop_timeout, true, &interrupted);
    if (!event) {
      // Timed out or interrupted: halt the base before anything else.
      const auto cancel_seq = link.approach(-bearing, trial_id, msg::HaltPolicy::kCancel, start_m);
      event = link.wait_event(cancel_seq, 2s, false, nullptr);
      r.source = interrupted ? StopSource::kAborted : StopSource::kTimeout;
    } else {
      r.source = stop_source_for_reason(event->reason);
      if (r.source == StopSource::kPerson &&
          comms::get_string(event->stop_source) == o.link_loss_source) {
        r.source = StopSource::kAborted;  // the fail-safe link halted it, not the person
        interrupted = true;
      } else if (r.source == StopSource::kPerson && !o.person_stop_source.empty() &&
                 comms::get_string(event->stop_source) != o.person_stop_source) {
        r.source = StopSource::kOperator;  // someone else pressed Stop: not this person's wish
        stopped_by_other = true;
      }
    }
    t.stopped_at_ns = wall_clock_ns();
    t.stop_source = r.source;
    if (event) {
      r.stop_reason = event->reason;
      if (std::isfinite(event->stop_distance) && event->stop_distance > 0) {
        r.stop_distance_m = event->stop_distance;
      }
      const auto scene = scene_from_stop_event(*event);
      t.scenario_json = scene_to_json(scene);
      r.travel_s = 1e-9 * static_cast<double>(comms::to_nanoseconds(event->stamp) - sent_ns);
      std::copy(std::begin(event->features), std::end(event->features), t.features.begin());
      if (std::isfinite(event->predicted_comfort_distance) && event->predicted_comfort_distance > 0) {
        t.predicted_comfort_m = r.predicted_comfort_m = event->predicted_comfort_distance;
      }
      if (event->model_version != 0) t.model_version = r.model_version = event->model_version;
      record_press(*event, r.source, o, t);
      if (std::isfinite(event->bearing) && r.source == StopSource::kPerson) {
        t.bearing_rad = r.bearing_rad = wrap_angle(-static_cast<double>(event->bearing));
      }
    } else {
      t.scenario_json = "{}";
    }
    t.stop_distance_m = r.stop_distance_m;
    r.press_distance_m = t.press_distance_m;
    r.press_speed_mps = t.press_speed_mps;
    r.censoring = t.censoring;
    r.trial_row = store.record_trial(t);
    if (r.source == StopSource::kPerson) {
      ++result.person_stops;
      if (const auto wanted = trial_preference_m(t, reaction_s)) {
        sampler.observe({LabelledTrial{t.bearing_rad, *wanted, t.features}});
      }
    }
    if (r.source == StopSource::kPerson || r.source == StopSource::kComfortHalt) {
      const auto& item = picker.next();
      r.object = item.object;
      const auto answer = link.wait_answer(link.prompt(item, trial_id));
      if (answer && (*answer == 0 || *answer == 1)) {
        r.answered = true;
        r.answer = item.answers[static_cast<std::size_t>(*answer)];
        store_answer(store, r.trial_row, r.answer);
      }
    }
    // The person's own Stop is released for the next trial. A Stop the fail-safe link sent (the
    // tablet went away) stays latched: the base waits for a person to release it.
    if (event && event->reason == static_cast<std::uint8_t>(msg::StopReason::kUserStop) &&
        r.source != StopSource::kAborted && !stopped_by_other) {
      link.reset();
      r.reset_sent = true;
      r.released = link.wait_released(o.release_timeout);
    }
    r.scenario_json = t.scenario_json;
    r.trial_s = std::chrono::duration<double>(Clock::now() - trial_begin).count();
    result.trials.push_back(r);
    if (progress) progress(r);
    if (interrupted) {
      result.end_reason = "interrupted";
      break;
    }
    if (stopped_by_other) {
      result.end_reason = "stopped_by_someone_else";  // their Stop stays latched for a person to release
      break;
    }
    if ((event && is_base_fault(event->reason)) || !r.released) {
      result.end_reason = "base_fault";  // a stop a Reset does not release: the base is faulted
      break;
    }
  }
  store.end_session(result.session_id, result.end_reason);
  return result;
}

SessionResult run_virtual_session(PreferenceStore& store, BearingSampler& sampler,
                                  const std::vector<DialogueItem>& questions,
                                  const SessionOptions& o, const proxemics::Scene& room,
                                  VirtualPerson& person, const SessionProgress& progress) {
  if (o.trials <= 0) throw std::invalid_argument("session: --trials must be > 0");
  if (questions.empty()) throw std::invalid_argument("session: empty question set");
  DialoguePicker picker(questions, o.seed);
  const auto who = store.ensure_person(o.person);
  SessionResult result;
  result.session_id = store.begin_session(who.id, sampler.name() + "-virtual", o.trials,
                                          scene_to_json(room));
  result.end_reason = "completed";
  std::vector<double> bearings;
  for (int i = 0; i < o.trials && result.end_reason == "completed"; ++i) {
    auto start = begin_trial(i, sampler, bearings, picker, o, result.session_id);
    if (!start) {
      result.end_reason = "interrupted";
      break;
    }
    const double bearing = start->bearing;
    const auto trial_begin = start->begin;
    SessionTrialReport& r = start->report;
    TrialRecord& t = start->record;
    t.condition = Condition::kVirtual;
    t.started_at_ns = wall_clock_ns();
    person.approach_started(i, bearing, o.start_distance_m);
    if (o.approach_sent) o.approach_sent(i);
    // The virtual robot drives at speed_mps; after a press it brakes at virtual_decel_mps2, and
    // it halts by itself at min_distance_m (the base's floor), as the physical base would.
    double d = o.start_distance_m;
    double speed = o.speed_mps;
    bool pressed = false;
    const double dt = std::chrono::duration<double>(kVirtualTick).count();
    while (true) {
      if (cancelled(o)) {
        r.source = StopSource::kAborted;
        result.end_reason = "interrupted";
        break;
      }
      std::this_thread::sleep_for(kVirtualTick);
      if (!pressed && person.take_stop()) pressed = true;
      if (pressed) speed = std::max(0.0, speed - o.virtual_decel_mps2 * dt);
      d = std::max(o.min_distance_m, d - speed * dt);
      person.robot_at(d);
      if (pressed && speed <= 0.0) {
        r.source = StopSource::kPerson;
        break;
      }
      if (d <= o.min_distance_m) {
        r.source = pressed ? StopSource::kPerson : StopSource::kComfortHalt;
        break;
      }
    }
    t.stopped_at_ns = wall_clock_ns();
    t.stop_source = r.source;
    if (r.source != StopSource::kAborted) r.stop_distance_m = d;
    t.stop_distance_m = r.stop_distance_m;
    const proxemics::Scene scene = scene_on_ray(room, bearing, d);
    t.scenario_json = scene_to_json(scene);
    (void)proxemics::compute_features(scene, t.features);
    r.trial_row = store.record_trial(t);
    if (r.source == StopSource::kPerson) {
      ++result.person_stops;
      sampler.observe({LabelledTrial{t.bearing_rad, d, t.features}});
    }
    if (r.source == StopSource::kPerson || r.source == StopSource::kComfortHalt) {
      const auto& item = picker.next();
      r.object = item.object;
      const auto answer = person.ask(item, i);
      if (answer && (*answer == 0 || *answer == 1)) {
        r.answered = true;
        r.answer = item.answers[static_cast<std::size_t>(*answer)];
        store_answer(store, r.trial_row, r.answer);
      } else if (cancelled(o)) {
        result.end_reason = "interrupted";
      }
    }
    r.scenario_json = t.scenario_json;
    r.trial_s = std::chrono::duration<double>(Clock::now() - trial_begin).count();
    r.travel_s = r.trial_s;
    result.trials.push_back(r);
    if (progress) progress(r);
  }
  store.end_session(result.session_id, result.end_reason);
  return result;
}

}  // namespace proxbase::session

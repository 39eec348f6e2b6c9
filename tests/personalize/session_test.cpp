// run_session() against a real Cyclone DDS peer: a thread in the test plays the daemon (answers
// ApproachCommands with StopEvents, counts Resets) and the tablet (answers SessionPrompts).
#include "proxbase/session/session.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cstdlib>
#include <cstring>
#include <cmath>
#include <filesystem>
#include <mutex>
#include <random>
#include <set>
#include <thread>

#include "proxbase/comms/config.hpp"
#include "proxbase/comms/endpoint.hpp"
#include "proxbase/personalize/personalize.hpp"
#include "proxbase/personalize/scenario.hpp"
#include "proxbase/proxemics/model_file.hpp"
#include "test_models.hpp"

namespace pp = proxbase::personalize;
namespace pr = proxbase::proxemics;
namespace pc = proxbase::comms;
namespace msg = proxbase::comms::msg;
namespace pt = proxbase::personalize::testing;
namespace fs = std::filesystem;
using namespace std::chrono_literals;

namespace {

// ctest runs each case as its own process, two at a time: the process id, not a random draw
// (1 in 230 that two concurrent cases share a domain and read each other's samples), picks it.
std::uint32_t random_domain() { return 1 + static_cast<std::uint32_t>(::getpid()) % 230; }

constexpr double kPlantedStopM = 1.2;  // m, the person's planted preference
// The person's stop in trial `id`: the planted preference with a little stop-timing spread.
double planted_stop_m(std::uint32_t id) {
  std::mt19937 rng(id);
  return kPlantedStopM + std::normal_distribution<double>(0.0, 0.03)(rng);
}

// The daemon + tablet side. Trials in comfort_halt_trials end with COMFORT_DISTANCE, the rest
// with the person's USER_STOP at kPlantedStopM; prompts of trials in unanswered_trials get no
// answer; trials in silent_trials get no StopEvent at all (until a CANCEL); trials in
// link_lost_trials end with the USER_STOP of the companion's fail-safe link (source link-lost).
class FakeDaemon {
 public:
  struct Plan {
    std::set<std::uint32_t> comfort_halt_trials, unanswered_trials, silent_trials;
    std::set<std::uint32_t> link_lost_trials = {};
    std::set<std::uint32_t> other_stop_trials = {};  // a USER_STOP from someone else (source browser)
    std::set<std::uint32_t> floor_trials = {};  // the base halts at the safety floor (SAFETY_FLOOR)
    std::set<std::uint32_t> early_trials = {};  // the person presses just after the start
  };
  // Every USER_STOP: the tap was stamped kLatency before the trigger, at kPressSpeed; the base
  // then travels kBrakeM before it rests.
  static constexpr double kLatencyS = 0.04, kPressSpeed = 0.3, kBrakeM = 0.03;
  FakeDaemon(std::uint32_t domain, Plan plan)
      : participant_(domain, pc::insecure()), plan_(std::move(plan)), commands_(participant_), resets_(participant_),
        prompts_(participant_), events_(participant_), answers_(participant_) {
    thread_ = std::thread([this] { run(); });
  }
  ~FakeDaemon() {
    done_ = true;
    thread_.join();
  }
  int resets() const { return resets_seen_; }
  int prompts() const { return prompts_seen_; }
  int approaches() const { return approaches_seen_; }
  bool saw_cancel() const { return cancels_seen_ > 0; }
  std::atomic<bool>* cancel_on_silent = nullptr;  // set true when a silent trial starts

 private:
  void run() {
    while (!done_) {
      msg::Reset r{};
      while (resets_.take(r)) ++resets_seen_;
      msg::ApproachCommand c{};
      while (commands_.take(c)) on_command(c);
      msg::SessionPrompt p{};
      while (prompts_.take(p)) {
        ++prompts_seen_;
        if (plan_.unanswered_trials.count(p.trial_id) != 0) continue;
        answers_.write(pc::answer_to(p, 1, "tablet"));
      }
      std::this_thread::sleep_for(2ms);
    }
  }

  void on_command(const msg::ApproachCommand& c) {
    const bool cancel = c.halt_policy == static_cast<std::uint8_t>(msg::HaltPolicy::kCancel);
    if (cancel) {
      ++cancels_seen_;
      publish(c, msg::StopReason::kCancelled, c.start_distance);
      return;
    }
    ++approaches_seen_;
    EXPECT_EQ(c.halt_policy, static_cast<std::uint8_t>(msg::HaltPolicy::kHaltOnUserStop));
    if (plan_.silent_trials.count(c.trial_id) != 0) {
      if (cancel_on_silent != nullptr) *cancel_on_silent = true;
      return;
    }
    if (plan_.comfort_halt_trials.count(c.trial_id) != 0) {
      publish(c, msg::StopReason::kComfortDistance, 0.8f);
    } else if (plan_.floor_trials.count(c.trial_id) != 0) {
      publish(c, msg::StopReason::kSafetyFloor, 0.35f);
    } else if (plan_.early_trials.count(c.trial_id) != 0) {
      publish(c, msg::StopReason::kUserStop, c.start_distance - 0.1f);
    } else {
      publish(c, msg::StopReason::kUserStop, static_cast<float>(planted_stop_m(c.trial_id)));
    }
  }

  // Person at the origin facing +x (REP-103), robot at rest on the commanded ray, 6x6 m room.
  void publish(const msg::ApproachCommand& c, msg::StopReason reason, float distance) {
    msg::StopEvent e{};
    e.stamp = pc::now_stamp();
    e.trigger_stamp = e.stamp;
    std::memcpy(e.person_id, c.person_id, sizeof e.person_id);
    e.trial_id = c.trial_id;
    e.approach_sequence = c.sequence_number;
    e.reason = static_cast<std::uint8_t>(reason);
    if (reason == msg::StopReason::kUserStop)
      pc::set_string(e.stop_source, plan_.link_lost_trials.count(c.trial_id) != 0    ? "link-lost"
                                    : plan_.other_stop_trials.count(c.trial_id) != 0 ? "browser"
                                                                                      : "tablet");
    e.stop_distance = e.trigger_distance = distance;
    if (reason == msg::StopReason::kUserStop) {
      e.trigger_speed = static_cast<float>(kPressSpeed);
      e.stop_stamp = pc::to_time(pc::to_nanoseconds(e.trigger_stamp) - static_cast<std::int64_t>(kLatencyS * 1e9));
      e.trigger_distance = distance + static_cast<float>(kBrakeM);
    }
    e.bearing = e.commanded_bearing = c.bearing;
    e.predicted_comfort_distance = 0.8f;
    e.model_version = 1;
    e.person_pose = {0.0, 0.0, 0.0};
    const double b = c.bearing;
    e.robot_pose = {distance * std::cos(b), distance * std::sin(b), pp::wrap_angle(b + M_PI)};
    const double corners[4][2] = {{-3, -3}, {3, -3}, {3, 3}, {-3, 3}};
    e.room_vertex_count = 4;
    for (int i = 0; i < 4; ++i) e.room[i] = {corners[i][0], corners[i][1]};
    pr::FeatureVector f{};
    EXPECT_EQ(pr::compute_features(proxbase::session::scene_from_stop_event(e), f), pr::FeatureStatus::kOk);
    std::copy(f.begin(), f.end(), std::begin(e.features));
    events_.write(e);
  }

  pc::Participant participant_;
  Plan plan_;
  pc::Reader<msg::ApproachCommand> commands_;
  pc::Reader<msg::Reset> resets_;
  pc::Reader<msg::SessionPrompt> prompts_;
  pc::Writer<msg::StopEvent> events_;
  pc::Writer<msg::SessionAnswer> answers_;
  std::atomic<bool> done_{false};
  std::atomic<int> resets_seen_{0}, prompts_seen_{0}, approaches_seen_{0}, cancels_seen_{0};
  std::thread thread_;
};

std::vector<pp::DialogueItem> questions() {
  return pp::load_question_set(PROXBASE_SOURCE_DIR "/data/questions.json");
}

class SessionTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { pc::use_default_config_if_unset(); }
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("proxbase_session_" + std::to_string(getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  // PROXBASE_KEEP_TEST_DIR=1 keeps the store (e.g. to try `proxbase personalize --db` on it).
  void TearDown() override {
    if (std::getenv("PROXBASE_KEEP_TEST_DIR") == nullptr) fs::remove_all(dir_);
  }
  proxbase::session::SessionOptions options(int trials) const {
    proxbase::session::SessionOptions o;
    o.person = "alice";
    o.trials = trials;
    o.answer_timeout = 300ms;
    o.stop_timeout = 5s;
    return o;
  }
  std::uint32_t domain_ = random_domain();
  fs::path dir_;
};

}  // namespace

TEST_F(SessionTest, records_every_trial_with_its_stop_source_prompts_and_resets_after_user_stops) {
  FakeDaemon daemon(domain_, {.comfort_halt_trials = {2}, .unanswered_trials = {3}, .silent_trials = {}});
  pc::Participant participant(domain_, pc::insecure());
  pp::PreferenceStore store(dir_ / "prefs.sqlite");
  pp::RandomSampler sampler({}, 7);
  std::vector<int> progress;
  const auto result = proxbase::session::run_session(participant, store, sampler, questions(), options(5),
                                      [&](const proxbase::session::SessionTrialReport& r) { progress.push_back(r.index); });

  EXPECT_EQ(result.end_reason, "completed");
  EXPECT_EQ(progress, (std::vector<int>{0, 1, 2, 3, 4}));
  EXPECT_EQ(result.person_stops, 4);
  const auto trials = store.trials_for_session(result.session_id);
  ASSERT_EQ(trials.size(), 5u);
  for (const auto& t : trials) {
    const bool halt = t.trial_index == 1;  // trial id 2
    EXPECT_EQ(t.stop_source, halt ? pp::StopSource::kComfortHalt : pp::StopSource::kPerson)
        << "trial " << t.trial_index;
    ASSERT_TRUE(t.stop_distance_m);
    EXPECT_NEAR(*t.stop_distance_m, halt ? 0.8 : planted_stop_m(static_cast<std::uint32_t>(t.trial_index + 1)), 1e-5);
    // The full scenario: the stored bearing's ray from the stored person reaches the robot.
    const auto scene = pp::scene_from_json(t.scenario_json);
    EXPECT_EQ(scene.room.count, 4);
    if (!halt) {
      const auto on_ray = pp::scene_on_ray(scene, t.bearing_rad, *t.stop_distance_m);
      EXPECT_NEAR(on_ray.robot.x, scene.robot.x, 1e-4);
      EXPECT_NEAR(on_ray.robot.y, scene.robot.y, 1e-4);
    }
    EXPECT_NEAR(t.features[0], *t.stop_distance_m, 1e-3);  // hr_dist
    EXPECT_NEAR(t.predicted_comfort_m.value_or(0), 0.8, 1e-6);  // the StopEvent's prediction
    EXPECT_EQ(t.model_version.value_or(0), 1u);
    // Answered prompts are stored; trial id 3's prompt timed out.
    EXPECT_EQ(t.answer.empty(), t.trial_index == 2) << "trial " << t.trial_index;
  }
  EXPECT_EQ(daemon.prompts(), 5);
  EXPECT_EQ(daemon.approaches(), 5);
  for (const auto& r : result.trials) EXPECT_EQ(r.reset_sent, r.source == pp::StopSource::kPerson);
  // Every user stop was followed by a Reset (the last one may still be in flight).
  const auto deadline = std::chrono::steady_clock::now() + 5s;
  while (daemon.resets() < 4 && std::chrono::steady_clock::now() < deadline) std::this_thread::sleep_for(5ms);
  EXPECT_EQ(daemon.resets(), 4);
  const auto sessions = store.sessions_for_person(store.find_person("alice")->id);
  ASSERT_EQ(sessions.size(), 1u);
  EXPECT_EQ(sessions[0].end_reason, "completed");
}

TEST_F(SessionTest, a_comfort_distance_halt_is_not_a_preference_for_fine_tuning) {
  FakeDaemon daemon(domain_, {.comfort_halt_trials = {1, 2, 3, 4}, .unanswered_trials = {},
                              .silent_trials = {}});
  pc::Participant participant(domain_, pc::insecure());
  pp::PreferenceStore store(dir_ / "prefs.sqlite");
  pp::RandomSampler sampler({}, 3);
  const auto result = proxbase::session::run_session(participant, store, sampler, questions(), options(4));
  EXPECT_EQ(result.person_stops, 0);
  for (const auto& t : store.trials_for_session(result.session_id)) {
    EXPECT_EQ(t.stop_source, pp::StopSource::kComfortHalt);
  }
  EXPECT_EQ(daemon.resets(), 0);
  // Nothing the person chose: personalisation refuses instead of learning the model's own halts.
  EXPECT_THROW(pp::personalize_person(store, "alice", pt::random_hidden_model(16, 5), std::nullopt,
                                      dir_ / "alice.pxbm"),
               std::runtime_error);
}

TEST_F(SessionTest, cancellation_cancels_the_approach_in_flight_and_keeps_what_was_recorded) {
  std::atomic<bool> cancel{false};
  FakeDaemon daemon(domain_, {.comfort_halt_trials = {}, .unanswered_trials = {}, .silent_trials = {3}});
  daemon.cancel_on_silent = &cancel;
  pc::Participant participant(domain_, pc::insecure());
  pp::PreferenceStore store(dir_ / "prefs.sqlite");
  pp::RandomSampler sampler({}, 5);
  auto o = options(6);
  o.cancel = &cancel;
  const auto result = proxbase::session::run_session(participant, store, sampler, questions(), o);
  EXPECT_EQ(result.end_reason, "interrupted");
  const auto trials = store.trials_for_session(result.session_id);
  ASSERT_EQ(trials.size(), 3u);
  EXPECT_EQ(trials[0].stop_source, pp::StopSource::kPerson);
  EXPECT_EQ(trials[1].stop_source, pp::StopSource::kPerson);
  EXPECT_EQ(trials[2].stop_source, pp::StopSource::kAborted);
  EXPECT_TRUE(daemon.saw_cancel());
  EXPECT_EQ(store.sessions_for_person(store.find_person("alice")->id)[0].end_reason, "interrupted");
}

TEST_F(SessionTest, a_fail_safe_link_stop_is_no_preference_ends_the_session_and_stays_latched) {
  FakeDaemon daemon(domain_, {.comfort_halt_trials = {}, .unanswered_trials = {}, .silent_trials = {},
                              .link_lost_trials = {2}});
  pc::Participant participant(domain_, pc::insecure());
  pp::PreferenceStore store(dir_ / "prefs.sqlite");
  pp::RandomSampler sampler({}, 5);
  const auto result = proxbase::session::run_session(participant, store, sampler, questions(), options(4));
  EXPECT_EQ(result.end_reason, "interrupted");
  ASSERT_EQ(result.trials.size(), 2u);
  EXPECT_EQ(result.trials[0].source, pp::StopSource::kPerson);
  EXPECT_TRUE(result.trials[0].reset_sent) << "the person's own Stop is released for the next trial";
  EXPECT_EQ(result.trials[1].source, pp::StopSource::kAborted) << "the tablet went away: not a preference";
  EXPECT_FALSE(result.trials[1].reset_sent) << "the fail-safe stop must stay latched for a person to release";
  EXPECT_EQ(daemon.prompts(), 1) << "no question after the link-loss stop";
  std::this_thread::sleep_for(100ms);
  EXPECT_EQ(daemon.resets(), 1);
}

TEST_F(SessionTest, someone_elses_stop_mid_trial_is_no_preference_ends_the_session_and_stays_latched) {
  FakeDaemon daemon(domain_, {.comfort_halt_trials = {}, .unanswered_trials = {}, .silent_trials = {},
                              .link_lost_trials = {}, .other_stop_trials = {2}});
  pc::Participant participant(domain_, pc::insecure());
  pp::PreferenceStore store(dir_ / "prefs.sqlite");
  pp::RandomSampler sampler({}, 5);
  auto o = options(4);
  o.person_stop_source = "tablet";  // as the companion runs it
  const auto result = proxbase::session::run_session(participant, store, sampler, questions(), o);
  EXPECT_EQ(result.end_reason, "stopped_by_someone_else");
  ASSERT_EQ(result.trials.size(), 2u);
  EXPECT_EQ(result.trials[0].source, pp::StopSource::kPerson);
  EXPECT_EQ(result.trials[1].source, pp::StopSource::kOperator) << "an unpaired browser's Stop is not the person's";
  EXPECT_FALSE(result.trials[1].reset_sent) << "someone else's Stop stays latched for a person to release";
  EXPECT_EQ(result.person_stops, 1);
  EXPECT_EQ(daemon.prompts(), 1) << "no question after someone else's Stop";
  const auto person = store.find_person("alice");
  ASSERT_TRUE(person);
  const auto trials = store.trials_for_person(person->id);
  ASSERT_EQ(trials.size(), 2u);
  EXPECT_EQ(trials[1].stop_source, pp::StopSource::kOperator) << "recorded as someone else's, never learnt";
}

TEST_F(SessionTest, personalize_on_a_session_with_a_planted_preference_writes_a_loadable_model) {
  FakeDaemon daemon(domain_, {.comfort_halt_trials = {4}, .unanswered_trials = {}, .silent_trials = {}});
  pc::Participant participant(domain_, pc::insecure());
  pp::PreferenceStore store(dir_ / "prefs.sqlite");
  auto o = options(12);
  o.answer_timeout = 50ms;
  pp::RandomSampler sampler({}, 11);
  const auto session = proxbase::session::run_session(participant, store, sampler, questions(), o);
  ASSERT_EQ(session.person_stops, 11);

  const auto general = pt::random_hidden_model(16, 5);
  const auto out = dir_ / "alice.pxbm";
  const auto r = pp::personalize_person(store, "alice", general, std::nullopt, out);
  const auto stored = store.latest_model_version(store.find_person("alice")->id);
  ASSERT_TRUE(stored);
  EXPECT_EQ(stored->id, r.model_version_row);
  EXPECT_EQ(stored->file_sha256, pp::sha256_file_hex(out));
  const auto loaded = pr::load_model_file(out);
  EXPECT_EQ(loaded.model_version_id, r.model.model_version_id);
  EXPECT_GT(loaded.model_version_id, general.model_version_id);
}

TEST_F(SessionTest, a_press_is_recorded_with_its_distance_speed_latency_and_sender_and_halts_at_the_floor_are_censored_not_faults) {
  FakeDaemon daemon(domain_, {.comfort_halt_trials = {}, .unanswered_trials = {}, .silent_trials = {},
                              .floor_trials = {2, 3}, .early_trials = {4}});
  pc::Participant participant(domain_, pc::insecure());
  pp::PreferenceStore store(dir_ / "prefs.sqlite");
  pp::RandomSampler sampler({}, 7);
  auto o = options(5);
  // The 6 x 6 m room of the fake daemon, the person at its centre: starts come from the room.
  o.room = pp::rectangular_room_scene(-3, -3, 3, 3, {0, 0}, 0);
  const auto result = proxbase::session::run_session(participant, store, sampler, questions(), o);

  // Two floor halts in a row (a person who wants the robot nearer than the floor) do not end it.
  EXPECT_EQ(result.end_reason, "completed");
  const auto trials = store.trials_for_session(result.session_id);
  ASSERT_EQ(trials.size(), 5u);
  for (const auto& t : trials) {
    SCOPED_TRACE("trial " + std::to_string(t.trial_index));
    EXPECT_GT(t.start_distance_m, 2.2);  // as far as the room allows, not a constant 2 m
    EXPECT_LE(t.start_distance_m, pp::kMaxStartDistanceM);
    const int id = t.trial_index + 1;
    if (id == 2 || id == 3) {
      EXPECT_EQ(t.stop_source, pp::StopSource::kComfortHalt);
      EXPECT_EQ(t.censoring, pp::Censoring::kCloserThan);
      EXPECT_FALSE(t.press_distance_m.has_value());
      // What it says: the person wants less than the floor + speed x reaction time.
      const auto obs = pp::trial_observation(t, pp::LabelModel{});
      ASSERT_TRUE(obs.has_value());
      EXPECT_EQ(obs->censoring, pp::Censoring::kCloserThan);
      EXPECT_NEAR(obs->distance_m, 0.35 + t.speed_mps * pp::kReactionTimePriorS, 1e-6);
      continue;
    }
    EXPECT_EQ(t.stop_source, pp::StopSource::kPerson);
    EXPECT_EQ(t.stop_sender, "tablet");
    ASSERT_TRUE(t.link_latency_s && t.press_distance_m && t.trigger_distance_m && t.press_speed_mps);
    EXPECT_NEAR(*t.link_latency_s, FakeDaemon::kLatencyS, 1e-3);
    EXPECT_NEAR(*t.press_speed_mps, FakeDaemon::kPressSpeed, 1e-6);
    EXPECT_NEAR(*t.trigger_distance_m, *t.stop_distance_m + FakeDaemon::kBrakeM, 1e-5);
    EXPECT_NEAR(*t.press_distance_m, *t.trigger_distance_m + FakeDaemon::kPressSpeed * FakeDaemon::kLatencyS, 1e-4);
    EXPECT_EQ(t.censoring, id == 4 ? pp::Censoring::kFartherThan : pp::Censoring::kNone);
    // The label: the press distance + speed x reaction time, not the distance at rest.
    const auto obs = pp::trial_observation(t, pp::LabelModel{});
    ASSERT_TRUE(obs.has_value());
    EXPECT_NEAR(obs->distance_m, *t.press_distance_m + FakeDaemon::kPressSpeed * pp::kReactionTimePriorS, 1e-6);
    EXPECT_GT(obs->distance_m, *t.stop_distance_m + 0.15);
  }
  EXPECT_EQ(result.person_stops, 3);
}

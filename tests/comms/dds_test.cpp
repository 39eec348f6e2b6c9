// Real Cyclone DDS on the host loopback (config/dds/cyclonedds_loopback.xml). Each test runs on
// its own random domain so parallel ctest runs never see each other's samples.
#include <gtest/gtest.h>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstring>
#include <random>
#include <string>
#include <thread>

#include "proxbase/comms/config.hpp"
#include "proxbase/comms/endpoint.hpp"
#include "proxbase/comms/liveliness_monitor.hpp"
#include "proxbase/comms/stop_publisher.hpp"

namespace proxbase::comms {
namespace {

using namespace std::chrono_literals;

// ctest runs each case as its own process, two at a time: the process id, not a random draw
// (1 in 230 that two concurrent cases share a domain and read each other's samples), picks it.
std::uint32_t random_domain() { return 1 + static_cast<std::uint32_t>(::getpid()) % 230; }

class DdsTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { use_default_config_if_unset(); }
  std::uint32_t domain_ = random_domain();
};

template <class T>
bool take_within(Reader<T>& reader, T& out, std::chrono::nanoseconds timeout) {
  const auto end = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < end) {
    if (reader.take(out)) {
      return true;
    }
    reader.wait(50ms);
  }
  return false;
}

TEST_F(DdsTest, a_late_joining_reader_still_receives_the_latched_stop) {
  Participant publisher_side(domain_, insecure());
  StopPublisher publisher(publisher_side, {.source = "tablet"});
  ASSERT_TRUE(publisher.stop());

  Participant late_side(domain_, insecure());  // joins after the stop was written
  Reader<msg::Stop> reader(late_side);
  msg::Stop stop{};
  ASSERT_TRUE(take_within(reader, stop, 5s));
  EXPECT_EQ(get_string(stop.source), "tablet");
  EXPECT_EQ(stop.sequence_number, 1u);
  EXPECT_GT(stop.stamp.sec, 0);
}

TEST_F(DdsTest, reset_follows_stop_with_increasing_sequence_numbers) {
  Participant sub(domain_, insecure());
  Reader<msg::Stop> stops(sub);
  Reader<msg::Reset> resets(sub);
  Participant pub(domain_, insecure());
  StopPublisher publisher(pub, {.source = "operator"});
  ASSERT_TRUE(publisher.stop_writer().wait_for_readers(1, 5s));
  ASSERT_TRUE(publisher.reset_writer().wait_for_readers(1, 5s));
  publisher.stop();
  publisher.stop();
  publisher.reset();

  msg::Stop s{};
  ASSERT_TRUE(take_within(stops, s, 5s));
  EXPECT_EQ(s.sequence_number, 1u);
  ASSERT_TRUE(take_within(stops, s, 5s));
  EXPECT_EQ(s.sequence_number, 2u);
  msg::Reset r{};
  ASSERT_TRUE(take_within(resets, r, 5s));
  EXPECT_EQ(get_string(r.source), "operator");
  EXPECT_EQ(r.sequence_number, 1u);
}

TEST_F(DdsTest, liveliness_monitor_reports_lost_after_the_stop_publisher_process_is_killed) {
  Participant sub(domain_, insecure());
  LivelinessMonitor monitor;
  Reader<msg::Stop> stops(sub, qos::stop(), topic::kStop, &monitor);
  EXPECT_EQ(monitor.status().state, LivelinessMonitor::State::kNeverSeen);

  const std::string domain = std::to_string(domain_);
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    execl(PROXBASE_STOP_PUBLISHER_CHILD, PROXBASE_STOP_PUBLISHER_CHILD, domain.c_str(), "stop",
          static_cast<char*>(nullptr));
    _exit(127);
  }
  const bool alive = monitor.wait_for(LivelinessMonitor::State::kAlive, 10s);
  msg::Stop stop{};
  const bool got_stop = take_within(stops, stop, 5s);
  const auto killed_at = std::chrono::steady_clock::now();
  kill(child, SIGKILL);
  int wstatus = 0;
  waitpid(child, &wstatus, 0);
  ASSERT_TRUE(alive) << "the child's stop publisher never became alive";
  EXPECT_TRUE(got_stop);
  EXPECT_EQ(get_string(stop.source), "child");

  ASSERT_TRUE(monitor.wait_for(LivelinessMonitor::State::kLost, 10s));
  const LivelinessMonitor::Status st = monitor.status();
  EXPECT_EQ(st.alive_writers, 0);
  EXPECT_EQ(st.lost_events, 1u);
  // Printed, not asserted (timing is never a test assertion).
  std::printf("stop publisher killed -> liveliness lost after %.0f ms\n",
              std::chrono::duration<double, std::milli>(st.since - killed_at).count());
}

TEST_F(DdsTest, liveliness_monitor_reports_lost_when_the_publisher_is_destroyed) {
  Participant sub(domain_, insecure());
  LivelinessMonitor monitor;
  Reader<msg::Stop> stops(sub, qos::stop(), topic::kStop, &monitor);
  {
    Participant pub(domain_, insecure());
    StopPublisher publisher(pub, {});
    ASSERT_TRUE(monitor.wait_for(LivelinessMonitor::State::kAlive, 10s));
  }
  EXPECT_TRUE(monitor.wait_for(LivelinessMonitor::State::kLost, 10s));
}

void fill(msg::ComfortRadius& c) {
  std::memset(&c, 0, sizeof c);
  c.stamp = to_time(1'700'000'000'123'456'789);
  set_string(c.person_id, "alice");
  c.bearing = 0.5f;
  c.radius = 0.87f;
  for (int k = 0; k < msg::kProfileSize; ++k) {
    c.profile[k] = 0.4f + 0.01f * static_cast<float>(k);
  }
  c.threshold = 50.0f;
  c.model_version = 42;
  c.flags = proxbase_msgs_msg_dds__ComfortRadius_Constants_FLAG_RADIUS_VALID |
            proxbase_msgs_msg_dds__ComfortRadius_Constants_FLAG_PROFILE_VALID;
}

TEST_F(DdsTest, comfort_radius_round_trip_preserves_every_field) {
  Participant p(domain_, insecure());
  Reader<msg::ComfortRadius> reader(p);
  Writer<msg::ComfortRadius> writer(p);
  ASSERT_TRUE(writer.wait_for_readers(1, 5s));
  msg::ComfortRadius sent;
  fill(sent);
  ASSERT_TRUE(writer.write(sent));
  msg::ComfortRadius got;
  std::memset(&got, 0, sizeof got);
  ASSERT_TRUE(take_within(reader, got, 5s));
  EXPECT_EQ(to_nanoseconds(got.stamp), 1'700'000'000'123'456'789);
  EXPECT_EQ(get_string(got.person_id), "alice");
  EXPECT_FLOAT_EQ(got.bearing, 0.5f);
  EXPECT_FLOAT_EQ(got.radius, 0.87f);
  EXPECT_FLOAT_EQ(got.profile[35], 0.75f);
  EXPECT_EQ(got.model_version, 42u);
  EXPECT_EQ(got.flags, 3u);
  EXPECT_EQ(std::memcmp(&sent, &got, sizeof sent), 0);  // every byte, padding zeroed on both
}

TEST_F(DdsTest, stop_event_with_full_scenario_round_trips_and_reaches_a_late_joiner) {
  Participant p(domain_, insecure());
  Writer<msg::StopEvent> writer(p);
  msg::StopEvent e;
  std::memset(&e, 0, sizeof e);
  e.stamp = to_time(2'000'000'000);
  e.trigger_stamp = to_time(1'500'000'000);
  set_string(e.person_id, "bob");
  e.trial_id = 7;
  e.approach_sequence = 3;
  e.reason = static_cast<std::uint8_t>(msg::StopReason::kUserStop);
  set_string(e.stop_source, "virtual_user");
  e.stop_distance = 0.71f;
  e.trigger_distance = 0.8f;
  e.trigger_speed = 0.3f;
  e.bearing = -0.7f;
  e.commanded_bearing = -0.69f;
  e.predicted_comfort_distance = 0.9f;
  e.model_version = 5;
  e.person_pose = {1.0, 2.0, 0.25};
  e.robot_pose = {1.5, 2.5, -2.0};
  e.room_vertex_count = 4;
  e.room[0] = {0, 0};
  e.room[1] = {5, 0};
  e.room[2] = {5, 4};
  e.room[3] = {0, 4};
  for (int i = 0; i < msg::kFeatureCount; ++i) {
    e.features[i] = static_cast<float>(i) * 0.5f;
  }
  ASSERT_TRUE(writer.write(e));
  Reader<msg::StopEvent> late(p);  // transient-local: the event is still delivered
  msg::StopEvent got;
  std::memset(&got, 0, sizeof got);
  ASSERT_TRUE(take_within(late, got, 5s));
  EXPECT_EQ(std::memcmp(&e, &got, sizeof e), 0);
  EXPECT_EQ(get_string(got.stop_source), "virtual_user");
  EXPECT_DOUBLE_EQ(got.room[2].x, 5.0);
}

TEST_F(DdsTest, session_prompt_and_answer_round_trip) {
  Participant p(domain_, insecure());
  Reader<msg::SessionPrompt> prompts(p);
  Writer<msg::SessionPrompt> prompt_writer(p);
  Reader<msg::SessionAnswer> answers(p);
  Writer<msg::SessionAnswer> answer_writer(p);
  ASSERT_TRUE(prompt_writer.wait_for_readers(1, 5s));
  ASSERT_TRUE(answer_writer.wait_for_readers(1, 5s));
  msg::SessionPrompt q{};
  q.trial_id = 4;
  q.prompt_id = 11;
  set_string(q.object, "mug");
  set_string(q.question, "Do you prefer tea or coffee?");
  set_string(q.answers[0], "Tea");
  set_string(q.answers[1], "Coffee");
  set_string(q.replies[0], "A calm choice.");
  set_string(q.replies[1], "Strong, like my motors.");
  q.timeout = 10.0f;
  ASSERT_TRUE(prompt_writer.write(q));
  msg::SessionPrompt got_q{};
  ASSERT_TRUE(take_within(prompts, got_q, 5s));
  EXPECT_EQ(get_string(got_q.answers[1]), "Coffee");
  EXPECT_EQ(get_string(got_q.replies[1]), "Strong, like my motors.");

  msg::SessionAnswer a{};
  a.trial_id = 4;
  a.prompt_id = 11;
  a.answer_index = 1;
  set_string(a.source, "tablet");
  ASSERT_TRUE(answer_writer.write(a));
  msg::SessionAnswer got_a{};
  ASSERT_TRUE(take_within(answers, got_a, 5s));
  EXPECT_EQ(got_a.prompt_id, 11u);
  EXPECT_EQ(got_a.answer_index, 1);
}

TEST_F(DdsTest, a_volatile_approach_command_is_not_replayed_to_a_late_joiner) {
  Participant p(domain_, insecure());
  Writer<msg::ApproachCommand> writer(p);
  msg::ApproachCommand c{};
  c.sequence_number = 1;
  writer.write(c);
  Reader<msg::ApproachCommand> late(p);
  msg::ApproachCommand got{};
  EXPECT_FALSE(take_within(late, got, 500ms));
}

TEST_F(DdsTest, one_waitset_wakes_for_any_attached_reader_and_on_wake) {
  Participant p(domain_, insecure());
  Reader<msg::PersonPose> poses(p);
  Reader<msg::Room> rooms(p);
  WaitSet ws(p);
  ws.attach(poses);
  ws.attach(rooms);
  Writer<msg::Room> room_writer(p);
  ASSERT_TRUE(room_writer.wait_for_readers(1, 5s));
  msg::Room room{};
  room.vertex_count = 3;
  room_writer.write(room);
  const WaitSet::Result data = ws.wait(5s);
  EXPECT_EQ(data.readers, 1);
  EXPECT_FALSE(data.woken);
  msg::Room got{};
  EXPECT_TRUE(rooms.take(got));
  EXPECT_EQ(got.vertex_count, 3u);
  std::thread waker([&] {
    std::this_thread::sleep_for(50ms);
    ws.wake();
  });
  const WaitSet::Result woken = ws.wait(30s);
  waker.join();
  EXPECT_TRUE(woken.woken);
  EXPECT_EQ(woken.readers, 0);
}

TEST(DdsConfig, bounded_strings_are_truncated_and_terminated) {
  msg::Stop s{};
  set_string(s.source, std::string(100, 'x'));
  EXPECT_EQ(get_string(s.source).size(), sizeof s.source - 1);
}

}  // namespace
}  // namespace proxbase::comms

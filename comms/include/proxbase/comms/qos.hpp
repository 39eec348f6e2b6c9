// QoS profiles of the proxbase topics (docs/design.md §7; table in comms/README.md). A reader and a
// writer match only when the writer offers at least what the reader requests, so both sides of
// a topic take the same profile from TopicTraits<T>::qos() unless there is a reason not to.
#pragma once

#include <chrono>
#include <cstdint>

namespace proxbase::comms {

struct QosProfile {
  enum class Reliability : std::uint8_t { kBestEffort, kReliable };
  enum class Durability : std::uint8_t { kVolatile, kTransientLocal };

  Reliability reliability = Reliability::kReliable;
  Durability durability = Durability::kVolatile;
  std::int32_t history_depth = 1;  // keep-last depth, samples per instance (>= 1)
  // > 0: liveliness MANUAL_BY_TOPIC with this lease (the writer must assert it, see
  // Writer::assert_liveliness / StopPublisher). 0: AUTOMATIC (participant lease only).
  std::chrono::nanoseconds liveliness_lease{0};
  // > 0: deadline period (a writer must write each instance this often; readers get
  // REQUESTED_DEADLINE_MISSED otherwise). 0: infinite.
  std::chrono::nanoseconds deadline{0};
};

namespace qos {
using namespace std::chrono_literals;

// Dead-man lease on the stop topic by default: a stop source that vanishes is noticed within
// about this time (LIVELINESS_CHANGED), far sooner than the participant lease.
inline constexpr std::chrono::nanoseconds kDefaultStopLease = 500ms;

// rt/proxemics/stop: reliable, transient-local (a late joiner sees the latched stop), keep-last
// 16 (bursts from several sources), manual-by-topic liveliness lease, optional deadline.
inline QosProfile stop(std::chrono::nanoseconds lease = kDefaultStopLease,
                       std::chrono::nanoseconds deadline = std::chrono::nanoseconds{0}) {
  return {QosProfile::Reliability::kReliable, QosProfile::Durability::kTransientLocal, 16, lease,
          deadline};
}
// rt/proxemics/reset: reliable, transient-local, keep-last 16.
inline QosProfile reset() {
  return {QosProfile::Reliability::kReliable, QosProfile::Durability::kTransientLocal, 16, {}, {}};
}
// Sensor streams (person_pose): best-effort keep-last 1; only the newest matters and staleness
// is judged by the receiver's clock.
inline QosProfile sensor() {
  return {QosProfile::Reliability::kBestEffort, QosProfile::Durability::kVolatile, 1, {}, {}};
}
// Periodic outputs (comfort_radius, base_state): reliable keep-last 1, volatile. Reliable so
// that ROS 2's default (reliable) subscriptions match; keep-last 1 so a slow reader never
// holds the writer back.
inline QosProfile state() {
  return {QosProfile::Reliability::kReliable, QosProfile::Durability::kVolatile, 1, {}, {}};
}
// Slowly changing state a late joiner needs at once (room, session_prompt): reliable,
// transient-local, keep-last 1.
inline QosProfile latched_state() {
  return {QosProfile::Reliability::kReliable, QosProfile::Durability::kTransientLocal, 1, {}, {}};
}
// Commands (approach_command, session_answer): reliable keep-last 16, volatile (a daemon that
// starts late must not execute an old approach).
inline QosProfile command() {
  return {QosProfile::Reliability::kReliable, QosProfile::Durability::kVolatile, 16, {}, {}};
}
// Events none may lose (stop_event): reliable, transient-local, keep-last 256.
inline QosProfile event() {
  return {QosProfile::Reliability::kReliable, QosProfile::Durability::kTransientLocal, 256, {},
          {}};
}
}  // namespace qos

}  // namespace proxbase::comms

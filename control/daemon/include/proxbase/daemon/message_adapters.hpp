// The daemon's message <-> sample adapters: pure functions between the DDS types (comms/) and
// what the RT loop exchanges through its mailboxes (ports.hpp). No DDS I/O, no clock (callers
// pass the receive time and the stamps), no allocation; the comms bridge does the reading and
// writing. Each refusal returns false and leaves the previous sample as it was.
#pragma once

#include <cstdint>

#include "proxbase/comms/types.hpp"
#include "proxbase/control/rt_loop.hpp"
#include "proxbase/daemon/ports.hpp"

namespace proxbase::daemon {

// IDL mappings.
std::uint8_t to_idl_reason(control::StopReason reason) noexcept;
std::uint8_t to_idl_drive_state(std::uint8_t cia402_state) noexcept;
std::uint8_t to_idl_mode(const LoopSnapshot& s) noexcept;

// In: a Stop sample counts one more stop (its own receive time starts the release debounce); a
// Reset one more reset.
void take_stop(const comms::msg::Stop& stop, control::TimeNs received, StopSample& sample) noexcept;
void take_reset(const comms::msg::Reset& reset, StopSample& sample) noexcept;
// The person as the tracker reports them, yaw wrapped; `count` = samples taken so far.
PersonSample person_sample(const comms::msg::PersonPose& pose, control::TimeNs received,
                           std::uint32_t count) noexcept;
// False (out unchanged) for fewer than 3 or more than kRoomMaxVertices vertices.
bool room_sample(const comms::msg::Room& room, RoomSample& out) noexcept;
// False (out unchanged) for a command that is not a cancel and has no positive, finite speed
// limit or an unknown halt policy; the speed limit is capped to max_speed (m/s).
bool approach_sample(const comms::msg::ApproachCommand& cmd, double max_speed,
                     std::uint32_t sequence, ApproachSample& out) noexcept;

// Out: BaseState from the loop's snapshot (a drive state not seen in fresh feedback reads as
// unknown; never a state the loop has not seen).
comms::msg::BaseState base_state_message(const LoopSnapshot& s, bool dds_security,
                                         double loop_period_s, const control::LoopStats* stats,
                                         const comms::msg::Time& stamp) noexcept;
// StopEvent with the full scenario (room as received, else the default square of
// default_room_half_size_m around the person) and its 14 features; mono_to_real_ns converts the
// loop's monotonic stamps to the message's clock.
comms::msg::StopEvent stop_event_message(const StopRecord& record, const RoomSample& room,
                                         double default_room_half_size_m,
                                         std::int64_t mono_to_real_ns) noexcept;

}  // namespace proxbase::daemon

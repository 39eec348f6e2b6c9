// The drive-bus cycle, one implementation for every place that runs the drives: the daemon's
// loop (which also runs its shutdown), the enable walk before the loop, and `drive-demo`.
//   1. drain_bus(): every pending frame, in batches (a full batch means more may be pending), to
//      a sink — the drivers (feed_drives) or the loop's DriveLink, which also judges errors;
//   2. send_rpdos(): each drive's RPDO1 (controlword + target velocity);
//   3. send_sync(): SYNC and the master heartbeat (CanopenMaster::cycle), or a bare SYNC where
//      no master runs yet. The drives apply the RPDOs at this SYNC (transmission type 1).
// RT throughout: noexcept, no allocation (the caller owns the frame buffer).
#pragma once

#include <span>

#include "proxbase/common/clock.hpp"
#include "proxbase/firmware_if/can_bus.hpp"
#include "proxbase/firmware_if/canopen_codec.hpp"
#include "proxbase/firmware_if/canopen_master.hpp"
#include "proxbase/firmware_if/cia402_drive.hpp"

namespace proxbase::firmware_if {

inline constexpr int kMaxDrainBatches = 16;

// Calls sink(std::span<const CanFrame> frames, int receive_result) per batch received; returns
// the number of frames drained. A failed receive (negative result) is passed on once and ends
// the drain.
template <class Sink>
int drain_bus(CanBus& bus, std::span<CanFrame> buffer, Sink&& sink) noexcept {
  int total = 0;
  for (int batch = 0; batch < kMaxDrainBatches; ++batch) {
    const int n = bus.receive(buffer);
    const std::size_t count = n > 0 ? static_cast<std::size_t>(n) : 0;
    sink(std::span<const CanFrame>(buffer.data(), count), n);
    total += static_cast<int>(count);
    if (n < static_cast<int>(buffer.size())) break;
  }
  return total;
}

// Every frame to every driver (each ignores the other nodes' frames).
inline void feed_drives(std::span<const CanFrame> frames, std::span<Cia402Drive* const> drives,
                        TimeNs now) noexcept {
  for (const CanFrame& f : frames) {
    for (Cia402Drive* d : drives) d->handle_frame(f, now);
  }
}

// False when a frame could not be queued.
inline bool send_rpdos(CanBus& bus, std::span<Cia402Drive* const> drives) noexcept {
  bool ok = true;
  for (Cia402Drive* d : drives) {
    CanFrame rpdo{};
    d->make_rpdo(rpdo);
    ok = bus.send(rpdo) && ok;
  }
  return ok;
}

inline bool send_sync(CanBus& bus, CanopenMaster* master, TimeNs now) noexcept {
  return master != nullptr ? master->cycle(bus, now) : bus.send(encode_sync());
}

}  // namespace proxbase::firmware_if

// CanopenMaster: the network-level duties of the CANopen master for the RT loop: NMT commands,
// the SYNC producer (one SYNC per loop cycle) and the master's own heartbeat producer, which the
// drives consume (0x1016) and quick-stop on when it falls silent.
//
// The master's node id defaults to 0x7F (127): the highest id, clear of the drives' ids (1, 2),
// so its heartbeat is COB-ID 0x77F. Cia402DriveConfig::master_node_id must match.
#pragma once

#include <chrono>
#include <cstdint>

#include "proxbase/common/clock.hpp"
#include "proxbase/firmware_if/can_bus.hpp"
#include "proxbase/firmware_if/canopen_codec.hpp"

namespace proxbase::firmware_if {

struct CanopenMasterConfig {
  std::uint8_t node_id = 0x7F;                          // master heartbeat is 0x700 + node_id
  std::chrono::milliseconds heartbeat_period{50};      // master heartbeat producer period
  bool sync_counter = false;                            // SYNC with a 1..240 counter byte
};

class CanopenMaster {
 public:
  explicit CanopenMaster(const CanopenMasterConfig& config = {}) noexcept : config_(config) {}
  const CanopenMasterConfig& config() const noexcept { return config_; }

  // NMT command to one node (0 = all). // RT
  bool send_nmt(CanBus& bus, NmtCommand command, std::uint8_t node) noexcept;
  // One SYNC now. // RT
  bool send_sync(CanBus& bus) noexcept;
  // The master heartbeat (state operational) if a period has passed since the last one. now_ns:
  // CLOCK_MONOTONIC. // RT
  bool send_heartbeat_if_due(CanBus& bus, TimeNs now_ns) noexcept;
  // Per loop cycle, after the drives' RPDOs are sent: SYNC, then the heartbeat when due.
  // Returns false if a frame could not be queued. // RT
  bool cycle(CanBus& bus, TimeNs now_ns) noexcept;

  // Fault injection / orderly shutdown: while silenced, no heartbeat is sent (the drives'
  // consumers will time out and quick-stop). // RT
  void set_heartbeat_silenced(bool silenced) noexcept { silenced_ = silenced; }
  bool heartbeat_silenced() const noexcept { return silenced_; }
  std::uint64_t sync_count() const noexcept { return sync_count_; }
  std::uint64_t send_failures() const noexcept { return send_failures_; }

 private:
  CanopenMasterConfig config_;
  bool silenced_ = false;
  TimeNs last_heartbeat_ns_ = 0;
  bool heartbeat_sent_ = false;
  std::uint8_t sync_counter_ = 0;
  std::uint64_t sync_count_ = 0;
  std::uint64_t send_failures_ = 0;
};

}  // namespace proxbase::firmware_if

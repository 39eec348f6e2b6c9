#include "proxbase/firmware_if/canopen_master.hpp"

namespace proxbase::firmware_if {

bool CanopenMaster::send_nmt(CanBus& bus, NmtCommand command, std::uint8_t node) noexcept {
  const bool ok = bus.send(encode_nmt({command, node}));
  if (!ok) ++send_failures_;
  return ok;
}

bool CanopenMaster::send_sync(CanBus& bus) noexcept {
  SyncMessage m;
  if (config_.sync_counter) {
    sync_counter_ = static_cast<std::uint8_t>(sync_counter_ >= 240 ? 1 : sync_counter_ + 1);
    m = {true, sync_counter_};
  }
  const bool ok = bus.send(encode_sync(m));
  if (ok) {
    ++sync_count_;
  } else {
    ++send_failures_;
  }
  return ok;
}

bool CanopenMaster::send_heartbeat_if_due(CanBus& bus, TimeNs now_ns) noexcept {
  if (silenced_) return true;
  const TimeNs period_ns = static_cast<std::int64_t>(config_.heartbeat_period.count()) * 1'000'000;
  if (heartbeat_sent_ && now_ns - last_heartbeat_ns_ < period_ns) return true;
  const bool ok = bus.send(encode_heartbeat({config_.node_id, NmtState::kOperational}));
  if (!ok) {
    ++send_failures_;
    return false;
  }
  heartbeat_sent_ = true;
  last_heartbeat_ns_ = now_ns;
  return true;
}

bool CanopenMaster::cycle(CanBus& bus, TimeNs now_ns) noexcept {
  const bool sync_ok = send_sync(bus);
  const bool hb_ok = send_heartbeat_if_due(bus, now_ns);
  return sync_ok && hb_ok;
}

}  // namespace proxbase::firmware_if

#include "proxbase/firmware_if/cia402_drive.hpp"

#include <time.h>

#include <algorithm>
#include <array>
#include <cinttypes>
#include <cstdio>
#include <limits>
#include <vector>

#include "proxbase/common/clock.hpp"
#include "proxbase/firmware_if/drive_bus.hpp"
#include "proxbase/firmware_if/object_dictionary.hpp"

namespace proxbase::firmware_if {
namespace {


std::string hex(std::uint32_t v, int digits) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "0x%0*" PRIx32, digits, v);
  return buf;
}

std::string object_text(std::uint16_t index, std::uint8_t sub) {
  return hex(index, 4) + ":" + (sub < 16 ? "0" : "") + [&] {
    char b[4];
    std::snprintf(b, sizeof b, "%x", sub);
    return std::string(b);
  }() + " (" + od::object_name(index) + ")";
}

}  // namespace

const char* to_string(PdoMappingMode m) noexcept {
  return m == PdoMappingMode::kVerify ? "verify" : "write";
}

const char* to_string(StartupFailureKind k) noexcept {
  switch (k) {
    case StartupFailureKind::kNone: return "none";
    case StartupFailureKind::kBadConfiguration: return "bad configuration";
    case StartupFailureKind::kIdentityMismatch: return "identity mismatch";
    case StartupFailureKind::kSdoSendFailed: return "SDO send failed";
    case StartupFailureKind::kSdoTimeout: return "SDO timeout";
    case StartupFailureKind::kSdoAborted: return "SDO aborted";
    case StartupFailureKind::kSdoUnexpected: return "SDO unexpected answer";
    case StartupFailureKind::kPdoMappingMismatch: return "PDO mapping mismatch";
    case StartupFailureKind::kReadBackMismatch: return "read-back mismatch";
  }
  return "unknown";
}

std::string Cia402Drive::fail(StartupFailure failure, const std::string& what) {
  failure_ = failure;
  return describe(what.c_str());
}

Cia402Drive::Cia402Drive(const Cia402DriveConfig& config) noexcept : config_(config) {
  if (config_.clock == nullptr) config_.clock = &monotonic_now;
  if (!resolve_pdo_plan(config_.pdo_layout, plan_)) {
    // validate_config() names the problem and configure() refuses; until then the RT half
    // uses the default layout rather than an unresolved one.
    resolve_pdo_plan(PdoLayout::defaults(), plan_);
  }
}

std::string Cia402Drive::validate_config() const {
  if (!is_valid_node_id(config_.node_id)) return "node id must be 1..127, got " + std::to_string(config_.node_id);
  if (!is_valid_node_id(config_.master_node_id) || config_.master_node_id == config_.node_id) {
    return "master node id must be 1..127 and differ from the drive's";
  }
  if (!is_valid(config_.wheel)) return "wheel geometry needs positive gear ratio, encoder counts and radius";
  if (!(config_.profile_acceleration_mps2 > 0) || !(config_.profile_deceleration_mps2 > 0) ||
      !(config_.quick_stop_deceleration_mps2 > 0)) {
    return "profile acceleration/deceleration and quick-stop deceleration must be > 0 m/s^2";
  }
  if (!(config_.max_velocity_mps > 0)) return "max velocity must be > 0 m/s";
  if (config_.abort_connection_option < od::kAbortFault ||
      config_.abort_connection_option > od::kAbortQuickStop) {
    return "abort connection option code (0x6007) must be 1 (fault), 2 (disable voltage) or 3 "
           "(quick stop): with 0 a drive that loses its master drives on";
  }
  if (config_.drive_heartbeat_period.count() <= 0 || config_.drive_heartbeat_period.count() > 0xFFFF) {
    return "drive heartbeat period must be 1..65535 ms";
  }
  if (config_.drive_heartbeat_timeout <= config_.drive_heartbeat_period) {
    return "drive heartbeat timeout must exceed the drive's heartbeat period";
  }
  if (config_.master_heartbeat_timeout.count() <= 0 || config_.master_heartbeat_timeout.count() > 0xFFFF) {
    return "master heartbeat consumer timeout must be 1..65535 ms";
  }
  if (config_.sdo_timeout.count() <= 0 || config_.state_transition_timeout.count() <= 0 ||
      config_.startup_cycle.count() <= 0) {
    return "SDO timeout, state transition timeout and start-up cycle must be > 0";
  }
  if (config_.sdo_retries < 0 || config_.sdo_retries > 10) return "SDO retries must be 0..10";
  if (std::string e = validate_pdo_layout(config_.pdo_layout); !e.empty()) return "PDO layout: " + e;
  return {};
}

std::string Cia402Drive::describe(const char* what) const {
  return "node " + std::to_string(config_.node_id) + ": " + what;
}

// ---- RT half ------------------------------------------------------------------------------------

bool Cia402Drive::handle_frame(const CanFrame& frame, TimeNs now_ns) noexcept {
  if (frame.is_error_frame || frame.is_rtr || frame.is_extended) return false;
  const CobId cob = classify_cob_id(frame.id);
  if (cob.node_id != config_.node_id) return false;
  switch (cob.kind) {
    case CobKind::kTpdo1:
    case CobKind::kTpdo2:
    case CobKind::kTpdo3:
    case CobKind::kTpdo4: {
      const auto m = decode_feedback_tpdo(plan_, frame);
      if (!m) {
        if (m.error().code == DecodeErrorCode::kWrongCobId) return false;  // a PDO not in the layout
        break;
      }
      if (m->has_position) {
        if (!have_position_) {
          position_unwrapped_ = m->position_actual;
          have_position_ = true;
        } else {
          // Difference in 32-bit two's complement: correct across the i32 wrap.
          const auto delta = static_cast<std::int32_t>(static_cast<std::uint32_t>(m->position_actual) -
                                                       static_cast<std::uint32_t>(position_counts_));
          position_unwrapped_ += delta;
        }
        position_counts_ = m->position_actual;
      }
      if (m->has_status_velocity) {
        velocity_counts_ = m->velocity_actual;
        velocity_mps_ = counts_per_s_to_mps(config_.wheel, velocity_counts_);
        ++tpdo1_count_;
        tpdo1_rx_ns_ = now_ns;
        on_statusword(m->statusword);
      }
      return true;
    }
    case CobKind::kHeartbeat: {
      const auto m = decode_heartbeat(frame);
      if (!m) break;
      if (m->state == NmtState::kBootUp) ++boot_up_count_;
      nmt_state_ = m->state;
      heartbeat_rx_ns_ = now_ns != 0 ? now_ns : 1;
      return true;
    }
    case CobKind::kEmcy: {
      const auto m = decode_emcy(frame);
      if (!m) break;
      last_emcy_code_ = m->error_code;
      last_emcy_register_ = m->error_register;
      ++emcy_count_;
      return true;
    }
    case CobKind::kSdoTx: {
      const auto m = decode_sdo_response(frame);
      if (!m) break;
      sdo_response_ = *m;
      sdo_response_pending_ = true;
      return true;
    }
    default:
      return false;  // RPDOs / SDO requests of this node are the master's own traffic
  }
  ++malformed_frames_;
  return false;
}

void Cia402Drive::on_statusword(std::uint16_t sw) noexcept {
  statusword_ = sw;
  state_ = decode_statusword(sw);
  if (state_ == Cia402State::kOperationEnabled) {
    if (enable_requested_) reached_operation_ = true;
    return;
  }
  if (has_fault()) {
    enable_requested_ = false;  // a fault always needs reset + enable
    reached_operation_ = false;
    return;
  }
  if (reached_operation_ && enable_requested_) {
    // Left Operation Enabled without being told (heartbeat consumer, local stop...).
    dropped_out_ = true;
    enable_requested_ = false;
    reached_operation_ = false;
  }
}

void Cia402Drive::set_target_velocity(double v_mps) noexcept {
  if (!(v_mps == v_mps)) v_mps = 0.0;  // NaN
  const double lim = config_.max_velocity_mps;
  target_mps_ = v_mps > lim ? lim : (v_mps < -lim ? -lim : v_mps);
}

void Cia402Drive::request_quick_stop() noexcept {
  quick_stop_latched_ = true;
  enable_requested_ = false;
  reached_operation_ = false;
  target_mps_ = 0.0;
}

void Cia402Drive::request_enable() noexcept {
  quick_stop_latched_ = false;
  disable_requested_ = false;
  dropped_out_ = false;
  enable_requested_ = true;
  reached_operation_ = state_ == Cia402State::kOperationEnabled;
  target_mps_ = 0.0;
}

void Cia402Drive::request_disable() noexcept {
  disable_requested_ = true;
  enable_requested_ = false;
  reached_operation_ = false;
  target_mps_ = 0.0;
}

void Cia402Drive::request_fault_reset() noexcept {
  target_mps_ = 0.0;
  fault_reset_phase_ = 1;
}

std::uint16_t Cia402Drive::next_controlword() noexcept {
  using namespace controlword;
  if (fault_reset_phase_ > 0) {
    if (fault_reset_phase_ == 1) {  // bit 7 low with zero target, so the next cycle is an edge
      fault_reset_phase_ = 2;
      return kCmdDisableVoltage;
    }
    if (has_fault() && fault_reset_phase_ < 2 + kFaultResetHoldCycles) {
      ++fault_reset_phase_;
      return kCmdFaultReset;
    }
    fault_reset_phase_ = 0;
  }
  if (quick_stop_latched_) return kCmdQuickStop;
  if (enable_requested_) return next_controlword_toward(state_, Cia402State::kOperationEnabled);
  if (disable_requested_) return kCmdDisableVoltage;
  // Neither requested: hold the drive where it is, but never walk it up the state machine.
  if (state_ == Cia402State::kOperationEnabled) return kCmdEnableOperation;
  if (state_ == Cia402State::kSwitchedOn) return kCmdSwitchOn;
  if (state_ == Cia402State::kReadyToSwitchOn) return kCmdShutdown;
  return kCmdDisableVoltage;
}

void Cia402Drive::make_rpdo(CanFrame& out) noexcept {
  std::uint16_t cw = next_controlword();
  const bool moving_allowed = cw == controlword::kCmdEnableOperation &&
                              state_ == Cia402State::kOperationEnabled && enable_requested_;
  if (halt_ && cw != controlword::kCmdFaultReset) cw = static_cast<std::uint16_t>(cw | controlword::kHalt);
  last_controlword_ = cw;
  Rpdo1 r;
  r.node_id = config_.node_id;
  r.controlword = cw;
  r.target_velocity = moving_allowed ? mps_to_counts_per_s(config_.wheel, target_mps_) : 0;
  out = encode_command_rpdo(plan_, r);
}

double Cia402Drive::position_m() const noexcept {
  return static_cast<double>(position_unwrapped_) / counts_per_metre(config_.wheel);
}

std::int64_t Cia402Drive::heartbeat_age_ns(TimeNs now_ns) const noexcept {
  if (heartbeat_rx_ns_ == 0) return std::numeric_limits<std::int64_t>::max();
  return now_ns - heartbeat_rx_ns_;
}

bool Cia402Drive::heartbeat_lost(TimeNs now_ns) const noexcept {
  return heartbeat_age_ns(now_ns) > to_ns(config_.drive_heartbeat_timeout);
}

std::int64_t Cia402Drive::feedback_age_ns(TimeNs now_ns) const noexcept {
  if (tpdo1_count_ == 0) return std::numeric_limits<std::int64_t>::max();
  return now_ns - tpdo1_rx_ns_;
}

// ---- Start-up half (not RT) ---------------------------------------------------------------------

namespace {

// Reads everything pending and feeds the drive; returns when `done()` or the deadline passes.
// With `keepalive`, the master heartbeat is sent whenever due meanwhile (waits are cut to 5 ms).
template <class Done>
bool pump_until(CanBus& bus, Cia402Drive& drive, TimeNs deadline_ns, CanopenMaster* keepalive, Done done) {
  std::array<CanFrame, 64> buf;
  const auto clock = drive.config().clock;
  while (!done()) {
    const TimeNs now = clock();
    if (now >= deadline_ns) return false;
    TimeNs wait = deadline_ns - now;
    if (keepalive != nullptr) {
      keepalive->send_heartbeat_if_due(bus, now);
      wait = std::min<TimeNs>(wait, 5'000'000);
    }
    bus.wait_readable(std::chrono::nanoseconds(wait));
    Cia402Drive* const one[] = {&drive};
    drain_bus(bus, buf, [&](std::span<const CanFrame> frames, int) {
      feed_drives(frames, one, clock());
    });
  }
  return true;
}

}  // namespace

std::string Cia402Drive::sdo_transfer(CanBus& bus, const CanFrame& request, std::uint16_t index,
                                      std::uint8_t sub, SdoValue* upload_value, const std::string& what,
                                      CanopenMaster* keepalive) {
  const auto matches = [&] {
    return sdo_response_pending_ && sdo_response_.index == index && sdo_response_.subindex == sub;
  };
  const auto done = [&] {
    if (sdo_response_pending_ && !matches()) sdo_response_pending_ = false;  // stale answer
    return matches();
  };
  sdo_response_pending_ = false;
  const int attempts = 1 + std::max(0, config_.sdo_retries);
  bool answered = false;
  for (int attempt = 0; attempt < attempts && !answered; ++attempt) {
    if (attempt > 0) {
      // CiA 301: the client aborts a transfer it gave up on; then the request goes again. An
      // answer to the earlier attempt arriving now is taken (same object: the drive did it).
      bus.send(encode_sdo_abort(config_.node_id, index, sub, sdo_abort::kTimeout, /*from_server=*/false));
    }
    if (!bus.send(request)) {
      return fail({StartupFailureKind::kSdoSendFailed, index, sub},
                  "SDO " + what + ": send failed (bus " + to_string(bus.status().state) + ", errno " +
                      std::to_string(bus.status().last_errno) + ")");
    }
    const std::int64_t deadline = config_.clock() + to_ns(config_.sdo_timeout);
    answered = pump_until(bus, *this, deadline, keepalive, done);
  }
  if (!answered) {
    return fail({StartupFailureKind::kSdoTimeout, index, sub},
                "SDO " + what + ": no response within " + std::to_string(config_.sdo_timeout.count()) +
                    " ms (" + std::to_string(attempts) + (attempts == 1 ? " attempt" : " attempts") +
                    "; is the drive powered, on the bus, node id right? a slow drive needs a longer "
                    "SDO timeout)");
  }
  sdo_response_pending_ = false;
  if (sdo_response_.command == SdoCommand::kAbort) {
    return fail({StartupFailureKind::kSdoAborted, index, sub, sdo_response_.abort_code},
                "SDO " + what + ": aborted " + hex(sdo_response_.abort_code, 8) + " (" +
                    sdo_abort_description(sdo_response_.abort_code) + ")");
  }
  const SdoCommand expected = upload_value != nullptr ? SdoCommand::kUploadResponse : SdoCommand::kDownloadResponse;
  if (sdo_response_.command != expected) {
    return fail({StartupFailureKind::kSdoUnexpected, index, sub},
                "SDO " + what + ": unexpected " + to_string(sdo_response_.command));
  }
  if (upload_value != nullptr) *upload_value = sdo_response_.value;
  return {};
}

std::string Cia402Drive::sdo_write(CanBus& bus, std::uint16_t index, std::uint8_t sub, SdoValue value,
                                   CanopenMaster* keepalive) {
  const std::string what = "write " + object_text(index, sub) + " = " + hex(value.raw(), 2 * value.size());
  return sdo_transfer(bus, encode_sdo_download_request(config_.node_id, index, sub, value), index, sub,
                      nullptr, what, keepalive);
}

std::string Cia402Drive::sdo_read(CanBus& bus, std::uint16_t index, std::uint8_t sub, SdoValue& value,
                                  CanopenMaster* keepalive) {
  return sdo_transfer(bus, encode_sdo_upload_request(config_.node_id, index, sub), index, sub, &value,
                      "read " + object_text(index, sub), keepalive);
}

std::string Cia402Drive::check_identity(CanBus& bus) {
  const DriveIdentity& want = config_.expected_identity;
  found_identity_ = {0, 0, 0, 0, 0};
  struct Item {
    const char* name;
    std::uint16_t index;
    std::uint8_t sub;
    std::uint32_t expected;
    std::uint32_t* found;
  };
  const Item items[] = {
      {"device type", od::kDeviceType, 0, want.device_type, &found_identity_.device_type},
      {"vendor id", od::kIdentity, od::kIdentityVendorIdSub, want.vendor_id, &found_identity_.vendor_id},
      {"product code", od::kIdentity, od::kIdentityProductCodeSub, want.product_code, &found_identity_.product_code},
      {"revision", od::kIdentity, od::kIdentityRevisionSub, want.revision, &found_identity_.revision},
      {"serial number", od::kIdentity, od::kIdentitySerialSub, want.serial, &found_identity_.serial},
  };
  std::string found, expected;
  bool mismatch = false;
  for (const Item& it : items) {
    if (it.expected == 0) continue;  // not checked
    SdoValue v;
    if (std::string e = sdo_read(bus, it.index, it.sub, v); !e.empty()) {
      return e + " (identity check: is this the expected drive?)";
    }
    *it.found = v.raw();
    const std::string sep = found.empty() ? "" : ", ";
    found += sep + it.name + " " + hex(*it.found, 8);
    expected += sep + it.name + " " + hex(it.expected, 8);
    if (*it.found != it.expected) mismatch = true;
  }
  if (mismatch) {
    return fail({StartupFailureKind::kIdentityMismatch, od::kIdentity},
                "identity mismatch (0x1000 / 0x1018): found " + found + "; expected " + expected +
                    "; nothing was written to it");
  }
  return {};
}

std::string Cia402Drive::verify_pdo_mapping(CanBus& bus, PdoDirection d, int number, const PdoMap& want) {
  const std::uint16_t index = pdo_mapping_index(d, number);
  SdoValue count;
  if (std::string e = sdo_read(bus, index, 0, count); !e.empty()) return e;
  PdoMap found;
  found.count = static_cast<std::uint8_t>(std::min<std::uint32_t>(count.raw(), kMaxPdoEntries));
  for (std::uint8_t i = 0; i < found.count; ++i) {
    SdoValue v;
    if (std::string e = sdo_read(bus, index, static_cast<std::uint8_t>(i + 1), v); !e.empty()) return e;
    found.entries[i] = PdoEntry::from_mapping_value(v.raw());
  }
  if (found == want && count.raw() <= kMaxPdoEntries) return {};
  PdoSet as_found;
  as_found.pdo[static_cast<std::size_t>(number - 1)] = found;
  StartupFailure why{StartupFailureKind::kPdoMappingMismatch, index};
  why.direction = d;
  return fail(why, ("PDO mapping " + hex(index, 4) + " (" + od::object_name(index) + "): the drive maps " +
                   std::to_string(count.raw()) + (count.raw() == 1 ? " object (" : " objects (") +
                   describe_pdo_map(found) + "), the layout " + std::to_string(want.count) + " (" +
                   describe_pdo_map(want) + "); pdo_mapping verify needs the drive's fixed mapping in the " +
                   (d == PdoDirection::kRpdo ? "rpdo_layout" : "tpdo_layout") + ": as found, " +
                   to_string(d) + std::to_string(number) +
                   (found.count == 0 ? std::string(" maps nothing") : " is '" + format_pdo_set(as_found) + "'")));
}

std::string Cia402Drive::release(CanBus& bus, CanopenMaster& master) {
  // Consumer off first, while the heartbeat still runs: once 0x1016:1 is 0 the drive watches
  // nothing, and the master's heartbeat may end (CiA 301: an entry with time 0 is unused).
  // One attempt only: a shutdown must stay short on a lossy link (a drive that misses it keeps
  // its consumer armed and reports EMCY 0x8130, as before: nothing unsafe).
  const int retries = config_.sdo_retries;
  config_.sdo_retries = 0;
  std::string err = sdo_write(bus, od::kConsumerHeartbeatTime, 1, SdoValue::u32(0), &master);
  config_.sdo_retries = retries;
  bus.send(encode_nmt({NmtCommand::kEnterPreOperational, config_.node_id}));
  return err;
}

std::string Cia402Drive::configure(CanBus& bus) {
  failure_ = {};
  if (std::string e = validate_config(); !e.empty()) {
    return fail({StartupFailureKind::kBadConfiguration}, "bad configuration: " + e);
  }
  const std::uint8_t n = config_.node_id;
  if (std::string e = check_identity(bus); !e.empty()) return e;
  bus.send(encode_nmt({NmtCommand::kEnterPreOperational, n}));
  const WheelGeometry& g = config_.wheel;
  struct Write {
    std::uint16_t index;
    std::uint8_t sub;
    SdoValue value;
  };
  const auto u32 = SdoValue::u32;
  const std::uint32_t consumer = (static_cast<std::uint32_t>(config_.master_node_id) << 16) |
                                 static_cast<std::uint32_t>(config_.master_heartbeat_timeout.count());
  const Write writes[] = {
      {od::kModesOfOperation, 0, SdoValue::i8(od::kModeProfileVelocity)},
      {od::kProfileAcceleration, 0, u32(mps2_to_counts_per_s2(g, config_.profile_acceleration_mps2))},
      {od::kProfileDeceleration, 0, u32(mps2_to_counts_per_s2(g, config_.profile_deceleration_mps2))},
      {od::kQuickStopDeceleration, 0, u32(mps2_to_counts_per_s2(g, config_.quick_stop_deceleration_mps2))},
      {od::kQuickStopOptionCode, 0, SdoValue::i16(config_.quick_stop_option_code)},
      {od::kAbortConnectionOptionCode, 0, SdoValue::i16(config_.abort_connection_option)},
      {od::kTargetVelocity, 0, SdoValue::i32(0)},
  };
  for (const Write& w : writes) {
    if (std::string e = sdo_write(bus, w.index, w.sub, w.value); !e.empty()) return e;
  }
  // The PDOs of the layout, RPDOs then TPDOs, each by the CiA 301 mapping procedure: disable,
  // clear the mapping, map, count, synchronous transmission, enable. With kVerify the mapping
  // objects are read and compared instead (fixed mapping), the communication still written.
  const bool write_mapping = config_.pdo_mapping == PdoMappingMode::kWrite;
  for (const PdoDirection d : {PdoDirection::kRpdo, PdoDirection::kTpdo}) {
    const PdoSet& set = d == PdoDirection::kRpdo ? config_.pdo_layout.rpdo : config_.pdo_layout.tpdo;
    for (int k = 1; k <= kMaxPdos; ++k) {
      const PdoMap& m = set.pdo[static_cast<std::size_t>(k - 1)];
      if (m.count == 0) continue;
      const std::uint16_t comm = pdo_communication_index(d, k);
      const std::uint16_t map = pdo_mapping_index(d, k);
      const std::uint32_t cob = pdo_cob_id(d, k, n);
      if (std::string e = sdo_write(bus, comm, od::kPdoCobIdSub, u32(od::kPdoCobIdDisabled | cob)); !e.empty()) return e;
      if (write_mapping) {
        if (std::string e = sdo_write(bus, map, 0, SdoValue::u8(0)); !e.empty()) return e;
        for (std::uint8_t i = 0; i < m.count; ++i) {
          if (std::string e = sdo_write(bus, map, static_cast<std::uint8_t>(i + 1), u32(m.entries[i].mapping_value()));
              !e.empty()) {
            return e;
          }
        }
        if (std::string e = sdo_write(bus, map, 0, SdoValue::u8(m.count)); !e.empty()) return e;
      }
      if (std::string e = sdo_write(bus, comm, od::kPdoTransmissionTypeSub, SdoValue::u8(od::kPdoTransmissionSyncEvery));
          !e.empty()) {
        return e;
      }
      if (std::string e = sdo_write(bus, comm, od::kPdoCobIdSub, u32(cob)); !e.empty()) return e;
    }
  }
  if (!write_mapping) {
    for (const PdoDirection d : {PdoDirection::kRpdo, PdoDirection::kTpdo}) {
      const PdoSet& set = d == PdoDirection::kRpdo ? config_.pdo_layout.rpdo : config_.pdo_layout.tpdo;
      for (int k = 1; k <= kMaxPdos; ++k) {
        const PdoMap& m = set.pdo[static_cast<std::size_t>(k - 1)];
        if (m.count == 0) continue;
        if (std::string e = verify_pdo_mapping(bus, d, k, m); !e.empty()) return e;
      }
    }
  }
  // Heartbeats last: once the consumer runs, the master must already be producing.
  const Write heartbeats[] = {
      {od::kProducerHeartbeatTime, 0, SdoValue::u16(static_cast<std::uint16_t>(config_.drive_heartbeat_period.count()))},
      {od::kConsumerHeartbeatTime, 1, u32(consumer)},
  };
  for (const Write& w : heartbeats) {
    if (std::string e = sdo_write(bus, w.index, w.sub, w.value); !e.empty()) return e;
  }
  SdoValue mode;
  if (std::string e = sdo_read(bus, od::kModesOfOperation, 0, mode); !e.empty()) return e;
  SdoValue abort_option;
  if (std::string e = sdo_read(bus, od::kAbortConnectionOptionCode, 0, abort_option); !e.empty()) return e;
  if (abort_option.as_signed() != config_.abort_connection_option) {
    return fail({StartupFailureKind::kReadBackMismatch, od::kAbortConnectionOptionCode},
                "0x6007 (abort connection option code) reads back " +
                    std::to_string(abort_option.as_signed()) + " after writing " +
                    std::to_string(config_.abort_connection_option));
  }
  if (mode.as_signed() != od::kModeProfileVelocity) {
    return fail({StartupFailureKind::kReadBackMismatch, od::kModesOfOperation},
                "0x6060 (modes of operation) reads back " + std::to_string(mode.as_signed()) +
                    " after writing 3 (profile velocity)");
  }
  return {};
}

std::string Cia402Drive::enable_failure(TimeNs now, std::int64_t start, std::int64_t state_since) const {
  if (tpdo1_count_ == 0) {
    return describe(("no TPDO1 (statusword) received in " + std::to_string((now - start) / 1'000'000) +
                     " ms; NMT state " + to_string(nmt_state_) + (heartbeat_seen() ? "" : ", no heartbeat seen") +
                     " (configured? started?)").c_str());
  }
  return describe(("stuck in " + std::string(to_string(state_)) + " (statusword " + hex(statusword_, 4) + ") for " +
                   std::to_string((now - state_since) / 1'000'000) + " ms").c_str());
}

std::string Cia402Drive::enable(CanBus& bus, std::chrono::milliseconds timeout, CanopenMaster* master) {
  Cia402Drive* self[] = {this};
  return enable_all(bus, self, timeout, master);
}

std::string Cia402Drive::enable_all(CanBus& bus, std::span<Cia402Drive* const> drives,
                                    std::chrono::milliseconds timeout, CanopenMaster* master) {
  for (Cia402Drive* d : drives) {
    if (d->has_fault()) {
      return d->describe(("in " + std::string(to_string(d->state_)) + " (statusword " + hex(d->statusword_, 4) +
                          ", last EMCY " + hex(d->last_emcy_code_, 4) +
                          "): fault reset must be requested explicitly before enabling").c_str());
    }
    if (d->nmt_state_ != NmtState::kOperational) bus.send(encode_nmt({NmtCommand::kStart, d->config_.node_id}));
    d->request_enable();
  }
  const auto clock = drives.empty() ? &monotonic_now : drives[0]->config_.clock;
  const std::int64_t start = clock();
  const std::int64_t deadline = start + to_ns(timeout);
  std::vector<std::int64_t> state_since(drives.size(), start);
  std::vector<Cia402State> last_state(drives.size());
  for (std::size_t i = 0; i < drives.size(); ++i) last_state[i] = drives[i]->state_;
  std::int64_t cycle = to_ns(drives.empty() ? std::chrono::milliseconds(10) : drives[0]->config_.startup_cycle);
  std::array<CanFrame, 64> buf;
  while (true) {
    const TimeNs now = clock();
    bool all_enabled = true;
    for (std::size_t i = 0; i < drives.size(); ++i) {
      Cia402Drive& d = *drives[i];
      // Enabled also means its heartbeat was seen: the loop judges a never-seen heartbeat as lost
      // (a latched category 1 stop), so returning before the first one races the first cycle.
      if (d.state_ == Cia402State::kOperationEnabled && d.enable_requested_ && d.heartbeat_seen()) {
        continue;
      }
      all_enabled = false;
      if (d.has_fault() || d.dropped_out_ || !d.enable_requested_) {
        return d.describe(("enable failed: drive went to " + std::string(to_string(d.state_)) + " (statusword " +
                           hex(d.statusword_, 4) + ", last EMCY " + hex(d.last_emcy_code_, 4) + ")").c_str());
      }
      if (d.state_ != last_state[i]) {
        last_state[i] = d.state_;
        state_since[i] = now;
      }
      if (now >= deadline || now - state_since[i] > to_ns(d.config_.state_transition_timeout)) {
        if (d.state_ == Cia402State::kOperationEnabled && !d.heartbeat_seen()) {
          return d.describe("enable failed: Operation Enabled but no heartbeat (0x700 + node) "
                            "received; is its producer (0x1017) running?");
        }
        return d.enable_failure(now, start, state_since[i]);
      }
    }
    if (all_enabled) return {};
    send_rpdos(bus, drives);
    send_sync(bus, master, now);
    const TimeNs cycle_end = clock() + cycle;
    for (TimeNs t = clock(); t < cycle_end; t = clock()) {
      bus.wait_readable(std::chrono::nanoseconds(cycle_end - t));
      drain_bus(bus, buf, [&](std::span<const CanFrame> frames, int) {
        feed_drives(frames, drives, clock());
      });
    }
  }
}

}  // namespace proxbase::firmware_if

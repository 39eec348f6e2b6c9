#include "proxbase/hil_sim/simulated_drive.hpp"

#include <algorithm>
#include <cmath>

#include <proxbase/firmware_if/object_dictionary.hpp>

namespace proxbase::hil_sim {

namespace fw = firmware_if;
namespace od = firmware_if::od;
namespace cw_bits = firmware_if::controlword;
namespace sw_bits = firmware_if::statusword;
namespace sdo_abort = firmware_if::sdo_abort;
using State = fw::Cia402State;

namespace {

constexpr std::uint8_t kErrorRegisterGeneric = 0x01;
constexpr std::uint8_t kErrorRegisterCurrent = 0x02;
constexpr std::uint8_t kErrorRegisterCommunication = 0x10;
constexpr std::uint16_t kEmcyPdoLength = 0x8210;  // PDO not processed due to length error

// Controlword commands, decoded the way a CiA 402 slave does (device control commands table):
// shutdown / switch on / enable operation need bit 7 clear; disable voltage and quick stop do not.
bool is_disable_voltage(std::uint16_t cw) { return (cw & cw_bits::kEnableVoltage) == 0; }
bool is_quick_stop(std::uint16_t cw) { return (cw & 0x06u) == 0x02u; }
bool is_shutdown(std::uint16_t cw) { return (cw & 0x87u) == 0x06u; }
bool is_switch_on(std::uint16_t cw) { return (cw & 0x8Fu) == 0x07u; }
bool is_enable_operation(std::uint16_t cw) { return (cw & 0x8Fu) == 0x0Fu; }

std::uint16_t state_bits(State s) {
  switch (s) {
    case State::kNotReadyToSwitchOn: return 0x00;
    case State::kSwitchOnDisabled: return 0x40;
    case State::kReadyToSwitchOn: return 0x21;
    case State::kSwitchedOn: return 0x23;
    case State::kOperationEnabled: return 0x27;
    case State::kQuickStopActive: return 0x07;
    case State::kFaultReactionActive: return 0x0F;
    case State::kFault: return 0x08;
    case State::kUnknown: break;
  }
  return 0x08;
}

// Moves v toward target: `accel` while the magnitude grows, `decel` while it shrinks; a sign
// change first decelerates to zero. Rates in counts/s², non-positive = hold.
double ramp(double v, double target, double accel, double decel, double dt) {
  if (v == target) return v;
  if (v * target < 0.0) {  // must pass through zero first
    if (decel <= 0.0) return v;
    const double t_zero = std::fabs(v) / decel;
    if (t_zero >= dt) return v - std::copysign(decel * dt, v);
    v = 0.0;
    dt -= t_zero;
  }
  const bool speeding_up = std::fabs(target) > std::fabs(v);
  const double rate = speeding_up ? accel : decel;
  if (rate <= 0.0) return v;
  const double step = rate * dt;
  if (std::fabs(target - v) <= step) return target;
  return v + std::copysign(step, target - v);
}

bool is_rpdo_mapping(std::uint16_t index) {
  return index >= od::kRpdoMappingBase && index < od::kRpdoMappingBase + fw::kMaxPdos;
}
bool is_pdo_mapping(std::uint16_t index) {
  return is_rpdo_mapping(index) || (index >= od::kTpdoMappingBase && index < od::kTpdoMappingBase + fw::kMaxPdos);
}
bool is_pdo_communication(std::uint16_t index) {
  return (index >= od::kRpdoCommunicationBase && index < od::kRpdoCommunicationBase + fw::kMaxPdos) ||
         (index >= od::kTpdoCommunicationBase && index < od::kTpdoCommunicationBase + fw::kMaxPdos);
}

std::int64_t to_ns(double t_s) { return static_cast<std::int64_t>(std::llround(t_s * 1e9)); }

}  // namespace

fw::PdoLayout other_maker_pdo_layout() {
  fw::PdoLayout l;
  l.rpdo.pdo[1].count = 2;
  l.rpdo.pdo[1].entries[0] = {od::kControlword, 0, 16};
  l.rpdo.pdo[1].entries[1] = {od::kTargetVelocity, 0, 32};
  l.tpdo.pdo[0].count = 3;
  l.tpdo.pdo[0].entries[0] = {od::kStatusword, 0, 16};
  l.tpdo.pdo[0].entries[1] = {od::kModesOfOperationDisplay, 0, 8};
  l.tpdo.pdo[0].entries[2] = {od::kVelocityActualValue, 0, 32};
  l.tpdo.pdo[2].count = 1;
  l.tpdo.pdo[2].entries[0] = {od::kPositionActualValue, 0, 32};
  return l;
}

SimulatedDrive::SimulatedDrive(const DriveConfig& config) : config_(config) {
  const std::uint32_t n = config_.node_id;
  od_.set_default(od::kDeviceType, 0, config_.device_type);  // default: CiA 402 servo drive
  od_.set_default(od::kIdentity, od::kIdentityVendorIdSub, config_.vendor_id);
  od_.set_default(od::kIdentity, od::kIdentityProductCodeSub, config_.product_code);
  od_.set_default(od::kIdentity, od::kIdentityRevisionSub, config_.revision);
  od_.set_default(od::kIdentity, od::kIdentitySerialSub, config_.serial != 0 ? config_.serial : n);
  od_.set_default(od::kProducerHeartbeatTime, 0, 0);
  od_.set_default(od::kConsumerHeartbeatTime, 1, 0);
  // PDOs 1..4 each way: the configured layout's mapping, predefined COB-IDs, synchronous; the
  // PDOs it does not use disabled with an empty mapping.
  for (const fw::PdoDirection d : {fw::PdoDirection::kRpdo, fw::PdoDirection::kTpdo}) {
    const fw::PdoSet& set = d == fw::PdoDirection::kRpdo ? config_.pdo_layout.rpdo : config_.pdo_layout.tpdo;
    for (int k = 1; k <= fw::kMaxPdos; ++k) {
      const fw::PdoMap& m = set.pdo[static_cast<std::size_t>(k - 1)];
      const std::uint16_t comm = fw::pdo_communication_index(d, k);
      const std::uint16_t map = fw::pdo_mapping_index(d, k);
      const std::uint32_t cob = fw::pdo_cob_id(d, k, static_cast<std::uint8_t>(n));
      od_.set_default(comm, od::kPdoCobIdSub, m.count > 0 ? cob : (od::kPdoCobIdDisabled | cob));
      od_.set_default(comm, od::kPdoTransmissionTypeSub, od::kPdoTransmissionSyncEvery);
      for (std::uint8_t s = 1; s <= fw::kMaxPdoEntries; ++s) {
        od_.set_default(map, s, s <= m.count ? m.entries[s - 1].mapping_value() : 0u);
      }
      od_.set_default(map, 0, m.count);
      if (config_.fixed_pdo_mapping) {
        for (std::uint8_t s = 0; s <= fw::kMaxPdoEntries; ++s) od_.set_writable(map, s, false);
      }
    }
  }
  od_.set_default(od::kQuickStopOptionCode, 0, static_cast<std::uint16_t>(config_.quick_stop_option));
  od_.set_default(od::kModesOfOperation, 0, 0);
  od_.set_default(od::kProfileAcceleration, 0, config_.profile_acceleration);
  od_.set_default(od::kProfileDeceleration, 0, config_.profile_deceleration);
  od_.set_default(od::kQuickStopDeceleration, 0, config_.quick_stop_deceleration);
  od_.set_default(od::kAbortConnectionOptionCode, 0,
                  static_cast<std::uint16_t>(config_.abort_connection_option));
}

// --- NMT / lifecycle -----------------------------------------------------------------------------

void SimulatedDrive::power_on(double t_s) {
  t_ = t_s;
  powered_ = true;
  reset_application();
  od_.reset_communication();
  enter_nmt(fw::NmtState::kBootUp);
}

void SimulatedDrive::reset_application() {
  od_.reset_all();
  state_ = State::kNotReadyToSwitchOn;  // transition 0; self-test passes at once:
  state_ = State::kSwitchOnDisabled;    // transition 1
  previous_controlword_ = 0;
  fault_latched_ = false;
  v_cmd_ = 0.0;  // the motor itself (v_act_, position_) keeps its physical state
  update_process_objects();
}

void SimulatedDrive::enter_nmt(fw::NmtState s) {
  const bool was_operational = nmt_ == fw::NmtState::kOperational;
  const fw::NmtState requested = s;
  if (s == fw::NmtState::kBootUp) {
    // Initialisation ends with the boot-up message and the automatic move to Pre-operational.
    nmt_ = fw::NmtState::kBootUp;
    send(fw::encode_heartbeat({config_.node_id, fw::NmtState::kBootUp}));
    s = fw::NmtState::kPreOperational;
    hb_consumer_armed_ = false;
    hb_consumer_timed_out_ = false;
    for (bool& p : rpdo_pending_) p = false;
    pending_sdo_.clear();  // a reset drops the transfers in progress
    for (int& c : sync_count_) c = 0;
    const std::uint16_t period_ms = od_.get_u16(od::kProducerHeartbeatTime);
    next_heartbeat_t_ = t_ + period_ms * 1e-3;
  }
  // CiA 402 0x6007 events: NMT Stopped, reset node / reset communication (the boot-up path);
  // pre-operational only for a drive modelled as non-standard.
  const bool abort_event = s == fw::NmtState::kStopped || requested == fw::NmtState::kBootUp ||
                           (s == fw::NmtState::kPreOperational && config_.abort_on_pre_operational);
  const bool left_operational = was_operational && s != fw::NmtState::kOperational;
  nmt_ = s;
  if (left_operational && abort_event) abort_connection();
}

void SimulatedDrive::abort_connection() {
  const bool enabled = state_ == State::kOperationEnabled || state_ == State::kQuickStopActive;
  if (!enabled) return;
  switch (od_.get_i16(od::kAbortConnectionOptionCode)) {
    case od::kAbortFault:
      inject_fault(fw::kEmcyHeartbeatError);
      break;
    case od::kAbortDisableVoltage:
      v_cmd_ = 0.0;  // no drive function: the motor coasts down through its lag
      set_state(State::kSwitchOnDisabled);
      break;
    case od::kAbortQuickStop:
      if (state_ == State::kOperationEnabled) set_state(State::kQuickStopActive);
      break;
    default:  // 0 (or unsupported): no action - the drive keeps its last target
      break;
  }
  update_process_objects();
}

void SimulatedDrive::on_nmt(const fw::CanFrame& f) {
  const auto m = fw::decode_nmt(f);
  if (!m.ok() || (m->node_id != 0 && m->node_id != config_.node_id)) return;
  switch (m->command) {
    case fw::NmtCommand::kStart: enter_nmt(fw::NmtState::kOperational); break;
    case fw::NmtCommand::kStop: enter_nmt(fw::NmtState::kStopped); break;
    case fw::NmtCommand::kEnterPreOperational: enter_nmt(fw::NmtState::kPreOperational); break;
    case fw::NmtCommand::kResetNode:
      reset_application();
      od_.reset_communication();
      enter_nmt(fw::NmtState::kBootUp);
      break;
    case fw::NmtCommand::kResetCommunication:
      od_.reset_communication();
      enter_nmt(fw::NmtState::kBootUp);
      break;
  }
}

// --- Frame dispatch ------------------------------------------------------------------------------

void SimulatedDrive::handle_frame(const fw::CanFrame& f, double t_s) {
  if (!powered_ || f.is_error_frame || f.is_rtr || f.is_extended) return;
  advance_to(t_s);
  const fw::CobId cob = fw::classify_cob_id(f.id);
  if (cob.kind == fw::CobKind::kNmt) {
    on_nmt(f);
    return;
  }
  if (cob.kind == fw::CobKind::kHeartbeat) {
    on_heartbeat(f);  // error control runs in every NMT state
    return;
  }
  if (nmt_ == fw::NmtState::kStopped) return;
  if (cob.kind == fw::CobKind::kSync) {
    on_sync();
    return;
  }
  if (cob.kind == fw::CobKind::kSdoRx && cob.node_id == config_.node_id) {
    on_sdo(f);
    return;
  }
  for (int k = 0; k < fw::kMaxPdos; ++k) {
    const std::uint32_t rpdo_cob = od_.get_u32(static_cast<std::uint16_t>(od::kRpdoCommunicationBase + k), od::kPdoCobIdSub);
    if ((rpdo_cob & od::kPdoCobIdDisabled) == 0 && f.id == (rpdo_cob & fw::kCanStandardIdMask)) {
      on_rpdo(k, f);
      return;
    }
  }
}

void SimulatedDrive::send(const fw::CanFrame& f) {
  fw::CanFrame out = f;
  out.timestamp_ns = to_ns(t_);
  outbox_.push_back(out);
}

void SimulatedDrive::take_outbox(std::vector<fw::CanFrame>& out) {
  out.insert(out.end(), outbox_.begin(), outbox_.end());
  outbox_.clear();
}

void SimulatedDrive::send_sdo(const fw::CanFrame& f) {
  if (config_.sdo_response_delay_s <= 0.0) {
    send(f);
    return;
  }
  pending_sdo_.push_back({t_ + config_.sdo_response_delay_s, f});
}

void SimulatedDrive::release_sdo_responses() {
  std::size_t due = 0;
  while (due < pending_sdo_.size() && pending_sdo_[due].due_s <= t_ + 1e-12) ++due;
  for (std::size_t i = 0; i < due; ++i) send(pending_sdo_[i].frame);
  pending_sdo_.erase(pending_sdo_.begin(), pending_sdo_.begin() + static_cast<std::ptrdiff_t>(due));
}

void SimulatedDrive::send_emcy(std::uint16_t code) {
  last_emcy_code_ = code;
  if (nmt_ == fw::NmtState::kStopped) return;  // EMCY is not sent in Stopped
  fw::EmcyMessage m;
  m.node_id = config_.node_id;
  m.error_code = code;
  m.error_register = od_.get_u8(od::kErrorRegister);
  send(fw::encode_emcy(m));
}

// --- Heartbeat -----------------------------------------------------------------------------------

void SimulatedDrive::on_heartbeat(const fw::CanFrame& f) {
  const auto hb = fw::decode_heartbeat(f);
  if (!hb.ok()) return;
  const std::uint32_t entry = od_.get_u32(od::kConsumerHeartbeatTime, 1);
  const auto watched = static_cast<std::uint8_t>((entry >> 16) & 0x7Fu);
  const std::uint32_t timeout_ms = entry & 0xFFFFu;
  if (timeout_ms == 0 || watched == 0 || hb->node_id != watched) return;
  hb_consumer_armed_ = true;
  hb_consumer_last_t_ = t_;
  if (hb_consumer_timed_out_) {
    hb_consumer_timed_out_ = false;
    const auto reg = static_cast<std::uint8_t>(od_.get_u8(od::kErrorRegister) & ~kErrorRegisterCommunication);
    od_.set_raw(od::kErrorRegister, 0, fault_latched_ ? reg : 0);
    if (!fault_latched_) send_emcy(fw::kEmcyNoError);
  }
}

// --- PDO -----------------------------------------------------------------------------------------

void SimulatedDrive::on_sync() {
  if (nmt_ != fw::NmtState::kOperational) return;
  // Synchronous RPDO data is actuated at the SYNC; TPDO inputs are sampled at the same instant.
  for (int k = 0; k < fw::kMaxPdos; ++k) {
    if (rpdo_pending_[k]) {
      rpdo_pending_[k] = false;
      apply_rpdo(k, rpdo_pending_frame_[k]);
    }
  }
  for (int k = 0; k < fw::kMaxPdos; ++k) {
    const auto comm = static_cast<std::uint16_t>(od::kTpdoCommunicationBase + k);
    const std::uint8_t type = od_.get_u8(comm, od::kPdoTransmissionTypeSub);
    if (type == 0) {
      send_tpdo(k);
    } else if (type <= 240) {
      if (++sync_count_[k] >= type) {
        sync_count_[k] = 0;
        send_tpdo(k);
      }
    }
  }
}

void SimulatedDrive::on_rpdo(int pdo, const fw::CanFrame& f) {
  if (nmt_ != fw::NmtState::kOperational) return;
  const auto comm = static_cast<std::uint16_t>(od::kRpdoCommunicationBase + pdo);
  if (od_.get_u8(comm, od::kPdoTransmissionTypeSub) <= 240) {
    rpdo_pending_[pdo] = true;  // the latest one before the SYNC wins
    rpdo_pending_frame_[pdo] = f;
  } else {
    apply_rpdo(pdo, f);
  }
}

fw::PdoMap SimulatedDrive::mapping(std::uint16_t map_index) const {
  fw::PdoMap m;
  m.count = static_cast<std::uint8_t>(std::min<unsigned>(od_.get_u8(map_index, 0), fw::kMaxPdoEntries));
  for (std::uint8_t s = 1; s <= m.count; ++s) m.entries[s - 1] = fw::PdoEntry::from_mapping_value(od_.get_u32(map_index, s));
  return m;
}

void SimulatedDrive::apply_rpdo(int pdo, const fw::CanFrame& f) {
  const fw::PdoMap m = mapping(static_cast<std::uint16_t>(od::kRpdoMappingBase + pdo));
  const auto values = fw::decode_pdo(m, f);  // the codec's one packing
  if (!values) {
    send_emcy(kEmcyPdoLength);
    return;
  }
  for (std::uint8_t i = 0; i < m.count; ++i) {
    const fw::PdoEntry& e = m.entries[i];
    if (e.index == od::kControlword) {
      write_controlword(static_cast<std::uint16_t>(values->raw[i]));
    } else {
      od_.set_raw(e.index, e.sub, values->raw[i]);
    }
  }
}

void SimulatedDrive::send_tpdo(int pdo) {
  const auto comm = static_cast<std::uint16_t>(od::kTpdoCommunicationBase + pdo);
  const std::uint32_t cob = od_.get_u32(comm, od::kPdoCobIdSub);
  if ((cob & od::kPdoCobIdDisabled) != 0) return;
  update_process_objects();
  const fw::PdoMap m = mapping(static_cast<std::uint16_t>(od::kTpdoMappingBase + pdo));
  std::array<std::uint32_t, fw::kMaxPdoEntries> raw{};
  for (std::uint8_t i = 0; i < m.count; ++i) raw[i] = od_.get_u32(m.entries[i].index, m.entries[i].sub);
  send(fw::encode_pdo(cob, m, raw));
}

// --- SDO server ----------------------------------------------------------------------------------

void SimulatedDrive::on_sdo(const fw::CanFrame& f) {
  const std::uint8_t node = config_.node_id;
  const auto req = fw::decode_sdo_request(f);
  if (!req.ok()) {
    // Answer with the index/sub-index the client sent, as far as the frame carries them.
    const auto index = static_cast<std::uint16_t>(f.dlc >= 3 ? (f.data[1] | (f.data[2] << 8)) : 0);
    const std::uint8_t sub = f.dlc >= 4 ? f.data[3] : 0;
    send_sdo(fw::encode_sdo_abort(node, index, sub, fw::sdo_abort_code_for(req.error().code)));
    return;
  }
  const fw::SdoMessage& m = *req;
  switch (m.command) {
    case fw::SdoCommand::kUploadRequest: {
      update_process_objects();
      const SdoReadResult r = od_.read(m.index, m.subindex);
      send_sdo(r.abort_code != 0 ? fw::encode_sdo_abort(node, m.index, m.subindex, r.abort_code)
                             : fw::encode_sdo_upload_response(node, m.index, m.subindex, r.value));
      return;
    }
    case fw::SdoCommand::kDownloadRequest: {
      const std::uint32_t abort = sdo_download(m.index, m.subindex, m.value);
      send_sdo(abort != 0 ? fw::encode_sdo_abort(node, m.index, m.subindex, abort)
                      : fw::encode_sdo_download_response(node, m.index, m.subindex));
      return;
    }
    case fw::SdoCommand::kAbort:
      return;  // the client gave up; nothing is in progress for expedited transfers
    default:
      send_sdo(fw::encode_sdo_abort(node, m.index, m.subindex, sdo_abort::kBadCommandSpecifier));
      return;
  }
}

std::uint32_t SimulatedDrive::check_mapping_write(std::uint16_t index, std::uint8_t sub,
                                                  std::uint32_t raw) const {
  const bool rpdo = is_rpdo_mapping(index);
  auto entry_ok = [&](std::uint32_t e) {
    const auto obj = static_cast<std::uint16_t>(e >> 16);
    const auto obj_sub = static_cast<std::uint8_t>((e >> 8) & 0xFFu);
    const std::uint8_t size = od_.size_of(obj, obj_sub);
    if (!od_.is_mappable(obj, obj_sub) || (e & 0xFFu) != 8u * size) return false;
    // An RPDO may only carry objects the master is allowed to write.
    if (rpdo && (obj == od::kStatusword || obj == od::kPositionActualValue ||
                 obj == od::kVelocityActualValue || obj == od::kModesOfOperationDisplay)) {
      return false;
    }
    return true;
  };
  if (sub != 0) return (raw == 0 || entry_ok(raw)) ? 0 : sdo_abort::kCannotMapToPdo;
  if (raw > 8) return sdo_abort::kValueRange;
  std::uint32_t bits = 0;
  for (std::uint8_t s = 1; s <= raw; ++s) {
    const std::uint32_t e = od_.get_u32(index, s);
    if (!entry_ok(e)) return sdo_abort::kCannotMapToPdo;
    bits += e & 0xFFu;
  }
  return bits > 64 ? sdo_abort::kPdoLengthExceeded : 0;
}

std::uint32_t SimulatedDrive::sdo_download(std::uint16_t index, std::uint8_t sub, fw::SdoValue v) {
  const std::uint8_t size = od_.size_of(index, sub);
  if (size != 0 && v.size() == size) {  // range checks only once the access itself is valid
    if (index == od::kModesOfOperation && v.as_signed() != 0 &&
        v.as_signed() != od::kModeProfileVelocity) {
      return sdo_abort::kValueRange;  // only profile velocity is implemented
    }
    if (index == od::kQuickStopOptionCode && (v.as_signed() < 0 || v.as_signed() > 8)) {
      return sdo_abort::kValueRange;
    }
    if (is_pdo_mapping(index)) {
      if (const std::uint32_t a = check_mapping_write(index, sub, v.raw()); a != 0) return a;
    }
    if (is_pdo_communication(index) && sub == od::kPdoTransmissionTypeSub && v.raw() > 240 &&
        v.raw() < 254) {
      return sdo_abort::kValueRange;
    }
  }
  if (const std::uint32_t a = od_.write(index, sub, v.raw(), v.size()); a != 0) return a;
  if (index == od::kControlword) {
    write_controlword(static_cast<std::uint16_t>(v.raw()));
  } else if (index == od::kProducerHeartbeatTime) {
    next_heartbeat_t_ = t_ + od_.get_u16(od::kProducerHeartbeatTime) * 1e-3;
  } else if (index == od::kConsumerHeartbeatTime) {
    hb_consumer_armed_ = false;
    hb_consumer_timed_out_ = false;
  }
  update_process_objects();
  return 0;
}

// --- CiA 402 power state machine -----------------------------------------------------------------

void SimulatedDrive::write_controlword(std::uint16_t cw) {
  od_.set_raw(od::kControlword, 0, cw);
  evaluate_controlword();
  previous_controlword_ = cw;
  update_process_objects();
}

void SimulatedDrive::evaluate_controlword() {
  const std::uint16_t cw = od_.get_u16(od::kControlword);
  const bool reset_edge = (cw & cw_bits::kFaultReset) != 0 &&
                          (previous_controlword_ & cw_bits::kFaultReset) == 0;
  switch (state_) {
    case State::kFault:
      if (reset_edge) {  // transition 15
        fault_latched_ = false;
        od_.set_raw(od::kErrorRegister, 0, hb_consumer_timed_out_ ? kErrorRegisterCommunication | kErrorRegisterGeneric : 0);
        send_emcy(fw::kEmcyNoError);
        set_state(State::kSwitchOnDisabled);
      }
      break;
    case State::kSwitchOnDisabled:
      if (is_shutdown(cw)) set_state(State::kReadyToSwitchOn);  // 2
      break;
    case State::kReadyToSwitchOn:
      if (is_disable_voltage(cw) || is_quick_stop(cw)) set_state(State::kSwitchOnDisabled);  // 7
      else if (is_switch_on(cw)) set_state(State::kSwitchedOn);                               // 3
      else if (is_enable_operation(cw)) set_state(State::kOperationEnabled);                  // 3+4
      break;
    case State::kSwitchedOn:
      if (is_disable_voltage(cw) || is_quick_stop(cw)) set_state(State::kSwitchOnDisabled);  // 10
      else if (is_shutdown(cw)) set_state(State::kReadyToSwitchOn);                           // 6
      else if (is_enable_operation(cw)) set_state(State::kOperationEnabled);                  // 4
      break;
    case State::kOperationEnabled:
      if (is_disable_voltage(cw)) set_state(State::kSwitchOnDisabled);        // 9
      else if (is_quick_stop(cw)) set_state(State::kQuickStopActive);         // 11
      else if (is_shutdown(cw)) set_state(State::kReadyToSwitchOn);           // 8
      else if (is_switch_on(cw)) set_state(State::kSwitchedOn);               // 5
      break;
    case State::kQuickStopActive:
      if (is_disable_voltage(cw)) set_state(State::kSwitchOnDisabled);  // 12
      else if (is_enable_operation(cw) && !quick_stop_ends_disabled()) set_state(State::kOperationEnabled);  // 16
      break;
    case State::kNotReadyToSwitchOn:
    case State::kFaultReactionActive:
    case State::kUnknown:
      break;
  }
}

void SimulatedDrive::set_state(State s) {
  state_ = s;
  if (s == State::kQuickStopActive && od_.get_i16(od::kQuickStopOptionCode) == 0) {
    v_cmd_ = 0.0;  // option 0: disable the drive function at once; the motor coasts down
    state_ = State::kSwitchOnDisabled;
  }
}

bool SimulatedDrive::quick_stop_ends_disabled() const {
  return od_.get_i16(od::kQuickStopOptionCode) <= 4;
}

double SimulatedDrive::stop_deceleration() const {
  const std::int16_t option = od_.get_i16(od::kQuickStopOptionCode);
  if (option == 1 || option == 5) return od_.get_u32(od::kProfileDeceleration);
  return od_.get_u32(od::kQuickStopDeceleration);
}

void SimulatedDrive::inject_fault(std::uint16_t emcy_code) {
  if (!powered_ || fault_latched_) return;
  fault_latched_ = true;
  const bool current = (emcy_code & 0xF000u) == 0x2000u;
  od_.set_raw(od::kErrorRegister, 0,
              od_.get_u8(od::kErrorRegister) | kErrorRegisterGeneric | (current ? kErrorRegisterCurrent : 0));
  set_state(State::kFaultReactionActive);  // transition 13
  send_emcy(emcy_code);
  update_process_objects();
}

// --- Physics and timers --------------------------------------------------------------------------

void SimulatedDrive::advance_to(double t_s) {
  if (!powered_) {
    t_ = std::max(t_, t_s);
    return;
  }
  while (t_ < t_s) {
    const double dt = std::min(config_.max_substep_s, t_s - t_);
    step_physics(dt);
    t_ += dt;
    if (dt <= 0.0) break;
    // Heartbeat producer.
    const std::uint16_t period_ms = od_.get_u16(od::kProducerHeartbeatTime);
    if (period_ms > 0 && t_ + 1e-9 >= next_heartbeat_t_) {
      send(fw::encode_heartbeat({config_.node_id, nmt_}));
      next_heartbeat_t_ += period_ms * 1e-3;
      if (next_heartbeat_t_ <= t_) next_heartbeat_t_ = t_ + period_ms * 1e-3;  // no backlog burst
    }
    // Heartbeat consumer: the master fell silent -> EMCY 0x8130 and quick stop.
    const std::uint32_t entry = od_.get_u32(od::kConsumerHeartbeatTime, 1);
    const double timeout_s = (entry & 0xFFFFu) * 1e-3;
    if (hb_consumer_armed_ && !hb_consumer_timed_out_ && timeout_s > 0.0 &&
        t_ - hb_consumer_last_t_ > timeout_s) {
      hb_consumer_timed_out_ = true;
      od_.set_raw(od::kErrorRegister, 0,
                  od_.get_u8(od::kErrorRegister) | kErrorRegisterGeneric | kErrorRegisterCommunication);
      send_emcy(fw::kEmcyHeartbeatError);
      abort_connection();
    }
  }
  release_sdo_responses();
  update_process_objects();
}

void SimulatedDrive::step_physics(double dt) {
  const std::uint32_t accel = od_.get_u32(od::kProfileAcceleration);
  const std::uint32_t decel = od_.get_u32(od::kProfileDeceleration);
  switch (state_) {
    case State::kOperationEnabled: {
      const std::uint16_t cw = od_.get_u16(od::kControlword);
      const bool moving = od_.get_i8(od::kModesOfOperation) == od::kModeProfileVelocity &&
                          (cw & cw_bits::kHalt) == 0;
      const double target = moving ? od_.get_i32(od::kTargetVelocity) : 0.0;
      v_cmd_ = ramp(v_cmd_, target, accel, decel, dt);
      break;
    }
    case State::kQuickStopActive:
      v_cmd_ = ramp(v_cmd_, 0.0, accel, stop_deceleration(), dt);
      break;
    case State::kFaultReactionActive:
      v_cmd_ = ramp(v_cmd_, 0.0, accel, od_.get_u32(od::kQuickStopDeceleration), dt);
      break;
    default:
      v_cmd_ = 0.0;  // no drive function
      break;
  }
  const double tau = config_.motor_time_constant_s;
  const double v_before = v_act_;
  v_act_ = tau > 0.0 ? v_act_ + (v_cmd_ - v_act_) * (1.0 - std::exp(-dt / tau)) : v_cmd_;
  position_ += 0.5 * (v_before + v_act_) * dt;

  const bool stopped = v_cmd_ == 0.0 && std::fabs(v_act_) <= config_.speed_zero_threshold;
  if (state_ == State::kQuickStopActive && stopped && quick_stop_ends_disabled()) {
    set_state(State::kSwitchOnDisabled);  // 12
  } else if (state_ == State::kFaultReactionActive && stopped) {
    set_state(State::kFault);  // 14
  }
}

std::uint16_t SimulatedDrive::statusword() const {
  std::uint16_t sw = state_bits(state_) | sw_bits::kRemote;
  if (state_ == State::kReadyToSwitchOn || state_ == State::kSwitchedOn ||
      state_ == State::kOperationEnabled || state_ == State::kQuickStopActive) {
    sw |= sw_bits::kVoltageEnabled;
  }
  const bool speed_zero = std::fabs(v_act_) <= config_.speed_zero_threshold;
  if (speed_zero) sw |= sw_bits::kSpeedZero;
  if (state_ == State::kOperationEnabled) {
    const std::uint16_t cw = od_.get_u16(od::kControlword);
    const bool halted = (cw & cw_bits::kHalt) != 0 ||
                        od_.get_i8(od::kModesOfOperation) != od::kModeProfileVelocity;
    const double target = halted ? 0.0 : od_.get_i32(od::kTargetVelocity);
    const bool reached = halted ? (v_cmd_ == 0.0 && speed_zero)
                                : (v_cmd_ == target && std::fabs(v_act_ - target) <= config_.velocity_window);
    if (reached) sw |= sw_bits::kTargetReached;
  } else if (state_ == State::kQuickStopActive && v_cmd_ == 0.0 && speed_zero) {
    sw |= sw_bits::kTargetReached;
  }
  return sw;
}

std::uint16_t SimulatedDrive::controlword() const { return od_.get_u16(od::kControlword); }

void SimulatedDrive::update_process_objects() {
  od_.set_raw(od::kStatusword, 0, statusword());
  od_.set_raw(od::kModesOfOperationDisplay, 0, od_.get_u8(od::kModesOfOperation));
  od_.set_raw(od::kVelocityActualValue, 0, static_cast<std::uint32_t>(static_cast<std::int32_t>(std::lround(v_act_))));
  // The encoder register wraps like a real 32-bit counter.
  const auto pos = static_cast<std::int64_t>(std::llround(position_));
  od_.set_raw(od::kPositionActualValue, 0, static_cast<std::uint32_t>(static_cast<std::uint64_t>(pos)));
}

}  // namespace proxbase::hil_sim

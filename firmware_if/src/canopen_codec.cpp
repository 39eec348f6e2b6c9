#include "proxbase/firmware_if/canopen_codec.hpp"

#include "proxbase/firmware_if/object_dictionary.hpp"

namespace proxbase::firmware_if {
namespace {

constexpr DecodeError error(DecodeErrorCode code, const char* reason) noexcept { return {code, reason}; }

// Common gate for every decoder: a data frame, standard id, of the expected class.
bool data_frame(const CanFrame& f) noexcept { return !f.is_rtr && !f.is_error_frame && !f.is_extended; }

const DecodeError kNotData = error(DecodeErrorCode::kNotADataFrame, "RTR, error or extended frame, not a CANopen data frame");

std::uint8_t node_bits(std::uint8_t node) noexcept { return static_cast<std::uint8_t>(node & 0x7F); }

CanFrame frame_for(std::uint32_t base, std::uint8_t node, std::uint8_t dlc) noexcept {
  CanFrame f;
  f.id = base + node_bits(node);
  f.dlc = dlc;
  return f;
}

// Expedited specifier "n" field: number of bytes that do NOT hold data (4 - size).
std::uint8_t unused_bytes(SdoValue v) noexcept { return static_cast<std::uint8_t>(4 - v.size()); }

void put_sdo_header(CanFrame& f, std::uint8_t cs, std::uint16_t index, std::uint8_t sub) noexcept {
  f.data[0] = cs;
  put_u16_le(std::span(f.data).subspan(1, 2), index);
  f.data[3] = sub;
}

}  // namespace

CobId classify_cob_id(std::uint32_t id) noexcept {
  if (id > kCanStandardIdMask) return {};
  const auto node = static_cast<std::uint8_t>(id & 0x7F);
  const std::uint32_t function = id & 0x780;
  if (id == kCobNmt) return {CobKind::kNmt, 0};
  if (id == kCobSync) return {CobKind::kSync, 0};
  if (node == 0) return {};
  switch (function) {
    case 0x080: return {CobKind::kEmcy, node};
    case 0x180: return {CobKind::kTpdo1, node};
    case 0x200: return {CobKind::kRpdo1, node};
    case 0x280: return {CobKind::kTpdo2, node};
    case 0x300: return {CobKind::kRpdo2, node};
    case 0x380: return {CobKind::kTpdo3, node};
    case 0x400: return {CobKind::kRpdo3, node};
    case 0x480: return {CobKind::kTpdo4, node};
    case 0x500: return {CobKind::kRpdo4, node};
    case 0x580: return {CobKind::kSdoTx, node};
    case 0x600: return {CobKind::kSdoRx, node};
    case 0x700: return {CobKind::kHeartbeat, node};
    default: return {};
  }
}

const char* to_string(CobKind kind) noexcept {
  switch (kind) {
    case CobKind::kNmt: return "NMT";
    case CobKind::kSync: return "SYNC";
    case CobKind::kEmcy: return "EMCY";
    case CobKind::kTpdo1: return "TPDO1";
    case CobKind::kRpdo1: return "RPDO1";
    case CobKind::kTpdo2: return "TPDO2";
    case CobKind::kRpdo2: return "RPDO2";
    case CobKind::kTpdo3: return "TPDO3";
    case CobKind::kRpdo3: return "RPDO3";
    case CobKind::kTpdo4: return "TPDO4";
    case CobKind::kRpdo4: return "RPDO4";
    case CobKind::kSdoTx: return "SDO tx";
    case CobKind::kSdoRx: return "SDO rx";
    case CobKind::kHeartbeat: return "heartbeat";
    case CobKind::kUnknown: break;
  }
  return "unknown";
}

// --- NMT -----------------------------------------------------------------------------------------
CanFrame encode_nmt(const NmtMessage& m) noexcept {
  CanFrame f = frame_for(kCobNmt, 0, 2);
  f.data[0] = static_cast<std::uint8_t>(m.command);
  f.data[1] = node_bits(m.node_id);
  return f;
}

DecodeResult<NmtMessage> decode_nmt(const CanFrame& f) noexcept {
  if (!data_frame(f)) return kNotData;
  if (f.id != kCobNmt) return error(DecodeErrorCode::kWrongCobId, "NMT must use COB-ID 0x000");
  if (f.dlc != 2) return error(DecodeErrorCode::kWrongDlc, "NMT needs DLC 2");
  const std::uint8_t cmd = f.data[0];
  if (cmd != 0x01 && cmd != 0x02 && cmd != 0x80 && cmd != 0x81 && cmd != 0x82) {
    return error(DecodeErrorCode::kBadValue, "unknown NMT command byte");
  }
  if (f.data[1] > kMaxNodeId) return error(DecodeErrorCode::kBadValue, "NMT node id above 127");
  return NmtMessage{static_cast<NmtCommand>(cmd), f.data[1]};
}

const char* to_string(NmtCommand c) noexcept {
  switch (c) {
    case NmtCommand::kStart: return "start";
    case NmtCommand::kStop: return "stop";
    case NmtCommand::kEnterPreOperational: return "enter pre-operational";
    case NmtCommand::kResetNode: return "reset node";
    case NmtCommand::kResetCommunication: return "reset communication";
  }
  return "?";
}

// --- SYNC ----------------------------------------------------------------------------------------
CanFrame encode_sync(const SyncMessage& m) noexcept {
  CanFrame f = frame_for(kCobSync, 0, m.has_counter ? 1 : 0);
  if (m.has_counter) f.data[0] = m.counter;
  return f;
}

DecodeResult<SyncMessage> decode_sync(const CanFrame& f) noexcept {
  if (!data_frame(f)) return kNotData;
  if (f.id != kCobSync) return error(DecodeErrorCode::kWrongCobId, "SYNC must use COB-ID 0x080");
  if (f.dlc == 0) return SyncMessage{};
  if (f.dlc == 1) return SyncMessage{true, f.data[0]};
  return error(DecodeErrorCode::kWrongDlc, "SYNC needs DLC 0 or 1");
}

// --- Heartbeat -----------------------------------------------------------------------------------
CanFrame encode_heartbeat(const HeartbeatMessage& m) noexcept {
  CanFrame f = frame_for(kCobHeartbeatBase, m.node_id, 1);
  f.data[0] = static_cast<std::uint8_t>(m.state);
  return f;
}

DecodeResult<HeartbeatMessage> decode_heartbeat(const CanFrame& f) noexcept {
  if (!data_frame(f)) return kNotData;
  const CobId cob = classify_cob_id(f.id);
  if (cob.kind != CobKind::kHeartbeat) return error(DecodeErrorCode::kWrongCobId, "heartbeat must use COB-ID 0x700+node");
  if (f.dlc != 1) return error(DecodeErrorCode::kWrongDlc, "heartbeat needs DLC 1");
  const std::uint8_t s = f.data[0] & 0x7F;  // bit 7 is the node-guarding toggle bit
  if (s != 0x00 && s != 0x04 && s != 0x05 && s != 0x7F) {
    return error(DecodeErrorCode::kBadValue, "unknown NMT state in heartbeat");
  }
  return HeartbeatMessage{cob.node_id, static_cast<NmtState>(s)};
}

const char* to_string(NmtState s) noexcept {
  switch (s) {
    case NmtState::kBootUp: return "boot-up";
    case NmtState::kStopped: return "stopped";
    case NmtState::kOperational: return "operational";
    case NmtState::kPreOperational: return "pre-operational";
  }
  return "?";
}

// --- EMCY ----------------------------------------------------------------------------------------
CanFrame encode_emcy(const EmcyMessage& m) noexcept {
  CanFrame f = frame_for(kCobEmcyBase, m.node_id, 8);
  put_u16_le(f.data, m.error_code);
  f.data[2] = m.error_register;
  for (std::size_t i = 0; i < 5; ++i) f.data[3 + i] = m.manufacturer[i];
  return f;
}

DecodeResult<EmcyMessage> decode_emcy(const CanFrame& f) noexcept {
  if (!data_frame(f)) return kNotData;
  const CobId cob = classify_cob_id(f.id);
  if (cob.kind != CobKind::kEmcy) return error(DecodeErrorCode::kWrongCobId, "EMCY must use COB-ID 0x080+node (node 1..127)");
  if (f.dlc != 8) return error(DecodeErrorCode::kWrongDlc, "EMCY needs DLC 8");
  EmcyMessage m;
  m.node_id = cob.node_id;
  m.error_code = get_u16_le(f.data);
  m.error_register = f.data[2];
  for (std::size_t i = 0; i < 5; ++i) m.manufacturer[i] = f.data[3 + i];
  return m;
}

// --- SDO -----------------------------------------------------------------------------------------
const char* sdo_abort_description(std::uint32_t code) noexcept {
  switch (code) {
    case sdo_abort::kToggleBit: return "toggle bit not alternated";
    case sdo_abort::kTimeout: return "SDO protocol timed out";
    case sdo_abort::kBadCommandSpecifier: return "client/server command specifier not valid or unknown";
    case sdo_abort::kOutOfMemory: return "out of memory";
    case sdo_abort::kUnsupportedAccess: return "unsupported access to an object";
    case sdo_abort::kWriteOnly: return "attempt to read a write only object";
    case sdo_abort::kReadOnly: return "attempt to write a read only object";
    case sdo_abort::kObjectDoesNotExist: return "object does not exist in the object dictionary";
    case sdo_abort::kCannotMapToPdo: return "object cannot be mapped to the PDO";
    case sdo_abort::kPdoLengthExceeded: return "number and length of mapped objects exceed PDO length";
    case sdo_abort::kGeneralIncompatibility: return "general parameter incompatibility";
    case sdo_abort::kHardwareError: return "access failed due to a hardware error";
    case sdo_abort::kLengthMismatch: return "data type does not match, length of service parameter does not match";
    case sdo_abort::kLengthTooHigh: return "data type does not match, length of service parameter too high";
    case sdo_abort::kLengthTooLow: return "data type does not match, length of service parameter too low";
    case sdo_abort::kSubindexDoesNotExist: return "sub-index does not exist";
    case sdo_abort::kValueRange: return "value range of parameter exceeded";
    case sdo_abort::kValueTooHigh: return "value of parameter written too high";
    case sdo_abort::kValueTooLow: return "value of parameter written too low";
    case sdo_abort::kGeneralError: return "general error";
    case sdo_abort::kCannotStore: return "data cannot be transferred or stored to the application";
    case sdo_abort::kCannotStoreLocalControl: return "data cannot be transferred or stored because of local control";
    case sdo_abort::kCannotStoreDeviceState: return "data cannot be transferred or stored because of the present device state";
    default: break;
  }
  return "unknown abort code";
}

const char* to_string(SdoCommand c) noexcept {
  switch (c) {
    case SdoCommand::kDownloadRequest: return "download request";
    case SdoCommand::kDownloadResponse: return "download response";
    case SdoCommand::kUploadRequest: return "upload request";
    case SdoCommand::kUploadResponse: return "upload response";
    case SdoCommand::kAbort: return "abort";
  }
  return "?";
}

CanFrame encode_sdo_download_request(std::uint8_t node, std::uint16_t index, std::uint8_t sub,
                                     SdoValue value) noexcept {
  CanFrame f = frame_for(kCobSdoRxBase, node, 8);
  put_sdo_header(f, static_cast<std::uint8_t>(0x23 | (unused_bytes(value) << 2)), index, sub);
  put_u32_le(std::span(f.data).subspan(4, 4), value.raw());
  return f;
}

CanFrame encode_sdo_upload_request(std::uint8_t node, std::uint16_t index, std::uint8_t sub) noexcept {
  CanFrame f = frame_for(kCobSdoRxBase, node, 8);
  put_sdo_header(f, 0x40, index, sub);
  return f;
}

CanFrame encode_sdo_download_response(std::uint8_t node, std::uint16_t index, std::uint8_t sub) noexcept {
  CanFrame f = frame_for(kCobSdoTxBase, node, 8);
  put_sdo_header(f, 0x60, index, sub);
  return f;
}

CanFrame encode_sdo_upload_response(std::uint8_t node, std::uint16_t index, std::uint8_t sub,
                                    SdoValue value) noexcept {
  CanFrame f = frame_for(kCobSdoTxBase, node, 8);
  put_sdo_header(f, static_cast<std::uint8_t>(0x43 | (unused_bytes(value) << 2)), index, sub);
  put_u32_le(std::span(f.data).subspan(4, 4), value.raw());
  return f;
}

CanFrame encode_sdo_abort(std::uint8_t node, std::uint16_t index, std::uint8_t sub,
                          std::uint32_t abort_code, bool from_server) noexcept {
  CanFrame f = frame_for(from_server ? kCobSdoTxBase : kCobSdoRxBase, node, 8);
  put_sdo_header(f, 0x80, index, sub);
  put_u32_le(std::span(f.data).subspan(4, 4), abort_code);
  return f;
}

CanFrame encode_sdo(const SdoMessage& m) noexcept {
  switch (m.command) {
    case SdoCommand::kDownloadRequest: return encode_sdo_download_request(m.node_id, m.index, m.subindex, m.value);
    case SdoCommand::kDownloadResponse: return encode_sdo_download_response(m.node_id, m.index, m.subindex);
    case SdoCommand::kUploadRequest: return encode_sdo_upload_request(m.node_id, m.index, m.subindex);
    case SdoCommand::kUploadResponse: return encode_sdo_upload_response(m.node_id, m.index, m.subindex, m.value);
    case SdoCommand::kAbort: break;
  }
  return encode_sdo_abort(m.node_id, m.index, m.subindex, m.abort_code, true);
}

namespace {

// Shared body of the two SDO decoders; `from_server` selects which specifiers are allowed.
DecodeResult<SdoMessage> decode_sdo(const CanFrame& f, bool from_server) noexcept {
  if (!data_frame(f)) return kNotData;
  const CobId cob = classify_cob_id(f.id);
  if (cob.kind != (from_server ? CobKind::kSdoTx : CobKind::kSdoRx)) {
    return error(DecodeErrorCode::kWrongCobId,
                 from_server ? "SDO response must use COB-ID 0x580+node" : "SDO request must use COB-ID 0x600+node");
  }
  if (f.dlc != 8) return error(DecodeErrorCode::kWrongDlc, "SDO needs DLC 8");
  SdoMessage m;
  m.node_id = cob.node_id;
  m.index = get_u16_le(std::span<const std::uint8_t>(f.data).subspan(1, 2));
  m.subindex = f.data[3];
  const std::uint8_t cs = f.data[0];
  const std::uint32_t payload = get_u32_le(std::span<const std::uint8_t>(f.data).subspan(4, 4));
  const auto ccs = static_cast<std::uint8_t>(cs >> 5);
  if (cs == 0x80) {
    m.command = SdoCommand::kAbort;
    m.abort_code = payload;
    return m;
  }
  // Download: client ccs 1 (0x2X), server scs 3 (0x60). Upload: client ccs 2 (0x40), server scs 2 (0x4X).
  if (!from_server && ccs == 1) {
    if ((cs & 0x02) == 0) return error(DecodeErrorCode::kUnsupportedTransfer, "segmented SDO download not supported (expedited only)");
    const std::uint8_t size = (cs & 0x01) != 0 ? static_cast<std::uint8_t>(4 - ((cs >> 2) & 0x03)) : 4;
    m.command = SdoCommand::kDownloadRequest;
    m.value = SdoValue::raw_bytes(payload, size);
    return m;
  }
  if (!from_server && cs == 0x40) {
    m.command = SdoCommand::kUploadRequest;
    return m;
  }
  if (from_server && cs == 0x60) {
    m.command = SdoCommand::kDownloadResponse;
    return m;
  }
  if (from_server && ccs == 2) {
    if ((cs & 0x02) == 0) return error(DecodeErrorCode::kUnsupportedTransfer, "segmented SDO upload not supported (expedited only)");
    const std::uint8_t size = (cs & 0x01) != 0 ? static_cast<std::uint8_t>(4 - ((cs >> 2) & 0x03)) : 4;
    m.command = SdoCommand::kUploadResponse;
    m.value = SdoValue::raw_bytes(payload, size);
    return m;
  }
  if (ccs == 5 || ccs == 6) return error(DecodeErrorCode::kUnsupportedTransfer, "SDO block transfer not supported");
  return error(DecodeErrorCode::kBadCommandSpecifier,
               from_server ? "SDO response command specifier not valid (expect 0x4X, 0x60, 0x80)"
                           : "SDO request command specifier not valid (expect 0x2X, 0x40, 0x80)");
}

}  // namespace

DecodeResult<SdoMessage> decode_sdo_request(const CanFrame& f) noexcept { return decode_sdo(f, false); }
DecodeResult<SdoMessage> decode_sdo_response(const CanFrame& f) noexcept { return decode_sdo(f, true); }

DecodeResult<SdoMessage> validate_sdo_request(const SdoMessage& request) noexcept {
  const od::ObjectInfo* o = od::find_object(request.index);
  if (o == nullptr) return error(DecodeErrorCode::kUnknownIndex, "object does not exist in the object dictionary");
  const std::uint8_t size = od::sub_size(*o, request.subindex);
  if (size == 0) return error(DecodeErrorCode::kUnknownSubindex, "sub-index does not exist");
  if (request.command == SdoCommand::kDownloadRequest) {
    const bool count_entry = o->max_subindex > 0 && request.subindex == 0;
    const bool mapping = (o->index >= 0x1600 && o->index < 0x1800) || o->index >= 0x1A00;
    if (o->access == od::Access::kReadOnly || (count_entry && !mapping)) {
      return error(DecodeErrorCode::kReadOnly, "attempt to write a read only object");
    }
    if (request.value.size() != size) return error(DecodeErrorCode::kLengthMismatch, "SDO data length does not match the object's size");
  }
  return request;
}

std::uint32_t sdo_abort_code_for(DecodeErrorCode code) noexcept {
  switch (code) {
    case DecodeErrorCode::kBadCommandSpecifier: return sdo_abort::kBadCommandSpecifier;
    case DecodeErrorCode::kUnsupportedTransfer: return sdo_abort::kBadCommandSpecifier;
    case DecodeErrorCode::kUnknownIndex: return sdo_abort::kObjectDoesNotExist;
    case DecodeErrorCode::kUnknownSubindex: return sdo_abort::kSubindexDoesNotExist;
    case DecodeErrorCode::kLengthMismatch: return sdo_abort::kLengthMismatch;
    case DecodeErrorCode::kReadOnly: return sdo_abort::kReadOnly;
    case DecodeErrorCode::kBadValue: return sdo_abort::kValueRange;
    default: break;
  }
  return sdo_abort::kGeneralError;
}

// --- PDOs ----------------------------------------------------------------------------------------
CanFrame encode_rpdo1(const Rpdo1& m) noexcept {
  CanFrame f = frame_for(kCobRpdo1Base, m.node_id, kRpdo1Dlc);
  put_u16_le(f.data, m.controlword);
  put_u32_le(std::span(f.data).subspan(2, 4), static_cast<std::uint32_t>(m.target_velocity));
  return f;
}

CanFrame encode_tpdo1(const Tpdo1& m) noexcept {
  CanFrame f = frame_for(kCobTpdo1Base, m.node_id, kTpdo1Dlc);
  put_u16_le(f.data, m.statusword);
  put_u32_le(std::span(f.data).subspan(2, 4), static_cast<std::uint32_t>(m.velocity_actual));
  return f;
}

CanFrame encode_tpdo2(const Tpdo2& m) noexcept {
  CanFrame f = frame_for(kCobTpdo2Base, m.node_id, kTpdo2Dlc);
  put_u32_le(f.data, static_cast<std::uint32_t>(m.position_actual));
  return f;
}

DecodeResult<Rpdo1> decode_rpdo1(const CanFrame& f) noexcept {
  if (!data_frame(f)) return kNotData;
  const CobId cob = classify_cob_id(f.id);
  if (cob.kind != CobKind::kRpdo1) return error(DecodeErrorCode::kWrongCobId, "RPDO1 must use COB-ID 0x200+node");
  if (f.dlc != kRpdo1Dlc) return error(DecodeErrorCode::kWrongDlc, "RPDO1 needs DLC 6 (controlword u16 + target velocity i32)");
  return Rpdo1{cob.node_id, get_u16_le(f.data),
               static_cast<std::int32_t>(get_u32_le(std::span<const std::uint8_t>(f.data).subspan(2, 4)))};
}

DecodeResult<Tpdo1> decode_tpdo1(const CanFrame& f) noexcept {
  if (!data_frame(f)) return kNotData;
  const CobId cob = classify_cob_id(f.id);
  if (cob.kind != CobKind::kTpdo1) return error(DecodeErrorCode::kWrongCobId, "TPDO1 must use COB-ID 0x180+node");
  if (f.dlc != kTpdo1Dlc) return error(DecodeErrorCode::kWrongDlc, "TPDO1 needs DLC 6 (statusword u16 + velocity actual i32)");
  return Tpdo1{cob.node_id, get_u16_le(f.data),
               static_cast<std::int32_t>(get_u32_le(std::span<const std::uint8_t>(f.data).subspan(2, 4)))};
}

DecodeResult<Tpdo2> decode_tpdo2(const CanFrame& f) noexcept {
  if (!data_frame(f)) return kNotData;
  const CobId cob = classify_cob_id(f.id);
  if (cob.kind != CobKind::kTpdo2) return error(DecodeErrorCode::kWrongCobId, "TPDO2 must use COB-ID 0x280+node");
  if (f.dlc != kTpdo2Dlc) return error(DecodeErrorCode::kWrongDlc, "TPDO2 needs DLC 4 (position actual i32)");
  return Tpdo2{cob.node_id, static_cast<std::int32_t>(get_u32_le(f.data))};
}

// --- PDOs driven by a layout ----------------------------------------------------------------------
CanFrame encode_pdo(std::uint32_t cob_id, const PdoMap& map, std::span<const std::uint32_t> raw) noexcept {
  CanFrame f{};
  f.id = cob_id & kCanStandardIdMask;
  std::size_t offset = 0;
  for (std::uint8_t i = 0; i < map.count && i < kMaxPdoEntries; ++i) {
    const std::size_t len = map.entries[i].bits / 8u;
    const std::uint32_t v = i < raw.size() ? raw[i] : 0u;
    for (std::size_t b = 0; b < len && offset < f.data.size(); ++b) {
      f.data[offset++] = static_cast<std::uint8_t>(b < 4 ? (v >> (8 * b)) : 0u);
    }
  }
  f.dlc = static_cast<std::uint8_t>(offset);
  return f;
}

DecodeResult<PdoValues> decode_pdo(const PdoMap& map, const CanFrame& f) noexcept {
  if (!data_frame(f)) return kNotData;
  if (f.dlc < map.bytes() || map.bytes() > 8) {
    return error(DecodeErrorCode::kWrongDlc, "PDO shorter than its mapping");
  }
  PdoValues out;
  std::size_t offset = 0;
  for (std::uint8_t i = 0; i < map.count && i < kMaxPdoEntries; ++i) {
    const std::size_t len = map.entries[i].bits / 8u;
    std::uint32_t v = 0;
    for (std::size_t b = 0; b < len && offset < f.data.size(); ++b, ++offset) {
      if (b < 4) v |= static_cast<std::uint32_t>(f.data[offset]) << (8 * b);
    }
    out.raw[i] = v;
    out.count = static_cast<std::uint8_t>(i + 1);
  }
  return out;
}

namespace {
void put_field(CanFrame& f, const PdoField& field, std::uint32_t v) noexcept {
  for (std::size_t b = 0; b < field.bytes && field.offset + b < f.data.size(); ++b) {
    f.data[field.offset + b] = static_cast<std::uint8_t>(v >> (8 * b));
  }
}
std::uint32_t get_field(const CanFrame& f, const PdoField& field) noexcept {
  std::uint32_t v = 0;
  for (std::size_t b = 0; b < field.bytes && b < 4 && field.offset + b < f.data.size(); ++b) {
    v |= static_cast<std::uint32_t>(f.data[field.offset + b]) << (8 * b);
  }
  return v;
}
// The PDO number (1..4) of a pre-defined PDO COB-ID in direction d; 0 for any other kind.
int pdo_number(const CobId& cob, PdoDirection d) noexcept {
  if (d == PdoDirection::kTpdo) {
    switch (cob.kind) {
      case CobKind::kTpdo1: return 1;
      case CobKind::kTpdo2: return 2;
      case CobKind::kTpdo3: return 3;
      case CobKind::kTpdo4: return 4;
      default: return 0;
    }
  }
  switch (cob.kind) {
    case CobKind::kRpdo1: return 1;
    case CobKind::kRpdo2: return 2;
    case CobKind::kRpdo3: return 3;
    case CobKind::kRpdo4: return 4;
    default: return 0;
  }
}
}  // namespace

CanFrame encode_command_rpdo(const PdoPlan& plan, const Rpdo1& m) noexcept {
  const int n = plan.command_rpdo >= 1 && plan.command_rpdo <= kMaxPdos ? plan.command_rpdo : 1;
  CanFrame f = frame_for(pdo_cob_id(PdoDirection::kRpdo, n, 0), m.node_id,
                         plan.rpdo_dlc[static_cast<std::size_t>(n - 1)]);
  put_field(f, plan.controlword, m.controlword);
  put_field(f, plan.target_velocity, static_cast<std::uint32_t>(m.target_velocity));
  return f;
}

DecodeResult<Rpdo1> decode_command_rpdo(const PdoPlan& plan, const CanFrame& f) noexcept {
  if (!data_frame(f)) return kNotData;
  const CobId cob = classify_cob_id(f.id);
  if (pdo_number(cob, PdoDirection::kRpdo) != plan.command_rpdo || plan.command_rpdo == 0) {
    return error(DecodeErrorCode::kWrongCobId, "not the layout's command RPDO");
  }
  if (f.dlc != plan.rpdo_dlc[static_cast<std::size_t>(plan.command_rpdo - 1)]) {
    return error(DecodeErrorCode::kWrongDlc, "command RPDO length differs from the layout's");
  }
  return Rpdo1{cob.node_id, static_cast<std::uint16_t>(get_field(f, plan.controlword)),
               static_cast<std::int32_t>(get_field(f, plan.target_velocity))};
}

DecodeResult<TpdoFeedback> decode_feedback_tpdo(const PdoPlan& plan, const CanFrame& f) noexcept {
  if (!data_frame(f)) return kNotData;
  const CobId cob = classify_cob_id(f.id);
  const int n = pdo_number(cob, PdoDirection::kTpdo);
  if (n == 0 || plan.tpdo_dlc[static_cast<std::size_t>(n - 1)] == 0) {
    return error(DecodeErrorCode::kWrongCobId, "not a TPDO of the layout");
  }
  if (f.dlc != plan.tpdo_dlc[static_cast<std::size_t>(n - 1)]) {
    return error(DecodeErrorCode::kWrongDlc, "TPDO length differs from the layout's");
  }
  TpdoFeedback t;
  t.node_id = cob.node_id;
  t.pdo = static_cast<std::uint8_t>(n);
  if (plan.feedback_tpdo == n) {
    t.has_status_velocity = true;
    t.statusword = static_cast<std::uint16_t>(get_field(f, plan.statusword));
    t.velocity_actual = static_cast<std::int32_t>(get_field(f, plan.velocity_actual));
  }
  if (plan.position_tpdo == n) {
    t.has_position = true;
    t.position_actual = static_cast<std::int32_t>(get_field(f, plan.position_actual));
  }
  return t;
}

CanFrame encode_feedback_tpdo(const PdoLayout& layout, int number, std::uint8_t node,
                              std::uint16_t statusword, std::int32_t velocity_actual,
                              std::int32_t position_actual) noexcept {
  const int n = number >= 1 && number <= kMaxPdos ? number : 1;
  const PdoMap& m = layout.tpdo.pdo[static_cast<std::size_t>(n - 1)];
  std::array<std::uint32_t, kMaxPdoEntries> raw{};
  for (std::uint8_t i = 0; i < m.count && i < kMaxPdoEntries; ++i) {
    const std::uint16_t index = m.entries[i].index;
    if (index == od::kStatusword) raw[i] = statusword;
    else if (index == od::kVelocityActualValue) raw[i] = static_cast<std::uint32_t>(velocity_actual);
    else if (index == od::kPositionActualValue) raw[i] = static_cast<std::uint32_t>(position_actual);
  }
  return encode_pdo(pdo_cob_id(PdoDirection::kTpdo, n, node), m, raw);
}

}  // namespace proxbase::firmware_if

// libFuzzer harness: every CANopen decoder (canopen_codec.hpp) on an arbitrary classic CAN frame.
// Input: id (2 bytes LE; 29 bits with the extended flag), flags (bit 0 RTR, 1 error, 2 extended),
// dlc (mod 9), then up to 8 data bytes (missing bytes are zero, as CanFrame promises).
// Oracles: a decoded message re-encodes to a frame that decodes to the same message, the
// decoder that accepts a frame agrees with classify_cob_id(), validate_sdo_request() either
// refuses with an abort code or returns the request unchanged, and the layout-driven PDO
// decoders (default and another maker's layout) round-trip what they accept.
#include <cstddef>
#include <cstdint>
#include <cstring>

#include "fuzz_check.hpp"
#include "proxbase/firmware_if/canopen_codec.hpp"

namespace fw = proxbase::firmware_if;

namespace {

fw::CanFrame frame_from(const std::uint8_t* data, std::size_t size) {
  std::uint8_t head[4] = {};
  std::memcpy(head, data, size < 4 ? size : 4);
  fw::CanFrame f;
  f.is_rtr = (head[2] & 1) != 0;
  f.is_error_frame = (head[2] & 2) != 0;
  f.is_extended = (head[2] & 4) != 0;
  const std::uint32_t id = static_cast<std::uint32_t>(head[0]) |
                           (static_cast<std::uint32_t>(head[1]) << 8) |
                           (static_cast<std::uint32_t>(head[3] & 0xF0) << 12);
  f.id = f.is_extended ? id & fw::kCanExtendedIdMask : id & fw::kCanStandardIdMask;
  f.dlc = static_cast<std::uint8_t>((head[3] & 0x0F) % (fw::kCanMaxDlc + 1));
  for (std::size_t i = 0; i < f.dlc && 4 + i < size; ++i) f.data[i] = data[4 + i];
  return f;
}

bool same(const fw::SdoMessage& a, const fw::SdoMessage& b) {
  return a.node_id == b.node_id && a.command == b.command && a.index == b.index &&
         a.subindex == b.subindex && a.value == b.value && a.abort_code == b.abort_code;
}

void check_kind(const fw::CanFrame& f, fw::CobKind kind, const char* decoder) {
  FUZZ_CHECK(fw::classify_cob_id(f.id).kind == kind, decoder);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const fw::CanFrame f = frame_from(data, size);
  const fw::CobId cob = fw::classify_cob_id(f.id);
  (void)fw::to_string(cob.kind);

  if (const auto m = fw::decode_nmt(f)) {
    check_kind(f, fw::CobKind::kNmt, "decode_nmt");
    const auto again = fw::decode_nmt(fw::encode_nmt(*m));
    FUZZ_CHECK(again && again->command == m->command && again->node_id == m->node_id,
               "NMT round trip");
    (void)fw::to_string(m->command);
  }
  if (const auto m = fw::decode_sync(f)) {
    check_kind(f, fw::CobKind::kSync, "decode_sync");
    const auto again = fw::decode_sync(fw::encode_sync(*m));
    FUZZ_CHECK(again && again->has_counter == m->has_counter && again->counter == m->counter,
               "SYNC round trip");
  }
  if (const auto m = fw::decode_heartbeat(f)) {
    check_kind(f, fw::CobKind::kHeartbeat, "decode_heartbeat");
    const auto again = fw::decode_heartbeat(fw::encode_heartbeat(*m));
    FUZZ_CHECK(again && again->node_id == m->node_id && again->state == m->state,
               "heartbeat round trip");
    (void)fw::to_string(m->state);
  }
  if (const auto m = fw::decode_emcy(f)) {
    check_kind(f, fw::CobKind::kEmcy, "decode_emcy");
    const auto again = fw::decode_emcy(fw::encode_emcy(*m));
    FUZZ_CHECK(again && again->node_id == m->node_id && again->error_code == m->error_code &&
                   again->error_register == m->error_register &&
                   again->manufacturer == m->manufacturer,
               "EMCY round trip");
  }
  if (const auto m = fw::decode_rpdo1(f)) {
    check_kind(f, fw::CobKind::kRpdo1, "decode_rpdo1");
    const auto again = fw::decode_rpdo1(fw::encode_rpdo1(*m));
    FUZZ_CHECK(again && again->node_id == m->node_id && again->controlword == m->controlword &&
                   again->target_velocity == m->target_velocity,
               "RPDO1 round trip");
  }
  if (const auto m = fw::decode_tpdo1(f)) {
    check_kind(f, fw::CobKind::kTpdo1, "decode_tpdo1");
    const auto again = fw::decode_tpdo1(fw::encode_tpdo1(*m));
    FUZZ_CHECK(again && again->node_id == m->node_id && again->statusword == m->statusword &&
                   again->velocity_actual == m->velocity_actual,
               "TPDO1 round trip");
  }
  if (const auto m = fw::decode_tpdo2(f)) {
    check_kind(f, fw::CobKind::kTpdo2, "decode_tpdo2");
    const auto again = fw::decode_tpdo2(fw::encode_tpdo2(*m));
    FUZZ_CHECK(
        again && again->node_id == m->node_id && again->position_actual == m->position_actual,
        "TPDO2 round trip");
  }
  // The layout-driven decoders (pdo_layout.hpp), with the default and another maker's layout:
  // accepted frames round-trip, refusals carry a reason.
  static const fw::PdoLayout layouts[] = {fw::PdoLayout::defaults(), [] {
                                            fw::PdoLayout l;
                                            (void)fw::parse_pdo_set("2: 0x60FF 0x6040", l.rpdo);
                                            (void)fw::parse_pdo_set("1: 0x6041 0x6061 0x606C; 3: 0x2010/16 0x6064", l.tpdo);
                                            return l;
                                          }()};
  for (const fw::PdoLayout& layout : layouts) {
    fw::PdoPlan plan;
    FUZZ_CHECK(fw::resolve_pdo_plan(layout, plan), "a valid layout resolves");
    if (const auto t = fw::decode_feedback_tpdo(plan, f)) {
      const fw::CanFrame re = fw::encode_feedback_tpdo(layout, t->pdo, t->node_id, t->statusword,
                                                       t->velocity_actual, t->position_actual);
      const auto again = fw::decode_feedback_tpdo(plan, re);
      FUZZ_CHECK(again && again->pdo == t->pdo && again->statusword == t->statusword &&
                     again->velocity_actual == t->velocity_actual &&
                     again->position_actual == t->position_actual,
                 "layout TPDO round trip");
    } else {
      FUZZ_CHECK(t.error().reason != nullptr && t.error().reason[0] != '\0', "TPDO refusal without a reason");
    }
    if (const auto r = fw::decode_command_rpdo(plan, f)) {
      const auto again = fw::decode_command_rpdo(plan, fw::encode_command_rpdo(plan, *r));
      FUZZ_CHECK(again && again->node_id == r->node_id && again->controlword == r->controlword &&
                     again->target_velocity == r->target_velocity,
                 "layout RPDO round trip");
    }
    for (const fw::PdoMap& m : layout.tpdo.pdo) (void)fw::decode_pdo(m, f);
  }
  for (const bool from_server : {false, true}) {
    const auto m = from_server ? fw::decode_sdo_response(f) : fw::decode_sdo_request(f);
    if (!m) {
      (void)fw::sdo_abort_code_for(m.error().code);
      FUZZ_CHECK(m.error().reason != nullptr && m.error().reason[0] != '\0',
                 "SDO refusal without a reason");
      continue;
    }
    check_kind(f, from_server ? fw::CobKind::kSdoTx : fw::CobKind::kSdoRx, "decode_sdo");
    fw::CanFrame re = fw::encode_sdo(*m);
    if (m->command == fw::SdoCommand::kAbort && !from_server) {
      re = fw::encode_sdo_abort(m->node_id, m->index, m->subindex, m->abort_code, false);
    }
    const auto again = from_server ? fw::decode_sdo_response(re) : fw::decode_sdo_request(re);
    FUZZ_CHECK(again && same(*again, *m), "SDO round trip");
    (void)fw::sdo_abort_description(m->abort_code);
    (void)fw::to_string(m->command);
    if (!from_server) {
      const auto v = fw::validate_sdo_request(*m);
      if (v) {
        FUZZ_CHECK(same(*v, *m), "validate_sdo_request changed an accepted request");
      } else {
        FUZZ_CHECK(fw::sdo_abort_code_for(v.error().code) != 0,
                   "a refused SDO request without an abort code");
      }
    }
  }
  return 0;
}

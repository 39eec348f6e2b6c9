// Golden frames for every CANopen message kind, both directions, and malformed-frame refusals.
#include <gtest/gtest.h>

#include <random>

#include "proxbase/firmware_if/canopen_codec.hpp"
#include "proxbase/firmware_if/object_dictionary.hpp"

namespace proxbase::firmware_if {
namespace {

void expect_frame(const CanFrame& f, std::uint32_t id, std::initializer_list<std::uint8_t> bytes) {
  const CanFrame golden = make_frame(id, bytes);
  EXPECT_TRUE(same_wire_content(f, golden)) << "id 0x" << std::hex << f.id << " dlc " << std::dec << int(f.dlc);
}

TEST(CanopenCodec, nmt_start_node_2_is_000_01_02_and_decodes_back) {
  const CanFrame f = encode_nmt({NmtCommand::kStart, 2});
  expect_frame(f, 0x000, {0x01, 0x02});
  const auto m = decode_nmt(f);
  ASSERT_TRUE(m.ok());
  EXPECT_EQ(m->command, NmtCommand::kStart);
  EXPECT_EQ(m->node_id, 2);
}

TEST(CanopenCodec, nmt_reset_all_nodes_uses_node_zero) {
  expect_frame(encode_nmt({NmtCommand::kResetNode, 0}), 0x000, {0x81, 0x00});
  expect_frame(encode_nmt({NmtCommand::kEnterPreOperational, 1}), 0x000, {0x80, 0x01});
  expect_frame(encode_nmt({NmtCommand::kStop, 1}), 0x000, {0x02, 0x01});
  expect_frame(encode_nmt({NmtCommand::kResetCommunication, 1}), 0x000, {0x82, 0x01});
}

TEST(CanopenCodec, nmt_refuses_unknown_command_and_wrong_dlc) {
  auto r = decode_nmt(make_frame(0x000, {0x03, 0x01}));
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, DecodeErrorCode::kBadValue);
  r = decode_nmt(make_frame(0x000, {0x01}));
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, DecodeErrorCode::kWrongDlc);
  EXPECT_STRNE(r.error().reason, "");
}

TEST(CanopenCodec, sync_is_080_empty_or_with_counter) {
  expect_frame(encode_sync(), 0x080, {});
  expect_frame(encode_sync({true, 7}), 0x080, {0x07});
  const auto m = decode_sync(make_frame(0x080, {0x07}));
  ASSERT_TRUE(m.ok());
  EXPECT_TRUE(m->has_counter);
  EXPECT_EQ(m->counter, 7);
  EXPECT_EQ(decode_sync(make_frame(0x080, {1, 2})).error().code, DecodeErrorCode::kWrongDlc);
  EXPECT_EQ(decode_sync(make_frame(0x081, {})).error().code, DecodeErrorCode::kWrongCobId);
}

TEST(CanopenCodec, heartbeat_operational_node_1_is_701_05) {
  const CanFrame f = encode_heartbeat({1, NmtState::kOperational});
  expect_frame(f, 0x701, {0x05});
  const auto m = decode_heartbeat(f);
  ASSERT_TRUE(m.ok());
  EXPECT_EQ(m->node_id, 1);
  EXPECT_EQ(m->state, NmtState::kOperational);
  expect_frame(encode_heartbeat({0x7F, NmtState::kPreOperational}), 0x77F, {0x7F});
  expect_frame(encode_heartbeat({2, NmtState::kBootUp}), 0x702, {0x00});
  expect_frame(encode_heartbeat({2, NmtState::kStopped}), 0x702, {0x04});
}

TEST(CanopenCodec, heartbeat_refuses_unknown_state_and_wrong_dlc) {
  EXPECT_EQ(decode_heartbeat(make_frame(0x701, {0x06})).error().code, DecodeErrorCode::kBadValue);
  EXPECT_EQ(decode_heartbeat(make_frame(0x701, {0x05, 0x00})).error().code, DecodeErrorCode::kWrongDlc);
  EXPECT_EQ(decode_heartbeat(make_frame(0x181, {0x05})).error().code, DecodeErrorCode::kWrongCobId);
}

TEST(CanopenCodec, emcy_heartbeat_error_node_2_is_082_30_81) {
  EmcyMessage e;
  e.node_id = 2;
  e.error_code = kEmcyHeartbeatError;
  e.error_register = 0x11;
  e.manufacturer = {1, 2, 3, 4, 5};
  const CanFrame f = encode_emcy(e);
  expect_frame(f, 0x082, {0x30, 0x81, 0x11, 1, 2, 3, 4, 5});
  const auto m = decode_emcy(f);
  ASSERT_TRUE(m.ok());
  EXPECT_EQ(m->node_id, 2);
  EXPECT_EQ(m->error_code, 0x8130);
  EXPECT_EQ(m->error_register, 0x11);
  EXPECT_EQ(m->manufacturer[4], 5);
  EXPECT_EQ(decode_emcy(make_frame(0x082, {0x30, 0x81})).error().code, DecodeErrorCode::kWrongDlc);
  EXPECT_EQ(decode_emcy(make_frame(0x080, {0, 0, 0, 0, 0, 0, 0, 0})).error().code, DecodeErrorCode::kWrongCobId);
}

TEST(CanopenCodec, sdo_download_requests_for_1_2_4_bytes) {
  expect_frame(encode_sdo_download_request(1, 0x6060, 0, SdoValue::i8(3)), 0x601,
               {0x2F, 0x60, 0x60, 0x00, 0x03, 0, 0, 0});
  expect_frame(encode_sdo_download_request(1, 0x1017, 0, SdoValue::u16(100)), 0x601,
               {0x2B, 0x17, 0x10, 0x00, 0x64, 0x00, 0, 0});
  expect_frame(encode_sdo_download_request(2, 0x6083, 0, SdoValue::u32(0x12345678)), 0x602,
               {0x23, 0x83, 0x60, 0x00, 0x78, 0x56, 0x34, 0x12});
  const auto m = decode_sdo_request(make_frame(0x601, {0x2B, 0x17, 0x10, 0x00, 0x64, 0x00, 0, 0}));
  ASSERT_TRUE(m.ok());
  EXPECT_EQ(m->command, SdoCommand::kDownloadRequest);
  EXPECT_EQ(m->node_id, 1);
  EXPECT_EQ(m->index, 0x1017);
  EXPECT_EQ(m->subindex, 0);
  EXPECT_EQ(m->value, SdoValue::u16(100));
}

TEST(CanopenCodec, sdo_download_response_is_580_60) {
  const CanFrame f = encode_sdo_download_response(1, 0x6083, 0);
  expect_frame(f, 0x581, {0x60, 0x83, 0x60, 0x00, 0, 0, 0, 0});
  const auto m = decode_sdo_response(f);
  ASSERT_TRUE(m.ok());
  EXPECT_EQ(m->command, SdoCommand::kDownloadResponse);
  EXPECT_EQ(m->index, 0x6083);
}

TEST(CanopenCodec, sdo_upload_request_and_responses_for_1_2_4_bytes) {
  const CanFrame req = encode_sdo_upload_request(1, 0x6041, 0);
  expect_frame(req, 0x601, {0x40, 0x41, 0x60, 0x00, 0, 0, 0, 0});
  ASSERT_TRUE(decode_sdo_request(req).ok());
  EXPECT_EQ(decode_sdo_request(req)->command, SdoCommand::kUploadRequest);

  expect_frame(encode_sdo_upload_response(1, 0x6061, 0, SdoValue::i8(3)), 0x581,
               {0x4F, 0x61, 0x60, 0x00, 0x03, 0, 0, 0});
  expect_frame(encode_sdo_upload_response(1, 0x6041, 0, SdoValue::u16(0x0637)), 0x581,
               {0x4B, 0x41, 0x60, 0x00, 0x37, 0x06, 0, 0});
  const CanFrame r4 = encode_sdo_upload_response(1, 0x6064, 0, SdoValue::i32(-2));
  expect_frame(r4, 0x581, {0x43, 0x64, 0x60, 0x00, 0xFE, 0xFF, 0xFF, 0xFF});
  const auto m = decode_sdo_response(r4);
  ASSERT_TRUE(m.ok());
  EXPECT_EQ(m->command, SdoCommand::kUploadResponse);
  EXPECT_EQ(m->value.size(), 4);
  EXPECT_EQ(m->value.as_signed(), -2);
  const auto m1 = decode_sdo_response(make_frame(0x581, {0x4F, 0x61, 0x60, 0x00, 0xFD, 0, 0, 0}));
  ASSERT_TRUE(m1.ok());
  EXPECT_EQ(m1->value.size(), 1);
  EXPECT_EQ(m1->value.as_signed(), -3);
}

TEST(CanopenCodec, sdo_abort_carries_the_cia301_code_both_ways) {
  const CanFrame f = encode_sdo_abort(1, 0x2000, 0, sdo_abort::kObjectDoesNotExist);
  expect_frame(f, 0x581, {0x80, 0x00, 0x20, 0x00, 0x00, 0x00, 0x02, 0x06});
  const auto m = decode_sdo_response(f);
  ASSERT_TRUE(m.ok());
  EXPECT_EQ(m->command, SdoCommand::kAbort);
  EXPECT_EQ(m->abort_code, 0x06020000u);
  const CanFrame c = encode_sdo_abort(1, 0x6041, 1, sdo_abort::kSubindexDoesNotExist, false);
  expect_frame(c, 0x601, {0x80, 0x41, 0x60, 0x01, 0x11, 0x00, 0x09, 0x06});
  EXPECT_EQ(decode_sdo_request(c)->abort_code, 0x06090011u);
  EXPECT_STREQ(sdo_abort_description(0x06010002), "attempt to write a read only object");
  EXPECT_EQ(sdo_abort::kBadCommandSpecifier, 0x05040001u);
  EXPECT_EQ(sdo_abort::kLengthMismatch, 0x06070010u);
}

TEST(CanopenCodec, sdo_refuses_bad_command_specifier_with_a_reason) {
  // 0xE0 is no SDO specifier; 0x60 is a server specifier, not valid as a request.
  auto r = decode_sdo_request(make_frame(0x601, {0xE0, 0x40, 0x60, 0, 0, 0, 0, 0}));
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, DecodeErrorCode::kBadCommandSpecifier);
  EXPECT_NE(std::string(r.error().reason).find("command specifier"), std::string::npos);
  EXPECT_EQ(decode_sdo_request(make_frame(0x601, {0x60, 0x40, 0x60, 0, 0, 0, 0, 0})).error().code,
            DecodeErrorCode::kBadCommandSpecifier);
  EXPECT_EQ(decode_sdo_response(make_frame(0x581, {0x23, 0x40, 0x60, 0, 0, 0, 0, 0})).error().code,
            DecodeErrorCode::kBadCommandSpecifier);
  EXPECT_EQ(sdo_abort_code_for(DecodeErrorCode::kBadCommandSpecifier), sdo_abort::kBadCommandSpecifier);
}

TEST(CanopenCodec, sdo_refuses_segmented_transfer_wrong_dlc_and_wrong_cob) {
  EXPECT_EQ(decode_sdo_request(make_frame(0x601, {0x21, 0x00, 0x10, 0, 8, 0, 0, 0})).error().code,
            DecodeErrorCode::kUnsupportedTransfer);
  EXPECT_EQ(decode_sdo_response(make_frame(0x581, {0x41, 0x08, 0x10, 0, 8, 0, 0, 0})).error().code,
            DecodeErrorCode::kUnsupportedTransfer);
  EXPECT_EQ(decode_sdo_request(make_frame(0x601, {0x40, 0x41, 0x60, 0})).error().code, DecodeErrorCode::kWrongDlc);
  EXPECT_EQ(decode_sdo_request(make_frame(0x581, {0x40, 0x41, 0x60, 0, 0, 0, 0, 0})).error().code,
            DecodeErrorCode::kWrongCobId);
}

TEST(CanopenCodec, sdo_validation_refuses_unknown_index_subindex_readonly_and_length) {
  SdoMessage m;
  m.node_id = 1;
  m.command = SdoCommand::kUploadRequest;
  m.index = 0x2000;
  auto r = validate_sdo_request(m);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, DecodeErrorCode::kUnknownIndex);
  EXPECT_EQ(sdo_abort_code_for(r.error().code), sdo_abort::kObjectDoesNotExist);

  m.index = od::kStatusword;
  m.subindex = 1;
  EXPECT_EQ(sdo_abort_code_for(validate_sdo_request(m).error().code), sdo_abort::kSubindexDoesNotExist);

  m.subindex = 0;
  EXPECT_TRUE(validate_sdo_request(m).ok());
  m.command = SdoCommand::kDownloadRequest;
  m.value = SdoValue::u16(0);
  EXPECT_EQ(sdo_abort_code_for(validate_sdo_request(m).error().code), sdo_abort::kReadOnly);

  m.index = od::kProfileAcceleration;
  m.value = SdoValue::u16(100);  // object is u32
  EXPECT_EQ(sdo_abort_code_for(validate_sdo_request(m).error().code), sdo_abort::kLengthMismatch);
  m.value = SdoValue::u32(100);
  EXPECT_TRUE(validate_sdo_request(m).ok());

  // PDO communication: sub 2 (transmission type) is one byte, sub 1 (COB-ID) four.
  m.index = od::kTpdo1Communication;
  m.subindex = 2;
  m.value = SdoValue::u8(1);
  EXPECT_TRUE(validate_sdo_request(m).ok());
  m.subindex = 1;
  m.value = SdoValue::u32(0x181);
  EXPECT_TRUE(validate_sdo_request(m).ok());
  // Mapping count (sub 0) is writable for mapping objects.
  m.index = od::kTpdo1Mapping;
  m.subindex = 0;
  m.value = SdoValue::u8(2);
  EXPECT_TRUE(validate_sdo_request(m).ok());
}

TEST(CanopenCodec, rpdo1_is_controlword_then_target_velocity) {
  const CanFrame f = encode_rpdo1({1, 0x000F, -1000});
  expect_frame(f, 0x201, {0x0F, 0x00, 0x18, 0xFC, 0xFF, 0xFF});
  const auto m = decode_rpdo1(f);
  ASSERT_TRUE(m.ok());
  EXPECT_EQ(m->node_id, 1);
  EXPECT_EQ(m->controlword, 0x000F);
  EXPECT_EQ(m->target_velocity, -1000);
}

TEST(CanopenCodec, tpdo1_is_statusword_then_velocity_actual) {
  const CanFrame f = encode_tpdo1({2, 0x1637, 123456});
  expect_frame(f, 0x182, {0x37, 0x16, 0x40, 0xE2, 0x01, 0x00});
  const auto m = decode_tpdo1(f);
  ASSERT_TRUE(m.ok());
  EXPECT_EQ(m->node_id, 2);
  EXPECT_EQ(m->statusword, 0x1637);
  EXPECT_EQ(m->velocity_actual, 123456);
}

TEST(CanopenCodec, tpdo2_is_position_actual) {
  const CanFrame f = encode_tpdo2({1, -5});
  expect_frame(f, 0x281, {0xFB, 0xFF, 0xFF, 0xFF});
  const auto m = decode_tpdo2(f);
  ASSERT_TRUE(m.ok());
  EXPECT_EQ(m->position_actual, -5);
}

TEST(CanopenCodec, pdos_refuse_wrong_dlc_wrong_cob_and_rtr) {
  EXPECT_EQ(decode_tpdo1(make_frame(0x181, {0x37, 0x06, 0, 0})).error().code, DecodeErrorCode::kWrongDlc);
  EXPECT_EQ(decode_tpdo2(make_frame(0x281, {0, 0, 0, 0, 0, 0})).error().code, DecodeErrorCode::kWrongDlc);
  EXPECT_EQ(decode_rpdo1(make_frame(0x201, {0x0F, 0x00})).error().code, DecodeErrorCode::kWrongDlc);
  EXPECT_EQ(decode_tpdo1(make_frame(0x281, {0, 0, 0, 0, 0, 0})).error().code, DecodeErrorCode::kWrongCobId);
  CanFrame rtr = make_frame(0x181, {});
  rtr.is_rtr = true;
  EXPECT_EQ(decode_tpdo1(rtr).error().code, DecodeErrorCode::kNotADataFrame);
}

TEST(CanopenCodec, cob_ids_classify_by_predefined_connection_set) {
  EXPECT_EQ(classify_cob_id(0x000).kind, CobKind::kNmt);
  EXPECT_EQ(classify_cob_id(0x080).kind, CobKind::kSync);
  EXPECT_EQ(classify_cob_id(0x081).kind, CobKind::kEmcy);
  EXPECT_EQ(classify_cob_id(0x1FF).kind, CobKind::kTpdo1);
  EXPECT_EQ(classify_cob_id(0x1FF).node_id, 127);
  EXPECT_EQ(classify_cob_id(0x202).kind, CobKind::kRpdo1);
  EXPECT_EQ(classify_cob_id(0x282).kind, CobKind::kTpdo2);
  EXPECT_EQ(classify_cob_id(0x582).kind, CobKind::kSdoTx);
  EXPECT_EQ(classify_cob_id(0x602).kind, CobKind::kSdoRx);
  EXPECT_EQ(classify_cob_id(0x77F).kind, CobKind::kHeartbeat);
  EXPECT_EQ(classify_cob_id(0x700).kind, CobKind::kUnknown);  // node 0 does not exist
  EXPECT_EQ(classify_cob_id(0x7E5).kind, CobKind::kUnknown);  // LSS, not ours
}

TEST(CanopenCodec, pdo_mapping_entries_match_the_documented_layout) {
  EXPECT_EQ(od::kRpdo1MappingEntries[0], 0x60400010u);
  EXPECT_EQ(od::kRpdo1MappingEntries[1], 0x60FF0020u);
  EXPECT_EQ(od::kTpdo1MappingEntries[0], 0x60410010u);
  EXPECT_EQ(od::kTpdo1MappingEntries[1], 0x606C0020u);
  EXPECT_EQ(od::kTpdo2MappingEntries[0], 0x60640020u);
  EXPECT_STREQ(od::object_name(0x6085), "quick stop deceleration");
}


// Property over random frames: every decoder either refuses with a reason, or accepts a frame
// that its encoder reproduces bit for bit (so nothing is silently misread).
TEST(CanopenCodec, random_frames_are_refused_with_a_reason_or_reencode_identically) {
  std::mt19937 rng(42);
  int accepted = 0;
  for (int i = 0; i < 200000; ++i) {
    CanFrame f;
    f.id = rng() & 0x7FF;
    if (i % 4 == 0) f.id = (rng() % 4 == 0 ? 0x000 : 0x080) | (rng() & 0x7F);
    f.dlc = static_cast<std::uint8_t>(rng() % 9);
    for (std::size_t k = 0; k < f.dlc; ++k) f.data[k] = static_cast<std::uint8_t>(rng());
    if (i % 3 == 0 && f.dlc == 8) f.data[0] = static_cast<std::uint8_t>(0x23 + 4 * (rng() % 4));
    auto check = [&](const auto& r, auto reencode) {
      if (!r.ok()) {
        ASSERT_NE(r.error().reason, nullptr);
        ASSERT_GT(std::string(r.error().reason).size(), 5u);
        return;
      }
      ++accepted;
      ASSERT_TRUE(same_wire_content(reencode(*r), f)) << std::hex << f.id;
    };
    check(decode_nmt(f), [](const NmtMessage& m) { return encode_nmt(m); });
    check(decode_sync(f), [](const SyncMessage& m) { return encode_sync(m); });
    check(decode_heartbeat(f), [&](const HeartbeatMessage& m) {
      CanFrame e = encode_heartbeat(m);
      e.data[0] = f.data[0];  // the toggle bit (bit 7) is ignored on decode
      return e;
    });
    check(decode_emcy(f), [](const EmcyMessage& m) { return encode_emcy(m); });
    check(decode_rpdo1(f), [](const Rpdo1& m) { return encode_rpdo1(m); });
    check(decode_tpdo1(f), [](const Tpdo1& m) { return encode_tpdo1(m); });
    check(decode_tpdo2(f), [](const Tpdo2& m) { return encode_tpdo2(m); });
    // SDO: expedited payload bytes beyond the indicated size and request padding are "don't care".
    const auto req = decode_sdo_request(f);
    if (req.ok() && req->command == SdoCommand::kAbort) {
      ASSERT_TRUE(same_wire_content(encode_sdo_abort(req->node_id, req->index, req->subindex, req->abort_code, false), f));
    } else if (!req.ok()) {
      ASSERT_GT(std::string(req.error().reason).size(), 5u);
    }
    const auto rsp = decode_sdo_response(f);
    if (!rsp.ok()) {
      ASSERT_GT(std::string(rsp.error().reason).size(), 5u);
    }
  }
  EXPECT_GT(accepted, 100);
}

}  // namespace
}  // namespace proxbase::firmware_if

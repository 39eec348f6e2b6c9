// PdoLayout (pdo_layout.hpp): the PDO layout as data, its text form (drives.<side>.rpdo_layout /
// tpdo_layout), its validation, and the layout-driven encode/decode the master and the simulator
// share (canopen_codec.hpp).
#include <gtest/gtest.h>

#include <string>

#include "proxbase/firmware_if/canopen_codec.hpp"
#include "proxbase/firmware_if/pdo_layout.hpp"

namespace proxbase::firmware_if {
namespace {

PdoLayout layout(const char* rpdo, const char* tpdo) {
  PdoLayout l;
  EXPECT_EQ(parse_pdo_set(rpdo, l.rpdo), "") << rpdo;
  EXPECT_EQ(parse_pdo_set(tpdo, l.tpdo), "") << tpdo;
  return l;
}

std::string tpdo_problem(const char* text) {
  PdoSet s;
  std::string e = parse_pdo_set(text, s);
  return e.empty() ? validate_pdo_set(s, PdoDirection::kTpdo) : e;
}
std::string rpdo_problem(const char* text) {
  PdoSet s;
  std::string e = parse_pdo_set(text, s);
  return e.empty() ? validate_pdo_set(s, PdoDirection::kRpdo) : e;
}

TEST(PdoLayout, the_default_is_todays_wire_table_and_its_frames_are_the_fixed_codecs) {
  const PdoLayout d = PdoLayout::defaults();
  EXPECT_EQ(format_pdo_set(d.rpdo), "1: 0x6040 0x60FF");
  EXPECT_EQ(format_pdo_set(d.tpdo), "1: 0x6041 0x606C; 2: 0x6064");
  EXPECT_EQ(d, layout("1: 0x6040 0x60FF", "1: 0x6041 0x606C; 2: 0x6064"));
  EXPECT_EQ(validate_pdo_layout(d), "");
  EXPECT_EQ(d.rpdo.pdo[0].entries[0].mapping_value(), od::kRpdo1MappingEntries[0]);
  EXPECT_EQ(d.tpdo.pdo[1].entries[0].mapping_value(), od::kTpdo2MappingEntries[0]);
  PdoPlan p;
  ASSERT_TRUE(resolve_pdo_plan(d, p));
  EXPECT_EQ(p.command_rpdo, 1);
  EXPECT_EQ(p.feedback_tpdo, 1);
  EXPECT_EQ(p.position_tpdo, 2);
  const CanFrame a = encode_command_rpdo(p, {5, 0x010F, -1234});
  const CanFrame b = encode_rpdo1({5, 0x010F, -1234});
  EXPECT_EQ(a.id, b.id);
  ASSERT_EQ(a.dlc, b.dlc);
  EXPECT_EQ(a.data, b.data);
  const auto t1 = decode_feedback_tpdo(p, encode_tpdo1({5, 0x0637, -42}));
  ASSERT_TRUE(t1.ok()) << t1.error().reason;
  EXPECT_TRUE(t1->has_status_velocity);
  EXPECT_FALSE(t1->has_position);
  EXPECT_EQ(t1->statusword, 0x0637);
  EXPECT_EQ(t1->velocity_actual, -42);
  const auto t2 = decode_feedback_tpdo(p, encode_tpdo2({5, -7}));
  ASSERT_TRUE(t2.ok());
  EXPECT_TRUE(t2->has_position);
  EXPECT_EQ(t2->position_actual, -7);
}

TEST(PdoLayout, text_takes_sub_index_and_bit_length_and_formats_back) {
  PdoSet s;
  ASSERT_EQ(parse_pdo_set(" 1: 0x6041 0x2010:2/16 0x606C ; 3:0x6064 ", s), "");
  EXPECT_EQ(s.pdo[0].count, 3);
  EXPECT_EQ(s.pdo[0].entries[1], (PdoEntry{0x2010, 2, 16}));
  EXPECT_EQ(s.pdo[0].entries[2], (PdoEntry{od::kVelocityActualValue, 0, 32})) << "bits from the dictionary";
  EXPECT_EQ(s.pdo[1].count, 0);
  EXPECT_EQ(s.pdo[2].count, 1);
  EXPECT_EQ(format_pdo_set(s), "1: 0x6041 0x2010:2/16 0x606C; 3: 0x6064");
  EXPECT_EQ(describe_pdo_map(s.pdo[0]), "0x6041:00/16 0x2010:02/16 0x606c:00/32");
  EXPECT_EQ(validate_pdo_set(s, PdoDirection::kTpdo), "");
}

TEST(PdoLayout, a_layout_that_cannot_work_is_refused_with_the_reason) {
  EXPECT_NE(rpdo_problem("1: 0x6040").find("0x60FF (target velocity) must be mapped exactly once"), std::string::npos);
  EXPECT_NE(rpdo_problem("1: 0x6040; 2: 0x60FF").find("same RPDO"), std::string::npos);
  EXPECT_NE(rpdo_problem("1: 0x6040 0x6060 0x60FF").find("RPDO1: 0x6060 (modes of operation): an RPDO may carry only"),
            std::string::npos) << rpdo_problem("1: 0x6040 0x6060 0x60FF");
  EXPECT_NE(rpdo_problem("1: 0x6040 0x60FF 0x6040").find("0x6040 (controlword) must be mapped exactly once"),
            std::string::npos);
  EXPECT_NE(tpdo_problem("1: 0x6041; 2: 0x606C 0x6064").find("same TPDO"), std::string::npos);
  EXPECT_NE(tpdo_problem("1: 0x6041 0x606C").find("0x6064 (position actual) must be mapped exactly once"),
            std::string::npos);
  EXPECT_NE(tpdo_problem("1: 0x6041/32 0x606C; 2: 0x6064").find("bit length differs from the object dictionary's size"),
            std::string::npos);
  EXPECT_NE(tpdo_problem("1: 0x6041 0x606C 0x6064 0x2000/32").find("112 bits, a PDO holds at most 64"),
            std::string::npos) << tpdo_problem("1: 0x6041 0x606C 0x6064 0x2000/32");
  EXPECT_NE(tpdo_problem("1: 0x6041 0x606C 0x2000; 2: 0x6064").find("does not know this object: give its bit length"),
            std::string::npos);
  EXPECT_NE(tpdo_problem("5: 0x6041").find("1..4"), std::string::npos);
  EXPECT_NE(tpdo_problem("0x6041 0x606C").find("expected 'N: 0xIIII"), std::string::npos);
  EXPECT_NE(tpdo_problem("1: 0x6041 0x606C 0x2000/12; 2: 0x6064").find("8, 16, 24 or 32"), std::string::npos);
  EXPECT_NE(tpdo_problem("").find("empty layout"), std::string::npos);
  PdoPlan p;
  EXPECT_FALSE(resolve_pdo_plan(layout("1: 0x6040 0x60FF", "1: 0x6041; 2: 0x606C 0x6064"), p));
}

// Another maker's fixed mapping: the command on RPDO2, TPDO1 with the modes of operation
// display between statusword and velocity, position on TPDO3, a maker's object skipped.
TEST(PdoLayout, another_makers_layout_puts_the_command_on_rpdo2_and_skips_objects_the_master_does_not_use) {
  const PdoLayout l = layout("2: 0x60FF 0x6040", "1: 0x6041 0x6061 0x606C; 3: 0x2010/16 0x6064");
  PdoPlan p;
  ASSERT_TRUE(resolve_pdo_plan(l, p));
  EXPECT_EQ(p.command_rpdo, 2);
  EXPECT_EQ(p.feedback_tpdo, 1);
  EXPECT_EQ(p.position_tpdo, 3);
  EXPECT_EQ(p.tpdo_dlc[0], 7);
  EXPECT_EQ(p.tpdo_dlc[2], 6);

  const CanFrame cmd = encode_command_rpdo(p, {3, 0x000F, 0x01020304});
  EXPECT_EQ(cmd.id, 0x303u) << "RPDO2 of node 3";
  ASSERT_EQ(cmd.dlc, 6);
  EXPECT_EQ(cmd.data[0], 0x04) << "target velocity first, as mapped";
  EXPECT_EQ(cmd.data[4], 0x0F);
  const auto back = decode_command_rpdo(p, cmd);
  ASSERT_TRUE(back.ok());
  EXPECT_EQ(back->controlword, 0x000F);
  EXPECT_EQ(back->target_velocity, 0x01020304);
  EXPECT_FALSE(decode_command_rpdo(p, encode_rpdo1({3, 0x000F, 0})).ok()) << "RPDO1 is not the layout's";

  // The drive side packs its mapping objects' values with the same codec.
  const std::uint32_t tpdo1_values[] = {0x0637, 3, static_cast<std::uint32_t>(-1000)};
  const CanFrame t1 = encode_pdo(pdo_cob_id(PdoDirection::kTpdo, 1, 3), l.tpdo.pdo[0], tpdo1_values);
  EXPECT_EQ(t1.id, 0x183u);
  ASSERT_EQ(t1.dlc, 7);
  EXPECT_EQ(t1.data[2], 3) << "0x6061 between statusword and velocity";
  const auto f1 = decode_feedback_tpdo(p, t1);
  ASSERT_TRUE(f1.ok()) << f1.error().reason;
  EXPECT_TRUE(f1->has_status_velocity);
  EXPECT_EQ(f1->statusword, 0x0637);
  EXPECT_EQ(f1->velocity_actual, -1000);
  const std::uint32_t tpdo3_values[] = {0xBEEF, static_cast<std::uint32_t>(-123456)};
  const auto f3 = decode_feedback_tpdo(p, encode_pdo(pdo_cob_id(PdoDirection::kTpdo, 3, 3), l.tpdo.pdo[2], tpdo3_values));
  ASSERT_TRUE(f3.ok());
  EXPECT_FALSE(f3->has_status_velocity);
  EXPECT_TRUE(f3->has_position);
  EXPECT_EQ(f3->position_actual, -123456);
  EXPECT_EQ(encode_feedback_tpdo(l, 3, 3, 0, 0, -123456).data[2], 0xC0) << "position after the skipped 2 bytes";

  // A TPDO of the layout with another length is malformed; a PDO outside the layout is not ours.
  CanFrame short_tpdo1 = t1;
  short_tpdo1.dlc = 6;
  EXPECT_EQ(decode_feedback_tpdo(p, short_tpdo1).error().code, DecodeErrorCode::kWrongDlc);
  EXPECT_EQ(decode_feedback_tpdo(p, encode_tpdo2({3, 1})).error().code, DecodeErrorCode::kWrongCobId);
  const auto values = decode_pdo(l.tpdo.pdo[0], t1);
  ASSERT_TRUE(values.ok());
  EXPECT_EQ(values->raw[1], 3u);
  EXPECT_FALSE(decode_pdo(l.tpdo.pdo[0], short_tpdo1).ok());
}

}  // namespace
}  // namespace proxbase::firmware_if

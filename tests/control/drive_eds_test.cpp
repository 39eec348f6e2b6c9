// `proxbase drives import`: the drive data read from an EDS / DCF (control/drive_eds.hpp), and
// the fragment it writes loads as robot.yaml drive data.
#include "proxbase/control/drive_eds.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>

#include "proxbase/control/config.hpp"

namespace proxbase::control {
namespace {

std::string write_file(const std::string& name, const std::string& text) {
  const auto p = std::filesystem::temp_directory_path() / (name + "_" + std::to_string(::getpid()));
  std::ofstream(p) << text;
  return p.string();
}

// The parts of a maker's EDS that matter here (CiA 306 layout, other sections elided).
constexpr const char* kEds = R"(; an EDS as a drive maker ships it
[FileInfo]
FileName=acme_wheel.eds
EDSVersion=4.0

[DeviceInfo]
VendorName=ACME Motion
VendorNumber=0x000001AB
ProductName=WheelDrive 24
ProductNumber=0x00000099

[1000]
ParameterName=Device type
ObjectType=0x7
DataType=0x0007
AccessType=ro
DefaultValue=0x00020192

[1018]
ParameterName=Identity object
ObjectType=0x9
SubNumber=5

[1018sub1]
ParameterName=Vendor-ID
DataType=0x0007
AccessType=ro
DefaultValue=0x000001AB

[1018Sub2]
ParameterName=Product code
DataType=0x0007
AccessType=ro
DefaultValue=4660

[1600sub1]
ParameterName=RPDO1 mapping entry 1
AccessType=rw
DefaultValue=0x60400010

[1A00sub1]
ParameterName=TPDO1 mapping entry 1
AccessType=rw
DefaultValue=0x60410010

[1A01sub1]
ParameterName=TPDO2 mapping entry 1
AccessType=rw
DefaultValue=0x60640020
)";

TEST(DriveEds, reads_device_type_vendor_and_product_and_says_which_objects) {
  const EdsDriveData d = read_drive_eds(write_file("acme.eds", kEds));
  EXPECT_EQ(d.device_type, 0x00020192u);
  EXPECT_EQ(d.vendor_id, 0x000001ABu);
  EXPECT_EQ(d.product_code, 4660u) << "decimal too; section names in any case";
  EXPECT_EQ(d.pdo_mapping, "write");
  EXPECT_EQ(d.vendor_name, "ACME Motion");
  ASSERT_GE(d.read.size(), 3u);
  EXPECT_EQ(d.read[0], "[1000] DefaultValue = 0x00020192");
  EXPECT_EQ(d.read[1], "[1018sub1] DefaultValue = 0x000001AB");
  EXPECT_EQ(d.read[2], "[1018sub2] DefaultValue = 0x00001234");
  EXPECT_TRUE(d.missing.empty());
}

TEST(DriveEds, a_fixed_mapping_gives_pdo_mapping_verify) {
  std::string eds = kEds;
  eds.replace(eds.find("AccessType=rw\nDefaultValue=0x60410010"), 13, "AccessType=const");
  EXPECT_EQ(read_drive_eds(write_file("fixed.eds", eds)).pdo_mapping, "verify");
}

// A drive of another maker whose mapping is fixed: the layout keys come from the mapping objects.
constexpr const char* kFixedMappingEds = R"([DeviceInfo]
VendorNumber=0x00000077
ProductNumber=0x00000011
[1000]
DefaultValue=0x00020192
[1600sub0]
DefaultValue=1
[1600sub1]
AccessType=const
DefaultValue=0x60400010
[1601sub0]
DefaultValue=2
[1601sub1]
AccessType=const
DefaultValue=0x60400010
[1601sub2]
AccessType=const
DefaultValue=0x60FF0020
[1A00sub0]
DefaultValue=3
[1A00sub1]
AccessType=const
DefaultValue=0x60410010
[1A00sub2]
DefaultValue=0x60610008
[1A00sub3]
DefaultValue=0x606C0020
[1A01sub1]
AccessType=const
DefaultValue=0x60770010
[1A02sub0]
DefaultValue=0x1
[1A02sub1]
AccessType=const
DefaultValue=0x60640020
)";

TEST(DriveEds, a_fixed_mapping_gives_the_layout_keys_from_the_mapping_objects) {
  const EdsDriveData d = read_drive_eds(write_file("fixed_layout.eds", kFixedMappingEds));
  EXPECT_EQ(d.pdo_mapping, "verify");
  EXPECT_EQ(d.rpdo_layout, "2: 0x6040 0x60FF") << "RPDO1 maps the controlword alone";
  EXPECT_EQ(d.tpdo_layout, "1: 0x6041 0x6061 0x606C; 3: 0x6064") << "TPDO2 (0x6077 torque) is not needed";
  EXPECT_NE(std::find(d.read.begin(), d.read.end(), "[1A00sub2] DefaultValue = 0x60610008"), d.read.end());
  const RobotConfig c = parse_robot_config(drive_data_yaml(d, {"left"}, "fixed_layout.eds"));
  firmware_if::PdoPlan p;
  ASSERT_TRUE(firmware_if::resolve_pdo_plan(c.left.pdo_layout, p));
  EXPECT_EQ(p.command_rpdo, 2);
  EXPECT_EQ(p.position_tpdo, 3);
  EXPECT_EQ(c.left.pdo_mapping, "verify");
}

TEST(DriveEds, a_fixed_mapping_without_the_needed_objects_keeps_the_default_and_says_so) {
  std::string eds = kFixedMappingEds;
  eds.replace(eds.find("DefaultValue=0x606C0020"), 23, "DefaultValue=0x60630020");
  const EdsDriveData d = read_drive_eds(write_file("no_velocity.eds", eds));
  EXPECT_EQ(d.tpdo_layout, "1: 0x6041 0x606C; 2: 0x6064");
  bool said = false;
  for (const auto& m : d.missing) said = said || m.find("a fixed TPDO mapping (0x1A00..0x1A03) usable as tpdo_layout") != std::string::npos;
  EXPECT_TRUE(said);
}

TEST(DriveEds, a_dcf_parameter_value_wins_and_device_info_fills_a_missing_identity) {
  const std::string dcf = "[DeviceInfo]\nVendorNumber=0x00000042\nProductNumber=7\n"
                          "[1000]\nDefaultValue=0x00000192\nParameterValue=0x00020192\n";
  const EdsDriveData d = read_drive_eds(write_file("drive.dcf", dcf));
  EXPECT_EQ(d.device_type, 0x00020192u);
  EXPECT_EQ(d.vendor_id, 0x42u);
  EXPECT_EQ(d.product_code, 7u);
  EXPECT_EQ(d.read[0], "[1000] ParameterValue = 0x00020192");
  EXPECT_EQ(d.read[1], "[DeviceInfo] VendorNumber = 0x00000042");
  EXPECT_EQ(d.missing.size(), 3u) << "the three mapping AccessTypes";
}

TEST(DriveEds, a_value_that_is_no_number_and_a_missing_file_name_the_file) {
  const std::string bad = write_file("bad.eds", "[1000]\nDefaultValue=$NODEID+0x80\n");
  try {
    read_drive_eds(bad);
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(bad + ": [1000] DefaultValue = '$NODEID+0x80'"), std::string::npos) << e.what();
  }
  EXPECT_THROW(read_drive_eds("/nonexistent/drive.eds"), std::runtime_error);
}

TEST(DriveEds, the_fragment_loads_as_the_drive_data_of_robot_yaml) {
  const EdsDriveData d = read_drive_eds(write_file("acme2.eds", kEds));
  const RobotConfig c = parse_robot_config(drive_data_yaml(d, {"left", "right"}, "acme.eds"));
  for (const WheelDriveConfig* w : {&c.left, &c.right}) {
    EXPECT_EQ(w->device_type, 0x00020192u);
    EXPECT_EQ(w->vendor_id, 0x1ABu);
    EXPECT_EQ(w->product_code, 0x1234u);
    EXPECT_EQ(w->pdo_mapping, "write");
  }
}

}  // namespace
}  // namespace proxbase::control

// The drive data of robot.yaml (drives.<side>.device_type / vendor_id / product_code /
// pdo_mapping, config/README.md) read from a drive's EDS or DCF (CiA 306, INI format), for
// `proxbase drives import FILE.eds`. Non-RT (Boost.PropertyTree's INI parser, exceptions).
//
// What it reads, and nothing else:
//   [1000]      DefaultValue                  -> device_type  (0x1000 device type)
//   [1018sub1]  DefaultValue                  -> vendor_id    (0x1018 sub 1)
//   [1018sub2]  DefaultValue                  -> product_code (0x1018 sub 2)
//   [DeviceInfo] VendorNumber / ProductNumber -> the same, where the 0x1018 sections lack a value
//   [DeviceInfo] VendorName / ProductName     -> a comment
//   [1600sub1] .. [1603sub1], [1A00sub1] .. [1A03sub1] AccessType (where present; [1600sub1],
//               [1A00sub1], [1A01sub1] are reported missing): ro or const on any (a fixed
//               mapping)                      -> pdo_mapping: verify, else write
//   with verify only (a fixed mapping is what the drive will have): the mapping objects
//   [1600sub0] .. [1603sub8] and [1A00sub0] .. [1A03sub8] DefaultValue (ParameterValue first;
//   sub0 = number of entries, else the leading non-zero entries)
//                                             -> rpdo_layout: the first RPDO mapping exactly
//                                                0x6040 + 0x60FF;
//                                                tpdo_layout: the first TPDO with 0x6041 and
//                                                0x606C (its other objects kept, skipped by the
//                                                master) and the first with 0x6064
//   with write, the layout keys are today's default (the master writes the mapping).
// In a DCF, ParameterValue (the configured value) is taken before DefaultValue. Section names
// are matched case-insensitively; numbers may be decimal, 0x-hex or 0-octal (CiA 306).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace proxbase::control {

struct EdsDriveData {
  std::uint32_t device_type = 0;   // 0: the file has none (then not checked)
  std::uint32_t vendor_id = 0;
  std::uint32_t product_code = 0;
  std::string pdo_mapping = "write";
  std::string rpdo_layout = "1: 0x6040 0x60FF";             // drives.<side>.rpdo_layout
  std::string tpdo_layout = "1: 0x6041 0x606C; 2: 0x6064";  // drives.<side>.tpdo_layout
  std::string vendor_name;
  std::string product_name;
  std::vector<std::string> read;     // "[1000] DefaultValue = 0x00020192", one per value used
  std::vector<std::string> missing;  // what the file did not have
};

// Throws std::runtime_error naming the file (unreadable, not INI, a value that is not a number).
EdsDriveData read_drive_eds(const std::string& path);

// The robot.yaml fragment for `sides` ("left", "right"), with a comment naming the file.
std::string drive_data_yaml(const EdsDriveData& data, const std::vector<std::string>& sides,
                            const std::string& source);

}  // namespace proxbase::control

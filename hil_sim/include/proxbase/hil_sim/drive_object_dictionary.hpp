// The simulated drive's object dictionary: exactly the objects of firmware_if's od::kObjects
// (docs/design.md §4), each sub-index a little-endian value of at most 4 bytes. SDO access goes through
// read()/write(), which return the CiA 301 abort code on refusal; the drive model itself uses
// the typed get/set accessors, which bypass the access checks (a drive updates its own
// read-only objects such as the statusword).
#pragma once

#include <cstdint>
#include <map>
#include <optional>

#include <proxbase/firmware_if/canopen_codec.hpp>

namespace proxbase::hil_sim {

// Either the value read or the abort code.
struct SdoReadResult {
  std::uint32_t abort_code = 0;  // 0 = success (firmware_if::sdo_abort codes otherwise)
  firmware_if::SdoValue value;
};

class DriveObjectDictionary {
 public:
  DriveObjectDictionary();

  // Restores every object to its power-on default (NMT reset node).
  void reset_all();
  // Restores the communication objects 0x1000..0x1FFF (NMT reset communication).
  void reset_communication();

  // SDO-side access with CiA 301 checks. size 0 = "size not indicated" (expedited, s = 0).
  SdoReadResult read(std::uint16_t index, std::uint8_t sub) const;
  // Returns 0 or the abort code. Value-range checks that depend on the drive (e.g. mode of
  // operation) are done by the drive before calling this.
  std::uint32_t write(std::uint16_t index, std::uint8_t sub, std::uint32_t raw, std::uint8_t size);

  // Size in bytes of (index, sub), 0 when it does not exist.
  std::uint8_t size_of(std::uint16_t index, std::uint8_t sub) const;
  bool is_mappable(std::uint16_t index, std::uint8_t sub) const;

  // Drive-internal typed access (no access checks).
  std::uint32_t get_u32(std::uint16_t index, std::uint8_t sub = 0) const;
  std::int32_t get_i32(std::uint16_t index, std::uint8_t sub = 0) const;
  std::uint16_t get_u16(std::uint16_t index, std::uint8_t sub = 0) const;
  std::int16_t get_i16(std::uint16_t index, std::uint8_t sub = 0) const;
  std::int8_t get_i8(std::uint16_t index, std::uint8_t sub = 0) const;
  std::uint8_t get_u8(std::uint16_t index, std::uint8_t sub = 0) const;
  void set_raw(std::uint16_t index, std::uint8_t sub, std::uint32_t raw);

  // Makes (index, sub) read-only or writable over SDO (a drive with a fixed PDO mapping).
  void set_writable(std::uint16_t index, std::uint8_t sub, bool writable);

  // Power-on value of (index, sub); used to build defaults and by tests.
  void set_default(std::uint16_t index, std::uint8_t sub, std::uint32_t raw);

 private:
  struct Entry {
    std::uint32_t value = 0;
    std::uint32_t default_value = 0;
    std::uint8_t size = 0;
    bool writable = false;
  };
  static std::uint32_t key(std::uint16_t index, std::uint8_t sub) {
    return (static_cast<std::uint32_t>(index) << 8) | sub;
  }
  const Entry* find(std::uint16_t index, std::uint8_t sub) const;
  Entry* find(std::uint16_t index, std::uint8_t sub);

  std::map<std::uint32_t, Entry> entries_;
};

}  // namespace proxbase::hil_sim

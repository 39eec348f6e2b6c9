#include "proxbase/hil_sim/drive_object_dictionary.hpp"

#include <proxbase/firmware_if/object_dictionary.hpp>

namespace proxbase::hil_sim {

namespace od = firmware_if::od;
namespace sdo_abort = firmware_if::sdo_abort;

namespace {
bool is_pdo_mapping(std::uint16_t index) {
  return (index >= od::kRpdoMappingBase && index < od::kRpdoMappingBase + 0x200) ||
         (index >= od::kTpdoMappingBase && index < od::kTpdoMappingBase + 0x200);
}
}  // namespace

DriveObjectDictionary::DriveObjectDictionary() {
  for (const od::ObjectInfo& o : od::kObjects) {
    for (unsigned sub = 0; sub <= o.max_subindex; ++sub) {
      const auto s = static_cast<std::uint8_t>(sub);
      Entry e;
      e.size = od::sub_size(o, s);
      e.writable = o.access == od::Access::kReadWrite;
      // Sub 0 of a record is its entry count: writable only for PDO mappings (CiA 301 uses a
      // write of 0 / n there to disable and re-enable a mapping).
      if (o.max_subindex > 0 && sub == 0) {
        e.writable = is_pdo_mapping(o.index);
        e.value = e.default_value = o.max_subindex;
      }
      entries_[key(o.index, s)] = e;
    }
  }
}

void DriveObjectDictionary::reset_all() {
  for (auto& [k, e] : entries_) e.value = e.default_value;
}

void DriveObjectDictionary::reset_communication() {
  for (auto& [k, e] : entries_) {
    if ((k >> 8) >= 0x1000 && (k >> 8) < 0x2000) e.value = e.default_value;
  }
}

const DriveObjectDictionary::Entry* DriveObjectDictionary::find(std::uint16_t index,
                                                                std::uint8_t sub) const {
  auto it = entries_.find(key(index, sub));
  return it == entries_.end() ? nullptr : &it->second;
}

DriveObjectDictionary::Entry* DriveObjectDictionary::find(std::uint16_t index, std::uint8_t sub) {
  auto it = entries_.find(key(index, sub));
  return it == entries_.end() ? nullptr : &it->second;
}

SdoReadResult DriveObjectDictionary::read(std::uint16_t index, std::uint8_t sub) const {
  const Entry* e = find(index, sub);
  if (e == nullptr) {
    return {od::find_object(index) == nullptr ? sdo_abort::kObjectDoesNotExist
                                              : sdo_abort::kSubindexDoesNotExist,
            {}};
  }
  return {0, firmware_if::SdoValue::raw_bytes(e->value, e->size)};
}

std::uint32_t DriveObjectDictionary::write(std::uint16_t index, std::uint8_t sub,
                                           std::uint32_t raw, std::uint8_t size) {
  Entry* e = find(index, sub);
  if (e == nullptr) {
    return od::find_object(index) == nullptr ? sdo_abort::kObjectDoesNotExist
                                             : sdo_abort::kSubindexDoesNotExist;
  }
  if (!e->writable) return sdo_abort::kReadOnly;
  if (size != 0 && size != e->size) return sdo_abort::kLengthMismatch;
  const std::uint32_t mask = e->size >= 4 ? 0xFFFFFFFFu : ((1u << (8 * e->size)) - 1u);
  e->value = raw & mask;
  return 0;
}

std::uint8_t DriveObjectDictionary::size_of(std::uint16_t index, std::uint8_t sub) const {
  const Entry* e = find(index, sub);
  return e == nullptr ? 0 : e->size;
}

bool DriveObjectDictionary::is_mappable(std::uint16_t index, std::uint8_t sub) const {
  // Process data only: the CiA 402 objects (0x6000 range), never communication objects.
  return sub == 0 && index >= 0x6000 && find(index, sub) != nullptr;
}

std::uint32_t DriveObjectDictionary::get_u32(std::uint16_t index, std::uint8_t sub) const {
  const Entry* e = find(index, sub);
  return e == nullptr ? 0 : e->value;
}
std::int32_t DriveObjectDictionary::get_i32(std::uint16_t index, std::uint8_t sub) const {
  return static_cast<std::int32_t>(get_u32(index, sub));
}
std::uint16_t DriveObjectDictionary::get_u16(std::uint16_t index, std::uint8_t sub) const {
  return static_cast<std::uint16_t>(get_u32(index, sub));
}
std::int16_t DriveObjectDictionary::get_i16(std::uint16_t index, std::uint8_t sub) const {
  return static_cast<std::int16_t>(get_u16(index, sub));
}
std::int8_t DriveObjectDictionary::get_i8(std::uint16_t index, std::uint8_t sub) const {
  return static_cast<std::int8_t>(get_u8(index, sub));
}
std::uint8_t DriveObjectDictionary::get_u8(std::uint16_t index, std::uint8_t sub) const {
  return static_cast<std::uint8_t>(get_u32(index, sub));
}

void DriveObjectDictionary::set_raw(std::uint16_t index, std::uint8_t sub, std::uint32_t raw) {
  Entry* e = find(index, sub);
  if (e == nullptr) return;
  const std::uint32_t mask = e->size >= 4 ? 0xFFFFFFFFu : ((1u << (8 * e->size)) - 1u);
  e->value = raw & mask;
}

void DriveObjectDictionary::set_writable(std::uint16_t index, std::uint8_t sub, bool writable) {
  if (Entry* e = find(index, sub); e != nullptr) e->writable = writable;
}

void DriveObjectDictionary::set_default(std::uint16_t index, std::uint8_t sub, std::uint32_t raw) {
  Entry* e = find(index, sub);
  if (e == nullptr) return;
  const std::uint32_t mask = e->size >= 4 ? 0xFFFFFFFFu : ((1u << (8 * e->size)) - 1u);
  e->default_value = e->value = raw & mask;
}

}  // namespace proxbase::hil_sim

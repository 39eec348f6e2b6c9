// libFuzzer harness: Cia402Drive's RT half (handle_frame() with arbitrary frames, interleaved with
// the controller's requests and make_rpdo()), the way the loop drives it every cycle.
// Input: records of 12 bytes (a short tail is zero-padded):
//   [0] low nibble: the request after the frame (see apply()); high nibble: ms the clock advances
//   [1] low nibble: CANopen function code (id bits 7..10); bit 4 RTR, bit 5 error, bit 6 extended
//   [2] node id (low 7 bits; the drive is node 1)   [3] dlc (mod 9)   [4..11] data
// Oracles (the driver's safety contract, cia402_drive.hpp): the RPDO is always a valid RPDO1 of
// this node; a non-zero target velocity goes out only in Operation Enabled under an enable
// request and never while a quick stop is latched; feedback stays finite.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>

#include "fuzz_check.hpp"
#include "proxbase/firmware_if/cia402_drive.hpp"

namespace fw = proxbase::firmware_if;

namespace {

constexpr std::size_t kRecord = 12;

void apply(fw::Cia402Drive& drive, int request, const std::uint8_t* r) {
  switch (request) {
    case 8: {
      const auto v = static_cast<std::int16_t>(r[4] | (r[5] << 8));
      drive.set_target_velocity(static_cast<double>(v) / 1000.0);  // +-32.8 m/s: clamped
      break;
    }
    case 9:
      drive.set_target_velocity(std::nan(""));
      break;
    case 10:
      drive.request_halt((r[4] & 1) != 0);
      break;
    case 11:
      drive.request_quick_stop();
      break;
    case 12:
      drive.request_enable();
      break;
    case 13:
      drive.request_disable();
      break;
    case 14:
      drive.request_fault_reset();
      break;
    default:
      break;  // 0..7, 15: the frame only
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  fw::Cia402DriveConfig config;  // node 1, default wheel geometry
  fw::Cia402Drive drive(config);
  std::int64_t now_ns = 1'000'000'000;
  for (std::size_t off = 0; off < size; off += kRecord) {
    std::uint8_t r[kRecord] = {};
    std::memcpy(r, data + off, size - off < kRecord ? size - off : kRecord);
    now_ns += static_cast<std::int64_t>(r[0] >> 4) * 1'000'000;
    fw::CanFrame f;
    f.is_rtr = (r[1] & 0x10) != 0;
    f.is_error_frame = (r[1] & 0x20) != 0;
    f.is_extended = (r[1] & 0x40) != 0;
    f.id = (static_cast<std::uint32_t>(r[1] & 0x0F) << 7) | (r[2] & 0x7Fu);
    f.dlc = static_cast<std::uint8_t>(r[3] % (fw::kCanMaxDlc + 1));
    for (std::size_t i = 0; i < f.dlc; ++i) f.data[i] = r[4 + i];
    (void)drive.handle_frame(f, now_ns);
    apply(drive, r[0] & 0x0F, r);

    fw::CanFrame rpdo;
    drive.make_rpdo(rpdo);
    const auto m = fw::decode_rpdo1(rpdo);
    FUZZ_CHECK(m.ok(), "make_rpdo produced a frame that is not an RPDO1");
    FUZZ_CHECK(m->node_id == config.node_id, "RPDO1 for another node");
    FUZZ_CHECK(m->controlword == drive.last_controlword(),
               "last_controlword() differs from the RPDO");
    if (m->target_velocity != 0) {
      FUZZ_CHECK(drive.state() == fw::Cia402State::kOperationEnabled,
                 "non-zero target velocity outside Operation Enabled");
      FUZZ_CHECK(drive.enable_requested(), "non-zero target velocity without an enable request");
      FUZZ_CHECK(!drive.quick_stop_latched(), "non-zero target velocity with a quick stop latched");
    }
    FUZZ_CHECK(std::isfinite(drive.velocity_mps()), "velocity not finite");
    FUZZ_CHECK(std::isfinite(drive.position_m()), "position not finite");
    FUZZ_CHECK(std::isfinite(drive.commanded_velocity_mps()) &&
                   std::fabs(drive.commanded_velocity_mps()) <= config.max_velocity_mps,
               "commanded velocity outside +-max_velocity_mps");
    (void)drive.heartbeat_lost(now_ns);
    (void)drive.feedback_age_ns(now_ns);
    (void)fw::to_string(drive.state());
  }
  return 0;
}

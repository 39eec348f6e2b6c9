// CanBus: the transport the CANopen master and the simulated drives talk through. Implemented by
// SocketCanBus (real SocketCAN, socket_can_bus.hpp) and InProcessBus (lock-free rings for host
// tests and benchmarks, in_process_bus.hpp).
#pragma once

#include <chrono>
#include <cstdint>
#include <span>

#include "proxbase/firmware_if/can_frame.hpp"

namespace proxbase::firmware_if {

enum class BusState : std::uint8_t {
  kOk,            // error active
  kErrorWarning,  // a controller error counter passed 96
  kErrorPassive,  // passed 127: the controller no longer sends active error flags
  kBusOff,        // passed 255: the controller has left the bus until restarted
  kDown,          // interface down / transport closed
};
const char* to_string(BusState s) noexcept;

struct BusStatus {
  BusState state = BusState::kDown;
  int last_errno = 0;                    // errno of the last failed socket call, 0 if none
  std::uint64_t error_frames = 0;        // error frames received (all classes)
  std::uint64_t bus_off_events = 0;
  std::uint64_t controller_problems = 0; // CAN_ERR_CRTL error frames (warning/passive/overflow)
  std::uint64_t protocol_violations = 0; // CAN_ERR_PROT
  std::uint64_t no_ack_errors = 0;       // CAN_ERR_ACK: nobody else on the bus
  std::uint64_t tx_dropped = 0;          // send() refused (queue full, interface down)
  std::uint64_t rx_dropped = 0;          // frames the kernel/ring dropped because we read too late
};

class CanBus {
 public:
  virtual ~CanBus() = default;
  // Queues one frame without blocking; false if it could not be queued (see status()). // RT
  virtual bool send(const CanFrame& frame) noexcept = 0;
  // Moves up to out.size() pending frames into out without blocking; returns how many, or < 0
  // (-errno) on a transport error. Error frames are returned too (is_error_frame). // RT
  virtual int receive(std::span<CanFrame> out) noexcept = 0;
  // Blocks up to `timeout` until a frame is pending. Start-up code only, never the RT loop.
  virtual bool wait_readable(std::chrono::nanoseconds timeout) noexcept = 0;
  virtual BusStatus status() const noexcept = 0;  // RT

 protected:
  CanBus() = default;
  CanBus(const CanBus&) = default;
  CanBus& operator=(const CanBus&) = default;
};

}  // namespace proxbase::firmware_if

// SocketCanBus: a Linux SocketCAN raw socket (PF_CAN, CAN_RAW), non-blocking, with receive
// filters, error frames decoded into status(), and kernel receive timestamps (SO_TIMESTAMPNS).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "proxbase/firmware_if/can_bus.hpp"

namespace proxbase::firmware_if {

// Accepts a received frame when (frame.id & mask) == (id & mask), as SocketCAN's can_filter.
struct CanIdFilter {
  std::uint32_t id = 0;
  std::uint32_t mask = 0;  // 0 accepts everything
};

struct SocketCanOptions {
  std::string interface = "vcan0";
  std::vector<CanIdFilter> filters;   // empty = receive every data frame
  bool receive_error_frames = true;   // CAN_RAW_ERR_FILTER: bus-off, controller, protocol, ack
  bool kernel_timestamps = true;      // SO_TIMESTAMPNS: CanFrame::timestamp_ns on receive
  bool receive_own_frames = false;    // CAN_RAW_RECV_OWN_MSGS (loopback to this socket)
  int receive_buffer_bytes = 0;       // SO_RCVBUF, 0 = kernel default
};

class SocketCanBus final : public CanBus {
 public:
  SocketCanBus() = default;
  ~SocketCanBus() override;
  SocketCanBus(const SocketCanBus&) = delete;
  SocketCanBus& operator=(const SocketCanBus&) = delete;

  // Opens and binds the socket. Returns "" on success, otherwise a message saying what is wrong
  // (no CAN support in the kernel, interface missing, interface down, permission) and how to fix
  // it. Not RT (allocates the message).
  [[nodiscard]] std::string open(const SocketCanOptions& options);
  void close() noexcept;
  bool is_open() const noexcept { return fd_ >= 0; }
  int native_handle() const noexcept { return fd_; }

  bool send(const CanFrame& frame) noexcept override;          // RT
  int receive(std::span<CanFrame> out) noexcept override;      // RT
  bool wait_readable(std::chrono::nanoseconds timeout) noexcept override;
  BusStatus status() const noexcept override { return status_; }  // RT

 private:
  void account_error_frame(const CanFrame& f) noexcept;  // RT
  int fd_ = -1;
  BusStatus status_{};
  std::uint32_t last_overflow_count_ = 0;
};

}  // namespace proxbase::firmware_if

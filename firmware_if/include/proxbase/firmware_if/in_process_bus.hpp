// InProcessHub: N CanBus endpoints joined in one process, for host tests and benchmarks (the
// HIL tests use vcan). Every (sender, receiver) pair has its own fixed-size lock-free
// single-producer/single-consumer ring, so each endpoint may be driven by its own thread. All
// memory is allocated in the constructor; send/receive never allocate. A frame sent by one
// endpoint reaches every other endpoint (like a bus), stamped with CLOCK_REALTIME at send time.
// Ordering is kept per sender; frames from different senders are read sender by sender.
#pragma once

#include <atomic>
#include <cstddef>
#include <memory>
#include <vector>

#include "proxbase/firmware_if/can_bus.hpp"

namespace proxbase::firmware_if {

class SpscFrameRing {
 public:
  explicit SpscFrameRing(std::size_t capacity);  // capacity rounded up to a power of two
  bool push(const CanFrame& f) noexcept;          // RT; false when full
  bool pop(CanFrame& f) noexcept;                 // RT; false when empty
  bool empty() const noexcept;

 private:
  std::unique_ptr<CanFrame[]> slots_;
  std::size_t mask_;
  alignas(64) std::atomic<std::size_t> head_{0};  // next write (producer)
  alignas(64) std::atomic<std::size_t> tail_{0};  // next read (consumer)
};

class InProcessHub;

class InProcessBus final : public CanBus {
 public:
  bool send(const CanFrame& frame) noexcept override;      // RT
  int receive(std::span<CanFrame> out) noexcept override;  // RT
  bool wait_readable(std::chrono::nanoseconds timeout) noexcept override;
  BusStatus status() const noexcept override;              // RT
  // Simulates unplugging: sends fail, nothing is delivered to or from this endpoint.
  void set_down(bool down) noexcept { down_.store(down, std::memory_order_relaxed); }

 private:
  friend class InProcessHub;
  InProcessBus(InProcessHub& hub, std::size_t index) : hub_(&hub), index_(index) {}
  bool readable() const noexcept;
  InProcessHub* hub_;
  std::size_t index_;
  std::atomic<bool> down_{false};
  std::atomic<std::uint64_t> tx_dropped_{0};
  std::atomic<std::uint64_t> rx_dropped_{0};  // counted by senders finding our ring full
};

class InProcessHub {
 public:
  // `endpoints` >= 2; `ring_capacity` frames per (sender, receiver) pair.
  explicit InProcessHub(std::size_t endpoints = 2, std::size_t ring_capacity = 1024);
  InProcessHub(const InProcessHub&) = delete;
  InProcessHub& operator=(const InProcessHub&) = delete;

  InProcessBus& endpoint(std::size_t i) noexcept { return *endpoints_[i]; }
  std::size_t size() const noexcept { return endpoints_.size(); }

 private:
  friend class InProcessBus;
  SpscFrameRing& ring(std::size_t from, std::size_t to) noexcept { return *rings_[from * size() + to]; }
  std::vector<std::unique_ptr<InProcessBus>> endpoints_;
  std::vector<std::unique_ptr<SpscFrameRing>> rings_;  // [from * n + to]; diagonal unused
};

}  // namespace proxbase::firmware_if

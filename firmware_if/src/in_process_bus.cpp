#include "proxbase/firmware_if/in_process_bus.hpp"

#include <time.h>

#include <thread>

namespace proxbase::firmware_if {
namespace {

std::size_t round_up_pow2(std::size_t n) {
  std::size_t p = 1;
  while (p < n) p <<= 1;
  return p;
}

std::int64_t realtime_ns() noexcept {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

}  // namespace

SpscFrameRing::SpscFrameRing(std::size_t capacity)
    : slots_(new CanFrame[round_up_pow2(capacity < 2 ? 2 : capacity)]),
      mask_(round_up_pow2(capacity < 2 ? 2 : capacity) - 1) {}

bool SpscFrameRing::push(const CanFrame& f) noexcept {
  const std::size_t head = head_.load(std::memory_order_relaxed);
  if (head - tail_.load(std::memory_order_acquire) > mask_) return false;
  slots_[head & mask_] = f;
  head_.store(head + 1, std::memory_order_release);
  return true;
}

bool SpscFrameRing::pop(CanFrame& f) noexcept {
  const std::size_t tail = tail_.load(std::memory_order_relaxed);
  if (tail == head_.load(std::memory_order_acquire)) return false;
  f = slots_[tail & mask_];
  tail_.store(tail + 1, std::memory_order_release);
  return true;
}

bool SpscFrameRing::empty() const noexcept {
  return tail_.load(std::memory_order_acquire) == head_.load(std::memory_order_acquire);
}

InProcessHub::InProcessHub(std::size_t endpoints, std::size_t ring_capacity) {
  const std::size_t n = endpoints < 2 ? 2 : endpoints;
  for (std::size_t i = 0; i < n; ++i) endpoints_.emplace_back(new InProcessBus(*this, i));
  rings_.resize(n * n);
  for (std::size_t from = 0; from < n; ++from) {
    for (std::size_t to = 0; to < n; ++to) {
      if (from != to) rings_[from * n + to] = std::make_unique<SpscFrameRing>(ring_capacity);
    }
  }
}

bool InProcessBus::send(const CanFrame& frame) noexcept {
  if (down_.load(std::memory_order_relaxed)) {
    tx_dropped_.fetch_add(1, std::memory_order_relaxed);
    return false;
  }
  CanFrame stamped = frame;
  stamped.timestamp_ns = realtime_ns();
  bool all = true;
  for (std::size_t to = 0; to < hub_->size(); ++to) {
    if (to == index_ || hub_->endpoint(to).down_.load(std::memory_order_relaxed)) continue;
    if (!hub_->ring(index_, to).push(stamped)) {
      hub_->endpoint(to).rx_dropped_.fetch_add(1, std::memory_order_relaxed);
      all = false;
    }
  }
  if (!all) tx_dropped_.fetch_add(1, std::memory_order_relaxed);
  return all;
}

int InProcessBus::receive(std::span<CanFrame> out) noexcept {
  std::size_t n = 0;
  for (std::size_t from = 0; from < hub_->size() && n < out.size(); ++from) {
    if (from == index_) continue;
    SpscFrameRing& r = hub_->ring(from, index_);
    while (n < out.size() && r.pop(out[n])) ++n;
  }
  if (down_.load(std::memory_order_relaxed)) return 0;  // drained and discarded
  return static_cast<int>(n);
}

bool InProcessBus::readable() const noexcept {
  for (std::size_t from = 0; from < hub_->size(); ++from) {
    if (from != index_ && !hub_->ring(from, index_).empty()) return true;
  }
  return false;
}

bool InProcessBus::wait_readable(std::chrono::nanoseconds timeout) noexcept {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (!readable()) {
    if (std::chrono::steady_clock::now() >= deadline) return false;
    std::this_thread::sleep_for(std::chrono::microseconds(50));
  }
  return true;
}

BusStatus InProcessBus::status() const noexcept {
  BusStatus s;
  s.state = down_.load(std::memory_order_relaxed) ? BusState::kDown : BusState::kOk;
  s.tx_dropped = tx_dropped_.load(std::memory_order_relaxed);
  s.rx_dropped = rx_dropped_.load(std::memory_order_relaxed);
  return s;
}

}  // namespace proxbase::firmware_if

// RT hand-off between the comms thread and the RT thread (docs/design.md §3). Header-only, lock-free,
// no allocation after construction, no system calls: the ONLY part of comms the RT thread uses.
//
//   Mailbox<T>        latest value, one writer thread, one reader thread (triple buffer).
//                     Wait-free on both sides; a value is never torn; older values may be
//                     skipped (only the newest matters: poses, stop state, comfort radius).
//   SpscQueue<T, N>   bounded FIFO, one producer, one consumer, for events none may lose
//                     (StopEvent): try_push fails (never overwrites) when full.
//
// T must be trivially copyable (the DDS message types are). Put the boxes in long-lived storage
// (they are large: 3 copies of T, or N); construct them before the RT thread starts.
#pragma once

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <new>
#include <type_traits>

namespace proxbase::comms {

inline constexpr std::size_t kCacheLine = 64;

template <class T>
class Mailbox {
  static_assert(std::is_trivially_copyable_v<T>, "Mailbox<T> needs a trivially copyable T");

 public:
  Mailbox() noexcept = default;
  Mailbox(const Mailbox&) = delete;
  Mailbox& operator=(const Mailbox&) = delete;

  // Writer side (one thread). Publishes a copy of `value`; never blocks, never fails (returns
  // true so call sites read like the queue's). // RT
  bool try_set(const T& value) noexcept {
    slots_[back_].value = value;
    // Hand the written slot over and take the previous middle one as the next back buffer.
    const std::uint8_t previous =
        middle_.exchange(static_cast<std::uint8_t>(back_ | kFresh), std::memory_order_acq_rel);
    back_ = previous & kIndexMask;
    published_.fetch_add(1, std::memory_order_relaxed);
    return true;
  }

  // Reader side (one thread). If a value newer than the last one taken is there, copies it to
  // `out` and returns true; otherwise leaves `out` alone and returns false. // RT
  bool try_get(T& out) noexcept {
    if ((middle_.load(std::memory_order_relaxed) & kFresh) == 0) {
      return false;
    }
    const std::uint8_t previous = middle_.exchange(front_, std::memory_order_acq_rel);
    front_ = previous & kIndexMask;
    out = slots_[front_].value;
    return true;
  }

  // Reader side: the newest value ever taken (or T{} before the first), without checking for a
  // new one. // RT
  const T& last() const noexcept { return slots_[front_].value; }

  // Number of try_set calls so far (any thread; for statistics).
  std::uint64_t published() const noexcept { return published_.load(std::memory_order_relaxed); }

 private:
  static constexpr std::uint8_t kFresh = 0x4;
  static constexpr std::uint8_t kIndexMask = 0x3;

  struct alignas(kCacheLine) Slot {
    T value{};
  };
  std::array<Slot, 3> slots_{};
  alignas(kCacheLine) std::atomic<std::uint8_t> middle_{1};  // index | kFresh
  alignas(kCacheLine) std::uint8_t back_ = 0;   // writer-owned
  alignas(kCacheLine) std::uint8_t front_ = 2;  // reader-owned
  alignas(kCacheLine) std::atomic<std::uint64_t> published_{0};
};

template <class T, std::size_t N>
class SpscQueue {
  static_assert(std::is_trivially_copyable_v<T>, "SpscQueue<T, N> needs a trivially copyable T");
  static_assert(N >= 2 && (N & (N - 1)) == 0, "SpscQueue capacity must be a power of two");

 public:
  SpscQueue() noexcept = default;
  SpscQueue(const SpscQueue&) = delete;
  SpscQueue& operator=(const SpscQueue&) = delete;

  static constexpr std::size_t capacity() noexcept { return N; }

  // Producer side (one thread). False, and nothing written, when the queue is full: the caller
  // keeps the item and retries (an event must not be dropped silently). // RT
  bool try_push(const T& item) noexcept {
    const std::size_t tail = tail_.load(std::memory_order_relaxed);
    if (tail - head_cache_ == N) {
      head_cache_ = head_.load(std::memory_order_acquire);
      if (tail - head_cache_ == N) {
        return false;
      }
    }
    items_[tail & (N - 1)] = item;
    tail_.store(tail + 1, std::memory_order_release);
    return true;
  }

  // Consumer side (one thread). False when empty. // RT
  bool try_pop(T& out) noexcept {
    const std::size_t head = head_.load(std::memory_order_relaxed);
    if (head == tail_cache_) {
      tail_cache_ = tail_.load(std::memory_order_acquire);
      if (head == tail_cache_) {
        return false;
      }
    }
    out = items_[head & (N - 1)];
    head_.store(head + 1, std::memory_order_release);
    return true;
  }

  // Approximate (exact when called from either side while the other is idle).
  std::size_t size() const noexcept {
    return tail_.load(std::memory_order_acquire) - head_.load(std::memory_order_acquire);
  }
  bool empty() const noexcept { return size() == 0; }

 private:
  std::array<T, N> items_{};
  alignas(kCacheLine) std::atomic<std::size_t> head_{0};  // next to pop (consumer writes)
  alignas(kCacheLine) std::size_t tail_cache_ = 0;        // consumer's view of tail_
  alignas(kCacheLine) std::atomic<std::size_t> tail_{0};  // next to push (producer writes)
  alignas(kCacheLine) std::size_t head_cache_ = 0;        // producer's view of head_
};

}  // namespace proxbase::comms

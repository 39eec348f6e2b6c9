// Fixed-size latency histogram (PX4 perf-counter style) with one writer (the RT thread) and any
// number of lock-free readers. Buckets are log-linear (HDR-like): 16 sub-buckets per power of
// two, so any recorded value is reported within 1/16 (6.25 %) of itself; no allocation ever.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>

namespace proxbase::control {

class LatencyHistogram {
 public:
  static constexpr int kSubBits = 4;
  static constexpr int kSub = 1 << kSubBits;
  static constexpr int kBuckets = 64 * kSub;

  // Single writer. RT: relaxed load + store, no read-modify-write needed.
  void record(std::int64_t value_ns) noexcept;
  void clear() noexcept;  // not concurrent with record()

  // Readers (any thread): counts are eventually consistent, each one exact.
  std::uint64_t count() const noexcept { return count_.load(std::memory_order_relaxed); }
  std::int64_t max() const noexcept { return max_.load(std::memory_order_relaxed); }
  std::int64_t min() const noexcept { return min_.load(std::memory_order_relaxed); }
  double mean() const noexcept;
  // Upper edge of the bucket holding quantile q in [0, 1] (ns); 0 when empty.
  std::int64_t quantile(double q) const noexcept;

  static int bucket_of(std::int64_t value_ns) noexcept;
  static std::int64_t bucket_upper(int bucket) noexcept;

 private:
  std::array<std::atomic<std::uint64_t>, kBuckets> buckets_{};
  std::atomic<std::uint64_t> count_{0};
  std::atomic<std::int64_t> sum_{0};
  std::atomic<std::int64_t> max_{0};
  std::atomic<std::int64_t> min_{INT64_MAX};
};

// Loop timing, exported each cycle (BaseState) and printed by benchmarks.
struct LoopStats {
  LatencyHistogram wake_latency;  // ns, actual wake-up minus the absolute deadline
  LatencyHistogram cycle_time;    // ns, body compute time
  std::atomic<std::uint64_t> cycles{0};
  std::atomic<std::uint64_t> overruns{0};              // cycles that ended past the next deadline
  std::atomic<std::uint32_t> consecutive_overruns{0};
  std::atomic<std::int64_t> last_wake_latency_ns{0};
  std::atomic<std::int64_t> last_cycle_time_ns{0};
  std::atomic<std::uint64_t> safety_cycles{0};  // immediate cycles run on wake_from_non_rt()
};

}  // namespace proxbase::control

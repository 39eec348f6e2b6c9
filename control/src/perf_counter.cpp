#include "proxbase/control/perf_counter.hpp"

#include <bit>

namespace proxbase::control {

int LatencyHistogram::bucket_of(std::int64_t value_ns) noexcept {
  if (value_ns < kSub) return value_ns < 0 ? 0 : static_cast<int>(value_ns);
  const auto v = static_cast<std::uint64_t>(value_ns);
  const int top = 63 - std::countl_zero(v);  // >= kSubBits
  const int shift = top - kSubBits;
  const int sub = static_cast<int>((v >> shift) & (kSub - 1));
  return (shift + 1) * kSub + sub;
}

std::int64_t LatencyHistogram::bucket_upper(int bucket) noexcept {
  if (bucket < kSub) return bucket;
  const int shift = bucket / kSub - 1;
  const std::uint64_t sub = static_cast<std::uint64_t>(bucket % kSub) | kSub;
  return static_cast<std::int64_t>(((sub + 1) << shift) - 1);
}

void LatencyHistogram::record(std::int64_t value_ns) noexcept {  // RT
  auto& b = buckets_[static_cast<std::size_t>(bucket_of(value_ns))];
  b.store(b.load(std::memory_order_relaxed) + 1, std::memory_order_relaxed);
  sum_.store(sum_.load(std::memory_order_relaxed) + value_ns, std::memory_order_relaxed);
  if (value_ns > max_.load(std::memory_order_relaxed)) {
    max_.store(value_ns, std::memory_order_relaxed);
  }
  if (value_ns < min_.load(std::memory_order_relaxed)) {
    min_.store(value_ns, std::memory_order_relaxed);
  }
  count_.store(count_.load(std::memory_order_relaxed) + 1, std::memory_order_release);
}

void LatencyHistogram::clear() noexcept {
  for (auto& b : buckets_) b.store(0, std::memory_order_relaxed);
  count_.store(0, std::memory_order_relaxed);
  sum_.store(0, std::memory_order_relaxed);
  max_.store(0, std::memory_order_relaxed);
  min_.store(INT64_MAX, std::memory_order_relaxed);
}

double LatencyHistogram::mean() const noexcept {
  const auto n = count();
  return n == 0 ? 0.0
                : static_cast<double>(sum_.load(std::memory_order_relaxed)) /
                      static_cast<double>(n);
}

std::int64_t LatencyHistogram::quantile(double q) const noexcept {
  std::uint64_t total = 0;
  for (const auto& b : buckets_) total += b.load(std::memory_order_relaxed);
  if (total == 0) return 0;
  const double clamped = q < 0.0 ? 0.0 : (q > 1.0 ? 1.0 : q);
  auto rank = static_cast<std::uint64_t>(clamped * static_cast<double>(total));
  if (rank >= total) rank = total - 1;
  std::uint64_t seen = 0;
  for (int i = 0; i < kBuckets; ++i) {
    seen += buckets_[static_cast<std::size_t>(i)].load(std::memory_order_relaxed);
    if (seen > rank) {
      const std::int64_t upper = bucket_upper(i);
      const std::int64_t observed_max = max();
      return upper < observed_max ? upper : observed_max;
    }
  }
  return max();
}

}  // namespace proxbase::control

#include "proxbase/control/rt_loop.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <thread>
#include <vector>

namespace proxbase::control {
namespace {

struct RecordingBody : RtLoopBody {
  std::vector<CycleInfo> seen;
  void cycle(const CycleInfo& info) noexcept override {
    if (seen.size() < seen.capacity()) seen.push_back(info);  // reserved: no allocation
  }
};

struct SafetyBody : RtLoopBody {
  std::atomic<int> cycles{0};
  std::atomic<int> safety{0};
  std::atomic<TimeNs> safety_at{0};
  void cycle(const CycleInfo&) noexcept override { cycles.fetch_add(1); }
  void safety_cycle() noexcept override {
    safety_at.store(monotonic_now());
    safety.fetch_add(1);
  }
};

TEST(RtLoop, a_wake_from_non_rt_runs_a_safety_cycle_at_once_not_at_the_next_period) {
  RtLoop loop({5.0, 0, false, 0});  // 200 ms period: a cycle-bound answer would take ~100 ms
  SafetyBody body;
  loop.start(body);
  while (body.cycles.load() < 1) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  std::this_thread::sleep_for(std::chrono::milliseconds(50));  // mid-period
  const int cycles_before = body.cycles.load();
  const TimeNs woken = monotonic_now();
  loop.wake_from_non_rt();
  while (body.safety.load() < 1 && monotonic_now() - woken < 1'000'000'000) {
    std::this_thread::sleep_for(std::chrono::microseconds(100));
  }
  ASSERT_EQ(body.safety.load(), 1);
  const double ms = ns_to_s(body.safety_at.load() - woken) * 1e3;
  std::printf("safety cycle %.3f ms after the wake (period 200 ms)\n", ms);
  EXPECT_LT(ms, 50.0);
  EXPECT_EQ(body.cycles.load(), cycles_before) << "the periodic schedule is untouched";
  loop.stop();
  EXPECT_EQ(loop.stats().safety_cycles.load(), 1u);
}

TEST(RtLoop, runs_n_cycles_on_absolute_deadlines_with_stats) {
  RtLoop loop({1000.0, 80, false, 64 * 1024});
  RecordingBody body;
  body.seen.reserve(300);
  loop.run(body, 300);
  ASSERT_EQ(body.seen.size(), 300u);
  EXPECT_EQ(loop.stats().cycles.load(), 300u);
  EXPECT_EQ(loop.stats().wake_latency.count(), 300u);
  EXPECT_EQ(loop.stats().cycle_time.count(), 300u);
  for (std::size_t i = 1; i < body.seen.size(); ++i) {
    EXPECT_EQ(body.seen[i].index, i);
    // Deadlines are absolute multiples of the period (skipped slots only on an overrun).
    EXPECT_EQ((body.seen[i].deadline - body.seen[0].deadline) % 1'000'000, 0);
    EXPECT_GE(body.seen[i].wake, body.seen[i].deadline);
  }
  const auto& w = loop.stats().wake_latency;
  std::printf("1 kHz x300: wake latency p50 %lld us p99 %lld us max %lld us, overruns %llu\n",
              static_cast<long long>(w.quantile(0.5) / 1000),
              static_cast<long long>(w.quantile(0.99) / 1000),
              static_cast<long long>(w.max() / 1000),
              static_cast<unsigned long long>(loop.stats().overruns.load()));
}

TEST(RtLoop, thread_start_reports_what_was_granted_and_stops) {
  RtLoop loop({200.0, 80, true, 64 * 1024});
  RecordingBody body;
  body.seen.reserve(10);
  loop.start(body);
  const RtSetupReport& r = loop.setup_report();
  EXPECT_TRUE(r.stack_prefaulted);
  if (!r.sched_fifo) {
    EXPECT_NE(r.warnings.find("SCHED_FIFO"), std::string::npos);
  }
  while (loop.stats().cycles.load() < 10) std::this_thread::yield();
  loop.stop();
  EXPECT_FALSE(loop.running());
  EXPECT_GE(loop.stats().cycles.load(), 10u);
}

TEST(RtLoop, refuses_rates_outside_1_to_1000_hz) {
  EXPECT_THROW(RtLoop({2000.0}), std::invalid_argument);
  EXPECT_THROW(RtLoop({0.0}), std::invalid_argument);
}

TEST(LatencyHistogram, quantiles_within_one_sixteenth) {
  LatencyHistogram h;
  for (std::int64_t v = 1; v <= 100000; ++v) h.record(v * 10);
  EXPECT_EQ(h.count(), 100000u);
  EXPECT_EQ(h.max(), 1'000'000);
  EXPECT_EQ(h.min(), 10);
  const double p50 = static_cast<double>(h.quantile(0.5));
  const double p99 = static_cast<double>(h.quantile(0.99));
  EXPECT_NEAR(p50, 500'000.0, 500'000.0 / 16);
  EXPECT_NEAR(p99, 990'000.0, 990'000.0 / 16);
  EXPECT_GE(p99, 990'000.0);  // upper bucket edge: never under-reports
  for (std::int64_t v : {0LL, 1LL, 15LL, 16LL, 17LL, 1000LL, 123456789LL}) {
    const int b = LatencyHistogram::bucket_of(v);
    EXPECT_GE(LatencyHistogram::bucket_upper(b), v);
    EXPECT_LE(static_cast<double>(LatencyHistogram::bucket_upper(b)),
              static_cast<double>(v) * 1.0625 + 1);
  }
}

}  // namespace
}  // namespace proxbase::control

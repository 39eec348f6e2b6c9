#include "proxbase/control/rt_loop.hpp"

#include <linux/futex.h>
#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>
#include <sys/syscall.h>
#include <time.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <stdexcept>

namespace proxbase::control {
namespace {

timespec to_timespec(TimeNs t) noexcept {
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(t / kNsPerSecond);
  ts.tv_nsec = static_cast<long>(t % kNsPerSecond);
  return ts;
}

// Touches the stack so the loop's own frames never page-fault; noinline keeps the array real.
[[gnu::noinline]] void prefault_stack(std::size_t bytes) {
  constexpr std::size_t kChunk = 16 * 1024;
  volatile unsigned char chunk[kChunk];
  for (std::size_t i = 0; i < kChunk; i += 64) chunk[i] = 0;
  asm volatile("" : : "r"(chunk) : "memory");  // the writes must happen
  if (bytes > kChunk) prefault_stack(bytes - kChunk);
}

// Sleeps until `deadline` (absolute CLOCK_MONOTONIC) or until *word != expected / a wake. RT.
void futex_wait_until(std::atomic<std::uint32_t>& word, std::uint32_t expected,
                      TimeNs deadline) noexcept {
  const timespec ts = to_timespec(deadline);
  // FUTEX_WAIT_BITSET takes an absolute timeout on CLOCK_MONOTONIC (FUTEX_WAIT a relative one).
  syscall(SYS_futex, reinterpret_cast<std::uint32_t*>(&word),
          FUTEX_WAIT_BITSET | FUTEX_PRIVATE_FLAG, expected, &ts, nullptr, FUTEX_BITSET_MATCH_ANY);
}

}  // namespace

RtLoop::RtLoop(RtLoopParams params) : params_(params) {
  if (!(params_.rate_hz >= 1.0 && params_.rate_hz <= 1000.0)) {
    throw std::invalid_argument("RtLoop: rate_hz must be in [1, 1000] Hz");
  }
  period_ns_ = static_cast<TimeNs>(1e9 / params_.rate_hz + 0.5);
}

RtLoop::~RtLoop() { stop(); }

RtSetupReport RtLoop::configure_current_thread() const {
  RtSetupReport report;
  sched_param sp{};
  sp.sched_priority = params_.fifo_priority;
  // Priority 0 asks for the default scheduler on purpose (no warning).
  const int rc = params_.fifo_priority > 0 ? pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp)
                                           : 0;
  report.sched_fifo = rc == 0 && params_.fifo_priority > 0;
  if (rc != 0) {
    report.warnings += std::string("SCHED_FIFO priority ") + std::to_string(sp.sched_priority) +
                       " refused (" + std::strerror(rc) +
                       "): running with the default scheduler, timing is best effort "
                       "(grant CAP_SYS_NICE or an rtprio limit). ";
  }
  if (params_.lock_memory) {
    report.memory_locked = mlockall(MCL_CURRENT | MCL_FUTURE) == 0;
    if (!report.memory_locked) {
      report.warnings += std::string("mlockall refused (") + std::strerror(errno) +
                         "): pages may be swapped out or faulted in during the loop "
                         "(grant CAP_IPC_LOCK or raise RLIMIT_MEMLOCK). ";
    }
  }
  if (params_.prefault_stack_bytes > 0) {
    prefault_stack(params_.prefault_stack_bytes);
    report.stack_prefaulted = true;
  }
  return report;
}

void RtLoop::run(RtLoopBody& body, std::uint64_t max_cycles) {
  running_.store(true, std::memory_order_release);
  const double period_s = 1.0 / params_.rate_hz;
  TimeNs deadline = monotonic_now() + period_ns_;
  std::uint32_t consecutive = 0;
  std::uint32_t served_wakes = wake_word_.load(std::memory_order_acquire);
  for (std::uint64_t i = 0; max_cycles == 0 || i < max_cycles; ++i) {
    if (stop_requested_.load(std::memory_order_acquire)) break;
    while (true) {
      const std::uint32_t word = wake_word_.load(std::memory_order_acquire);
      if (word != served_wakes) {
        served_wakes = word;
        body.safety_cycle();
        stats_.safety_cycles.store(stats_.safety_cycles.load(std::memory_order_relaxed) + 1,
                                   std::memory_order_relaxed);
        continue;
      }
      if (monotonic_now() >= deadline) break;
      futex_wait_until(wake_word_, word, deadline);  // timeout, wake, EAGAIN or EINTR: re-check
    }
    const TimeNs wake = monotonic_now();
    body.cycle(CycleInfo{i, deadline, wake, period_s, consecutive});
    const TimeNs end = monotonic_now();

    const TimeNs latency = wake - deadline;
    stats_.wake_latency.record(latency);
    stats_.cycle_time.record(end - wake);
    stats_.last_wake_latency_ns.store(latency, std::memory_order_relaxed);
    stats_.last_cycle_time_ns.store(end - wake, std::memory_order_relaxed);
    deadline += period_ns_;
    if (end > deadline) {
      // Missed the next deadline: count it and skip the missed slots instead of bursting.
      stats_.overruns.store(stats_.overruns.load(std::memory_order_relaxed) + 1,
                            std::memory_order_relaxed);
      ++consecutive;
      const TimeNs missed = (end - deadline) / period_ns_ + 1;
      deadline += missed * period_ns_;
    } else {
      consecutive = 0;
    }
    stats_.consecutive_overruns.store(consecutive, std::memory_order_relaxed);
    stats_.cycles.store(i + 1, std::memory_order_release);
  }
  running_.store(false, std::memory_order_release);
}

void RtLoop::start(RtLoopBody& body, std::uint64_t max_cycles) {
  if (thread_.joinable()) throw std::logic_error("RtLoop: already started");
  stop_requested_.store(false);
  std::atomic<bool> configured{false};
  thread_ = std::thread([this, &body, &configured, max_cycles] {
    report_ = configure_current_thread();
    if (!report_.warnings.empty()) {
      std::fprintf(stderr, "proxbase: warning: RT loop: %s\n", report_.warnings.c_str());
    }
    configured.store(true, std::memory_order_release);
    run(body, max_cycles);
  });
  while (!configured.load(std::memory_order_acquire)) std::this_thread::yield();
}

void RtLoop::wake_from_non_rt() noexcept {
  wake_word_.fetch_add(1, std::memory_order_release);
  syscall(SYS_futex, reinterpret_cast<std::uint32_t*>(&wake_word_), FUTEX_WAKE | FUTEX_PRIVATE_FLAG,
          1, nullptr, nullptr, 0);
}

void RtLoop::stop() {
  stop_requested_.store(true, std::memory_order_release);
  if (thread_.joinable()) thread_.join();
}

}  // namespace proxbase::control

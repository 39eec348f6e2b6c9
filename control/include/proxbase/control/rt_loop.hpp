// RtLoop: the fixed-period real-time thread (docs/design.md §3). Absolute-deadline sleeps on
// CLOCK_MONOTONIC (so jitter never accumulates), SCHED_FIFO,
// mlockall(MCL_CURRENT | MCL_FUTURE) and a pre-faulted stack when permitted (a clear warning
// otherwise), and per-cycle timing statistics readable from any thread without locks.
//
// Immediate safety cycles (the stop fast path). The sleep until the next deadline is a futex
// wait (FUTEX_WAIT_BITSET, absolute CLOCK_MONOTONIC timeout) on wake_word_. Protocol:
//   non-RT side: wake_from_non_rt() increments wake_word_ (release) and FUTEX_WAKEs it - one
//     atomic RMW and one syscall, no lock, never blocks; call it after handing the new input to
//     the RT side (mailbox try_set), so that the RT side finds it.
//   RT side: before each wait it compares wake_word_ (acquire) with the count it has served; on
//     a difference it runs body.safety_cycle() at once and goes back to waiting for the SAME
//     deadline (the periodic schedule is untouched). A wake racing the compare makes the futex
//     wait return at once (EAGAIN: the word changed), so none is lost.
// The body stays the one writer of the bus: the safety cycle runs on the RT thread.
#pragma once

#include <atomic>
#include <cstdint>
#include <string>
#include <thread>

#include "proxbase/control/perf_counter.hpp"
#include "proxbase/control/types.hpp"

namespace proxbase::control {

struct RtLoopParams {
  double rate_hz = 200.0;                   // Hz, 1..1000
  int fifo_priority = 80;                   // SCHED_FIFO priority 1..99; 0 = default scheduler
  bool lock_memory = true;                  // mlockall(MCL_CURRENT | MCL_FUTURE)
  std::size_t prefault_stack_bytes = 256 * 1024;  // bytes of stack touched before the loop
};

// What start-up could arrange (non-RT; printed once).
struct RtSetupReport {
  bool sched_fifo = false;
  bool memory_locked = false;
  bool stack_prefaulted = false;
  std::string warnings;  // empty when everything was granted
};

struct CycleInfo {
  std::uint64_t index = 0;     // 0-based cycle number
  TimeNs deadline = 0;         // the absolute wake-up time of this cycle
  TimeNs wake = 0;             // when the thread actually woke
  double period_s = 0.005;     // s, nominal
  std::uint32_t consecutive_overruns = 0;
};

// The work done every cycle. Must be RT: noexcept, no allocation, no blocking.
class RtLoopBody {
 public:
  virtual ~RtLoopBody() = default;
  virtual void cycle(const CycleInfo& info) noexcept = 0;
  // An immediate, out-of-period cycle asked for by wake_from_non_rt(): only what cannot wait
  // (e.g. a new Stop onto the bus). Same rules as cycle(). Default: nothing.
  virtual void safety_cycle() noexcept {}
};


class RtLoop {
 public:
  explicit RtLoop(RtLoopParams params);  // throws std::invalid_argument on a bad rate
  ~RtLoop();
  RtLoop(const RtLoop&) = delete;
  RtLoop& operator=(const RtLoop&) = delete;

  // Applies SCHED_FIFO, mlockall and the stack pre-fault to the calling thread. Non-RT.
  RtSetupReport configure_current_thread() const;

  // Runs the loop in the calling thread until stop() or max_cycles (0 = unlimited).
  void run(RtLoopBody& body, std::uint64_t max_cycles = 0);

  // Spawns the RT thread (configure + run); the setup report is written to stderr when not
  // everything was granted, and kept for setup_report() once the thread has started.
  void start(RtLoopBody& body, std::uint64_t max_cycles = 0);
  void stop();  // asks the loop to end and joins the thread
  bool running() const noexcept { return running_.load(std::memory_order_acquire); }

  // Any thread: run body.safety_cycle() on the RT thread as soon as it can (see the header).
  void wake_from_non_rt() noexcept;

  const LoopStats& stats() const noexcept { return stats_; }
  double period_s() const noexcept { return 1.0 / params_.rate_hz; }
  const RtSetupReport& setup_report() const noexcept { return report_; }

 private:
  RtLoopParams params_;
  TimeNs period_ns_;
  LoopStats stats_;
  RtSetupReport report_;
  std::atomic<bool> stop_requested_{false};
  std::atomic<std::uint32_t> wake_word_{0};
  std::atomic<bool> running_{false};
  std::thread thread_;
};

}  // namespace proxbase::control

// SimBus: runs a DriveSimulator against a firmware_if::CanBus — a SocketCanBus on vcan (the
// proxbase_hil_sim process) or an InProcessBus endpoint (fast in-process host tests) — and logs
// every frame it sees and sends in candump format.
//
// Two ways to drive it:
//  * poll(t): receive what is pending, advance to sim time t, send what is due (the caller owns
//    the loop, e.g. the process's poll() loop, or a single-threaded test);
//  * start(rate_hz)/stop(): a background thread polls at rate_hz with sim time = monotonic time
//    since start(), waking early when a frame arrives, so blocking masters (Cia402Drive's
//    start-up SDO client) get prompt answers. Access the simulator from other threads only
//    through execute()/with_simulator(), which take the lock.
#pragma once

#include <atomic>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <proxbase/firmware_if/can_bus.hpp>
#include <proxbase/firmware_if/can_log.hpp>

#include "proxbase/hil_sim/drive_simulator.hpp"

namespace proxbase::hil_sim {

class SimBus {
 public:
  // `interface` names the bus in the log lines.
  SimBus(firmware_if::CanBus& bus, const SimConfig& config, std::string interface = "vcan0");
  ~SimBus();
  SimBus(const SimBus&) = delete;
  SimBus& operator=(const SimBus&) = delete;

  // Opens the candump log (frames seen and sent). "" or the error.
  [[nodiscard]] std::string open_log(const std::string& path);

  // Powers the drives on at sim time t (boot-up messages go out on the next poll).
  void power_on(double t_s);
  // Receive -> advance -> send. Returns the number of frames received.
  int poll(double t_s);

  void start(double rate_hz);
  void stop();
  bool running() const { return thread_.joinable(); }

  // Executes one control-socket command; the reply is one line ("ok", "error: ...", or the
  // JSON status for "pose"). Sets quit_requested() on "quit".
  std::string execute(const std::string& line);
  bool quit_requested() const { return quit_.load(); }
  void with_simulator(const std::function<void(DriveSimulator&)>& f);
  std::string status_json();

  std::uint64_t frames_received() const { return rx_count_; }
  std::uint64_t frames_sent() const { return tx_count_; }
  std::uint64_t send_failures() const { return tx_fail_; }

 private:
  int poll_locked(double t_s);
  void run(double rate_hz);

  firmware_if::CanBus& bus_;
  DriveSimulator sim_;
  std::string interface_;
  firmware_if::CandumpWriter log_;
  bool log_open_ = false;
  std::vector<firmware_if::CanFrame> rx_buf_;
  std::vector<firmware_if::CanFrame> tx_buf_;
  std::uint64_t rx_count_ = 0, tx_count_ = 0, tx_fail_ = 0;

  std::mutex mutex_;
  std::thread thread_;
  std::atomic<bool> stop_{false};
  std::atomic<bool> quit_{false};
};

// CLOCK_REALTIME now, ns (the candump log's time base).
std::int64_t realtime_now_ns();
// CLOCK_MONOTONIC now, s.
double monotonic_now_s();

}  // namespace proxbase::hil_sim

#include "proxbase/hil_sim/sim_bus.hpp"
#include "proxbase/common/clock.hpp"

#include <time.h>

#include <algorithm>
#include <chrono>

namespace proxbase::hil_sim {

namespace fw = firmware_if;

std::int64_t realtime_now_ns() {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

double monotonic_now_s() { return ns_to_s(monotonic_now()); }

SimBus::SimBus(fw::CanBus& bus, const SimConfig& config, std::string interface)
    : bus_(bus), sim_(config), interface_(std::move(interface)), rx_buf_(64) {}

SimBus::~SimBus() {
  stop();
  log_.close();
}

std::string SimBus::open_log(const std::string& path) {
  std::lock_guard lock(mutex_);
  std::string err = log_.open(path);
  log_open_ = err.empty();
  return err;
}

void SimBus::power_on(double t_s) {
  std::lock_guard lock(mutex_);
  sim_.power_on(t_s);
}

int SimBus::poll(double t_s) {
  std::lock_guard lock(mutex_);
  return poll_locked(t_s);
}

int SimBus::poll_locked(double t_s) {
  int received = 0;
  for (;;) {
    const int n = bus_.receive(rx_buf_);
    if (n <= 0) break;
    for (int i = 0; i < n; ++i) {
      fw::CanFrame& f = rx_buf_[static_cast<std::size_t>(i)];
      if (f.timestamp_ns == 0) f.timestamp_ns = realtime_now_ns();
      if (log_open_) log_.write(f, interface_);
      if (!f.is_error_frame) sim_.on_bus_frame(f, t_s);
    }
    received += n;
    if (static_cast<std::size_t>(n) < rx_buf_.size()) break;
  }
  sim_.advance_to(t_s);
  tx_buf_.clear();
  sim_.take_bus_frames(tx_buf_);
  for (fw::CanFrame& f : tx_buf_) {
    f.timestamp_ns = realtime_now_ns();
    if (bus_.send(f)) {
      ++tx_count_;
    } else {
      ++tx_fail_;
    }
    if (log_open_) log_.write(f, interface_);
  }
  if (log_open_ && (received > 0 || !tx_buf_.empty())) log_.flush();
  rx_count_ += static_cast<std::uint64_t>(received);
  return received;
}

void SimBus::start(double rate_hz) {
  stop();
  stop_ = false;
  thread_ = std::thread([this, rate_hz] { run(rate_hz); });
}

void SimBus::stop() {
  stop_ = true;
  if (thread_.joinable()) thread_.join();
}

void SimBus::run(double rate_hz) {
  const double period = 1.0 / std::max(1.0, rate_hz);
  const double t0 = monotonic_now_s();
  {
    std::lock_guard lock(mutex_);
    sim_.power_on(0.0);
    poll_locked(0.0);
  }
  double next = period;
  while (!stop_) {
    const double now = monotonic_now_s() - t0;
    if (now < next) {
      // Wake early for frames so SDO answers and state changes are prompt.
      const auto wait = std::chrono::nanoseconds(static_cast<std::int64_t>((next - now) * 1e9));
      if (bus_.wait_readable(wait)) poll(monotonic_now_s() - t0);
      continue;
    }
    poll(now);
    next += period;
    if (next < now) next = now + period;  // overran: do not try to catch up in a burst
  }
}

std::string SimBus::execute(const std::string& line) {
  const SimCommandParse p = parse_control_command(line);
  if (!p.ok) return "error: " + p.error;
  if (p.command.kind == SimCommandKind::kQuit) {
    quit_ = true;
    return "ok";
  }
  std::lock_guard lock(mutex_);
  if (p.command.kind == SimCommandKind::kPose) return sim_.status_json();
  const std::string err = sim_.apply(p.command);
  return err.empty() ? "ok" : "error: " + err;
}

void SimBus::with_simulator(const std::function<void(DriveSimulator&)>& f) {
  std::lock_guard lock(mutex_);
  f(sim_);
}

std::string SimBus::status_json() {
  std::lock_guard lock(mutex_);
  return sim_.status_json();
}

}  // namespace proxbase::hil_sim

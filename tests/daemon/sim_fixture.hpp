// In-process rig for host tests and the bench: InProcessBus + hil_sim's simulated drives
// (SimBus thread) + the daemon's drivers configured and enabled over SDO, as `proxbase run`
// does on vcan. Geometry comes from the robot config, so sim and daemon agree.
#pragma once

#include <algorithm>
#include <atomic>
#include <chrono>
#include <memory>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "proxbase/comms/endpoint.hpp"
#include "proxbase/comms/types.hpp"
#include "proxbase/control/config.hpp"
#include "proxbase/daemon/daemon.hpp"
#include "proxbase/firmware_if/in_process_bus.hpp"
#include "proxbase/hil_sim/sim_bus.hpp"

namespace proxbase::daemon::testing {

inline hil_sim::SimConfig sim_config_for(const control::RobotConfig& c) {
  hil_sim::SimConfig s;
  s.nodes = {static_cast<std::uint8_t>(c.left.node_id), static_cast<std::uint8_t>(c.right.node_id)};
  s.base.left_wheel = {c.gear_ratio, double(c.encoder_counts_per_rev), c.wheel_radius, c.left.inverted};
  s.base.right_wheel = {c.gear_ratio, double(c.encoder_counts_per_rev), c.wheel_radius, c.right.inverted};
  s.base.track_width_m = c.track_width;
  // The drives have the configured PDO layout at power-on; with pdo_mapping verify it is their
  // fixed (read-only) mapping, as on a drive of another maker whose mapping cannot be changed.
  s.drive.pdo_layout = c.left.pdo_layout;
  s.drive.fixed_pdo_mapping = c.left.pdo_mapping == "verify";
  return s;
}

// Forwards to a real transport; stamps the first quick-stop RPDO after arm().
class TapBus final : public firmware_if::CanBus {
 public:
  explicit TapBus(firmware_if::CanBus& inner) : inner_(inner) {}
  bool send(const firmware_if::CanFrame& f) noexcept override {  // RT
    if (armed_.load(std::memory_order_relaxed) && f.id >= 0x201 && f.id <= 0x27F && f.dlc >= 2) {
      const std::uint16_t cw = static_cast<std::uint16_t>(f.data[0] | (f.data[1] << 8));
      if ((cw & 0x0006) == 0x0002) {  // enable voltage, quick stop bit clear
        hit_ns_.store(monotonic_now(), std::memory_order_release);
        armed_.store(false, std::memory_order_relaxed);
      }
    }
    return inner_.send(f);
  }
  int receive(std::span<firmware_if::CanFrame> out) noexcept override { return inner_.receive(out); }
  bool wait_readable(std::chrono::nanoseconds t) noexcept override { return inner_.wait_readable(t); }
  firmware_if::BusStatus status() const noexcept override { return inner_.status(); }
  void arm() { hit_ns_ = 0; armed_ = true; }
  std::int64_t hit() const { return hit_ns_.load(std::memory_order_acquire); }

 private:
  firmware_if::CanBus& inner_;
  std::atomic<bool> armed_{false};
  std::atomic<std::int64_t> hit_ns_{0};
};

// Publishes the person at 30 Hz over DDS (the daemon's predictor then runs on live input).
class PersonFeed {
 public:
  explicit PersonFeed(const comms::Participant& p) : writer_(p) {
    thread_ = std::thread([this] {
      comms::msg::PersonPose pose{};
      pose.x = 2.0;
      pose.yaw = M_PI;
      while (run_) {
        pose.stamp = comms::now_stamp();
        writer_.write(pose);
        std::this_thread::sleep_for(std::chrono::milliseconds(33));
      }
    });
  }
  ~PersonFeed() {
    run_ = false;
    thread_.join();
  }

 private:
  comms::Writer<comms::msg::PersonPose> writer_;
  std::atomic<bool> run_{true};
  std::thread thread_;
};


// Benchmarks' helpers: the q-quantile of v (0 when empty), and "the base reported both drives
// enabled and no latched stop" from the newest BaseState.
inline std::int64_t pct(std::vector<std::int64_t> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<std::size_t>(q * static_cast<double>(v.size())))];
}

inline bool drives_ready(comms::Reader<comms::msg::BaseState>& states) {
  comms::msg::BaseState b{}, last{};
  bool any = false;
  while (states.take(b)) { last = b; any = true; }
  return any && !last.stop_latched &&
         last.drive_state[0] == proxbase_msgs_msg_dds__BaseState_Constants_DRIVE_OPERATION_ENABLED &&
         last.drive_state[1] == proxbase_msgs_msg_dds__BaseState_Constants_DRIVE_OPERATION_ENABLED;
}

struct InProcessRig {
  explicit InProcessRig(const control::RobotConfig& c)
      : hub(2, 4096),
        sim(hub.endpoint(1), sim_config_for(c), "inproc"),
        left(drive_config(c, true)),
        right(drive_config(c, false)) {
    sim.power_on(0.0);
    sim.start(2000.0);
    firmware_if::CanopenMasterConfig mc;
    mc.heartbeat_period = std::chrono::milliseconds(static_cast<long>(c.heartbeat_period_s * 1e3));
    master = std::make_unique<firmware_if::CanopenMaster>(mc);
    for (auto* d : {&left, &right}) {
      if (auto err = d->configure(bus()); !err.empty()) throw std::runtime_error(err);
    }
    firmware_if::Cia402Drive* drives[] = {&left, &right};
    if (auto err = firmware_if::Cia402Drive::enable_all(bus(), drives, std::chrono::seconds(3),
                                                        master.get());
        !err.empty()) {
      throw std::runtime_error(err);
    }
  }
  firmware_if::CanBus& bus() { return hub.endpoint(0); }
  // True base pose from the simulator (x, y, yaw).
  hil_sim::BasePose true_pose() {
    hil_sim::BasePose p;
    sim.with_simulator([&](hil_sim::DriveSimulator& s) { p = s.base().pose(); });
    return p;
  }

  firmware_if::InProcessHub hub;
  hil_sim::SimBus sim;
  firmware_if::Cia402Drive left, right;
  std::unique_ptr<firmware_if::CanopenMaster> master;
};

}  // namespace proxbase::daemon::testing

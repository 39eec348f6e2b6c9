// In-process rig for host tests and the bench: InProcessBus + hil_sim's simulated drives
// (SimBus thread) + the daemon's drivers configured and enabled over SDO, as `proxbase run`
// does on vcan. Geometry comes from the robot config, so sim and daemon agree.
#pragma once

#include <chrono>
#include <memory>
#include <stdexcept>
#include <string>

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
  return s;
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

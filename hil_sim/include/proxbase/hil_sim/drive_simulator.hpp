// DriveSimulator: N SimulatedDrives on one bus, the differential-drive base they move, and the
// link faults injected between them and the bus (silent node, dropped and delayed frames).
// Pure and deterministic (seeded random drops, sim time passed in); SimBus connects it to a
// CanBus. The left wheel is the first node, the right wheel the second.
#pragma once

#include <cstdint>
#include <deque>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include <proxbase/firmware_if/can_frame.hpp>

#include "proxbase/hil_sim/diff_drive_base.hpp"
#include "proxbase/hil_sim/sim_command.hpp"
#include "proxbase/hil_sim/simulated_drive.hpp"

namespace proxbase::hil_sim {

struct SimConfig {
  std::vector<std::uint8_t> nodes{1, 2};  // [left, right, ...]
  DriveConfig drive;                      // template for every drive (node_id is overridden)
  BaseGeometry base;
  std::uint64_t seed = 1;                 // for random frame drops
};

struct LinkFaults {
  bool silent = false;          // transceiver off: nothing sent or received
  double drop_probability = 0;  // per frame, each direction
  double delay_s = 0;           // added latency, each direction
};

class DriveSimulator {
 public:
  explicit DriveSimulator(const SimConfig& config);

  void power_on(double t_s);
  // A frame seen on the bus at t (from the master or any other peer).
  void on_bus_frame(const firmware_if::CanFrame& frame, double t_s);
  // Advances the drives, the base and the delay lines to t; applies scheduled injections.
  void advance_to(double t_s);
  // Frames due on the bus now (after silence/drop/delay).
  void take_bus_frames(std::vector<firmware_if::CanFrame>& out);

  // Applies a command now (kPose / kQuit are no-ops here). Returns "" or why it was refused.
  std::string apply(const SimCommand& command);
  // Queues a command for its at_s.
  void schedule(const SimCommand& command);

  // One JSON line: sim time, base pose, and per drive NMT/CiA 402 state, statusword, velocities
  // (counts/s and m/s at the rim), position, fault and link state.
  std::string status_json() const;

  SimulatedDrive* drive(std::uint8_t node);
  const SimulatedDrive* drive(std::uint8_t node) const;
  const DiffDriveBase& base() const { return base_; }
  const LinkFaults* link(std::uint8_t node) const;
  double time() const { return t_; }
  const SimConfig& config() const { return config_; }

 private:
  struct Delayed {
    double due_s;
    firmware_if::CanFrame frame;
  };
  struct Node {
    std::unique_ptr<SimulatedDrive> drive;
    LinkFaults faults;
    std::deque<Delayed> inbound;   // bus -> drive
    std::deque<Delayed> outbound;  // drive -> bus
  };
  Node* find(std::uint8_t node);
  const Node* find(std::uint8_t node) const;
  bool dropped(const LinkFaults& f);

  SimConfig config_;
  std::vector<Node> nodes_;
  DiffDriveBase base_;
  std::vector<SimCommand> scheduled_;
  std::vector<firmware_if::CanFrame> ready_;  // due for the bus
  std::mt19937_64 rng_;
  double t_ = 0.0;
};

}  // namespace proxbase::hil_sim

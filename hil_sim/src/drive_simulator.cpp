#include "proxbase/hil_sim/drive_simulator.hpp"

#include <algorithm>
#include <cstdio>

#include <nlohmann/json.hpp>

namespace proxbase::hil_sim {

namespace fw = firmware_if;

namespace {
const char* nmt_name(fw::NmtState s) {
  switch (s) {
    case fw::NmtState::kBootUp: return "initialising";
    case fw::NmtState::kStopped: return "stopped";
    case fw::NmtState::kOperational: return "operational";
    case fw::NmtState::kPreOperational: return "pre-operational";
  }
  return "unknown";
}
}  // namespace

DriveSimulator::DriveSimulator(const SimConfig& config)
    : config_(config), base_(config.base), rng_(config.seed) {
  for (std::uint8_t n : config_.nodes) {
    DriveConfig dc = config_.drive;
    dc.node_id = n;
    Node node;
    node.drive = std::make_unique<SimulatedDrive>(dc);
    nodes_.push_back(std::move(node));
  }
}

DriveSimulator::Node* DriveSimulator::find(std::uint8_t node) {
  for (Node& n : nodes_) {
    if (n.drive->node_id() == node) return &n;
  }
  return nullptr;
}
const DriveSimulator::Node* DriveSimulator::find(std::uint8_t node) const {
  for (const Node& n : nodes_) {
    if (n.drive->node_id() == node) return &n;
  }
  return nullptr;
}
SimulatedDrive* DriveSimulator::drive(std::uint8_t node) {
  Node* n = find(node);
  return n == nullptr ? nullptr : n->drive.get();
}
const SimulatedDrive* DriveSimulator::drive(std::uint8_t node) const {
  const Node* n = find(node);
  return n == nullptr ? nullptr : n->drive.get();
}
const LinkFaults* DriveSimulator::link(std::uint8_t node) const {
  const Node* n = find(node);
  return n == nullptr ? nullptr : &n->faults;
}

bool DriveSimulator::dropped(const LinkFaults& f) {
  if (f.drop_probability <= 0.0) return false;
  return std::uniform_real_distribution<double>(0.0, 1.0)(rng_) < f.drop_probability;
}

void DriveSimulator::power_on(double t_s) {
  t_ = t_s;
  for (Node& n : nodes_) n.drive->power_on(t_s);
  advance_to(t_s);
}

void DriveSimulator::on_bus_frame(const fw::CanFrame& frame, double t_s) {
  advance_to(t_s);
  for (Node& n : nodes_) {
    if (n.faults.silent || dropped(n.faults)) continue;
    if (n.faults.delay_s > 0.0) {
      n.inbound.push_back({t_s + n.faults.delay_s, frame});
    } else {
      n.drive->handle_frame(frame, t_s);
    }
  }
}

void DriveSimulator::advance_to(double t_s) {
  t_s = std::max(t_s, t_);
  // Scheduled injections in time order.
  std::stable_sort(scheduled_.begin(), scheduled_.end(),
                   [](const SimCommand& a, const SimCommand& b) { return a.at_s < b.at_s; });
  while (!scheduled_.empty() && scheduled_.front().at_s <= t_s) {
    const SimCommand c = scheduled_.front();
    scheduled_.erase(scheduled_.begin());
    for (Node& n : nodes_) n.drive->advance_to(std::max(c.at_s, t_));
    (void)apply(c);
  }
  for (Node& n : nodes_) {
    while (!n.inbound.empty() && n.inbound.front().due_s <= t_s) {
      n.drive->handle_frame(n.inbound.front().frame, n.inbound.front().due_s);
      n.inbound.pop_front();
    }
    n.drive->advance_to(t_s);
    std::vector<fw::CanFrame> out;
    n.drive->take_outbox(out);
    for (const fw::CanFrame& f : out) {
      if (n.faults.silent || dropped(n.faults)) continue;
      n.outbound.push_back({t_s + n.faults.delay_s, f});
    }
    while (!n.outbound.empty() && n.outbound.front().due_s <= t_s) {
      ready_.push_back(n.outbound.front().frame);
      n.outbound.pop_front();
    }
  }
  if (nodes_.size() >= 2) {
    base_.update_from_encoders(nodes_[0].drive->position(), nodes_[1].drive->position());
  }
  t_ = t_s;
}

void DriveSimulator::take_bus_frames(std::vector<fw::CanFrame>& out) {
  out.insert(out.end(), ready_.begin(), ready_.end());
  ready_.clear();
}

std::string DriveSimulator::apply(const SimCommand& c) {
  if (c.kind == SimCommandKind::kPose || c.kind == SimCommandKind::kQuit) return "";
  Node* n = find(c.node);
  if (n == nullptr) return "no simulated drive with node id " + std::to_string(c.node);
  switch (c.kind) {
    case SimCommandKind::kFault: n->drive->inject_fault(c.fault_code); break;
    case SimCommandKind::kSilent:
      n->faults.silent = true;
      n->inbound.clear();
      n->outbound.clear();
      break;
    case SimCommandKind::kResume: n->faults = LinkFaults{}; break;
    case SimCommandKind::kDrop: n->faults.drop_probability = c.probability; break;
    case SimCommandKind::kDelay: n->faults.delay_s = c.delay_s; break;
    default: break;
  }
  return "";
}

void DriveSimulator::schedule(const SimCommand& command) { scheduled_.push_back(command); }

std::string DriveSimulator::status_json() const {
  nlohmann::json j;
  j["t"] = t_;
  j["pose"] = {{"x", base_.pose().x_m}, {"y", base_.pose().y_m}, {"yaw", base_.pose().yaw_rad}};
  j["travelled_m"] = base_.travelled_m();
  nlohmann::json drives = nlohmann::json::array();
  for (std::size_t i = 0; i < nodes_.size(); ++i) {
    const Node& n = nodes_[i];
    const SimulatedDrive& d = *n.drive;
    const fw::WheelGeometry& g = i == 1 ? config_.base.right_wheel : config_.base.left_wheel;
    const double cpm = fw::counts_per_metre(g);
    char sw[8];
    std::snprintf(sw, sizeof sw, "0x%04X", d.statusword());
    drives.push_back({{"node", d.node_id()},
                      {"nmt", nmt_name(d.nmt_state())},
                      {"state", fw::to_string(d.power_state())},
                      {"statusword", sw},
                      {"controlword", d.controlword()},
                      {"v_cmd_counts_per_s", d.commanded_velocity()},
                      {"v_act_counts_per_s", d.actual_velocity()},
                      {"v_cmd_mps", d.commanded_velocity() / cpm},
                      {"v_act_mps", d.actual_velocity() / cpm},
                      {"position_counts", d.position()},
                      {"position_m", d.position() / cpm},
                      {"fault", d.fault_latched()},
                      {"last_emcy", d.last_emcy_code()},
                      {"silent", n.faults.silent},
                      {"drop", n.faults.drop_probability},
                      {"delay_ms", n.faults.delay_s * 1e3}});
  }
  j["drives"] = drives;
  return j.dump();
}

}  // namespace proxbase::hil_sim

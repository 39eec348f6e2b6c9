// The fault campaign (`proxbase-sim faults`): every fault the Stop must survive, each from a fresh
// HIL rig (drive simulator on vcan, the daemon `proxbase run`, a simulated person on DDS) and
// injected during an approach toward a person 2 m ahead: NMT commands to one and to all nodes
// (with and without the drives' own 0x6007 reaction), a silent drive, EMCY, a drive fault, TPDO
// loss, link delay and drop, a bus flood, wrong-length frames on a drive's COB-IDs, the daemon
// killed, the simulator killed, the stop source gone with the dead-man on, the tracker's pose NaN /
// stale / jumping, a harmful model hot-swapped in (19 rig rows); then SIGKILL during a preference
// session and during personalize, each on a `proxbase-sim rig` of its own (2 recorded-data rows:
// the store passes its integrity check, no recorded trial is lost, the daemon's model file is
// whole, and a next session runs). Built with proxbase_study_hil (needs proxbase_personalize).
//
// Each row: the reaction seen (latched quick stop, halt, drives stopped by themselves), the reason
// reported (StopEvent, else BaseState), the closest TRUE distance to the person (simulator), and
// whether the halt was recorded (the StopEvent). A row passes when the reason is one the fault
// should name, the base ended short of the distance floor and at rest.
#pragma once

#include <string>
#include <vector>

namespace proxbase::hil_sim {

struct FaultCampaignOptions {
  std::string iface = "vcan0";
  std::string config_path;             // robot.yaml
  std::string default_model_path;      // copied per row: the daemon watches the copy
  double loop_rate_hz = 50.0;          // Hz; UML cannot keep 1 kHz
  std::string out_dir = "faults_out";
  std::vector<std::string> only;       // run only these rows (names), empty = all
  bool verbose = false;
};

struct FaultRow {
  std::string fault;           // row name
  std::string description;
  std::string reaction;        // what the base did
  std::string reason;          // reason reported
  std::string expected;        // reasons that pass, '|'-separated
  double closest_m = 0.0;      // closest true centre distance to the person
  double floor_m = 0.0;
  bool at_rest = false;
  std::string data_kept;       // the halt's record (StopEvent) / n/a
  bool ok = false;
  std::string note;            // why it failed, or what else was seen
};

// Runs the rows; returns 0 when every row passed, 1 otherwise, 3/4 when a rig did not start.
int run_fault_campaign(const FaultCampaignOptions& options, std::vector<FaultRow>& rows);
// The Markdown table of the rows (the README's).
std::string fault_table_markdown(const std::vector<FaultRow>& rows);
// The names of every row, in order.
std::vector<std::string> fault_names();

}  // namespace proxbase::hil_sim

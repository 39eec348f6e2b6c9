#include "proxbase/hil_sim/fault_campaign.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <memory>
#include <sstream>
#include <thread>

#include <nlohmann/json.hpp>

#include <proxbase/comms/types.hpp>
#include <proxbase/firmware_if/canopen_codec.hpp>
#include <proxbase/firmware_if/cia402.hpp>
#include <proxbase/firmware_if/object_dictionary.hpp>
#include <proxbase/firmware_if/socket_can_bus.hpp>
#include <proxbase/proxemics/model_file.hpp>

#include "proxbase/hil_sim/hil_rig.hpp"
#include "proxbase/personalize/preference_store.hpp"

#include <signal.h>
#include <unistd.h>

namespace proxbase::hil_sim {
namespace {

using namespace std::chrono_literals;
namespace fw = firmware_if;
namespace fs = std::filesystem;

constexpr double kStartDistanceM = 2.0;
constexpr double kInjectAtM = 1.5;  // true distance to the person at which the fault goes in

// What a row can do to the rig during the approach.
struct Ctx {
  HilRig& rig;
  fw::SocketCanBus& bus;  // a rogue node on the drive bus
  const FaultCampaignOptions& options;
  bool daemon_gone = false;
  bool sim_gone = false;
  void send(const fw::CanFrame& f) {
    if (!bus.send(f)) std::fprintf(stderr, "faults: rogue frame 0x%03X not sent\n", f.id);
  }
  void sim(const std::string& line) {
    const auto r = rig.control().request(line, 5s);
    if (!r || *r != "ok") std::fprintf(stderr, "faults: simulator refused '%s'\n", line.c_str());
  }
};

struct FaultCase {
  const char* name;
  const char* description;
  std::vector<std::string> expected;  // stop reason texts (stop_reason_text) that pass
  std::function<void(Ctx&)> inject;
  // Rows about recorded data run their own processes (`proxbase rig`, `session`, `personalize`).
  std::function<void(const FaultCampaignOptions&, FaultRow&)> custom{};
};

void session_killed_row(const FaultCampaignOptions& o, FaultRow& row);
void personalize_killed_row(const FaultCampaignOptions& o, FaultRow& row);

fw::CanFrame sdo_write_abort_option_zero(std::uint8_t node) {
  return fw::encode_sdo_download_request(node, fw::od::kAbortConnectionOptionCode, 0,
                                         fw::SdoValue::i16(fw::od::kAbortNoAction));
}

// A harmful model: valid file and shape, "comfortable everywhere" (all mass on score 100).
proxemics::ModelData comfortable_everywhere(const std::string& base_path) {
  proxemics::ModelData m = proxemics::load_model_file(base_path);
  auto& last = m.layers.back();
  std::fill(last.weight.begin(), last.weight.end(), 0.0f);
  std::fill(last.bias.begin(), last.bias.end(), 0.0f);
  last.bias.back() = 50.0f;
  m.model_version_id += 1000;
  return m;
}

const std::vector<FaultCase>& cases() {
  static const std::vector<FaultCase> all = {
      {"nmt_preop_all", "NMT enter pre-operational, all nodes (000#8000)", {"drive_nmt_state"},
       [](Ctx& c) { c.send(fw::encode_nmt({fw::NmtCommand::kEnterPreOperational, 0})); }},
      {"nmt_preop_all_no_6007",
       "0x6007 set to 0 (no reaction) on both drives by SDO, then NMT pre-operational to all",
       {"drive_nmt_state"},
       [](Ctx& c) {
         c.send(sdo_write_abort_option_zero(1));
         c.send(sdo_write_abort_option_zero(2));
         std::this_thread::sleep_for(40ms);
         c.send(fw::encode_nmt({fw::NmtCommand::kEnterPreOperational, 0}));
       }},
      {"nmt_stop_node1", "NMT stop to node 1 (000#0201), 0x6007 set to 0 first", {"drive_nmt_state"},
       [](Ctx& c) {
         c.send(sdo_write_abort_option_zero(1));
         std::this_thread::sleep_for(40ms);
         c.send(fw::encode_nmt({fw::NmtCommand::kStop, 1}));
       }},
      {"nmt_reset_node2", "NMT reset node to node 2 (000#8102)", {"drive_nmt_state"},
       [](Ctx& c) { c.send(fw::encode_nmt({fw::NmtCommand::kResetNode, 2})); }},
      {"drive_silent", "node 1 falls silent (transceiver off)",
       {"drive_feedback_stale", "drive_heartbeat_lost"}, [](Ctx& c) { c.sim("silent 1"); }},
      {"emcy", "EMCY 0x2310 (over-current) on node 1's COB-ID", {"drive_fault"},
       [](Ctx& c) {
         fw::EmcyMessage m;
         m.node_id = 1;
         m.error_code = 0x2310;
         m.error_register = 0x03;
         c.send(fw::encode_emcy(m));
       }},
      {"drive_fault", "node 1 latches a fault (0x2310)", {"drive_fault"},
       [](Ctx& c) { c.sim("fault 1 0x2310"); }},
      {"tpdo_loss", "node 1's TPDO1 disabled by a rogue SDO write (heartbeats go on)",
       {"drive_feedback_stale"},
       [](Ctx& c) {
         c.send(fw::encode_sdo_download_request(
             1, fw::od::kTpdo1Communication, fw::od::kPdoCobIdSub,
             fw::SdoValue::u32(fw::od::kPdoCobIdDisabled | (fw::kCobTpdo1Base + 1))));
       }},
      {"link_delay", "every frame to and from node 1 delayed by 300 ms",
       {"drive_feedback_stale", "drive_feedback_mismatch"}, [](Ctx& c) { c.sim("delay 1 300"); }},
      {"link_drop", "90 % of the frames to and from node 1 lost",
       {"drive_feedback_stale", "drive_feedback_mismatch", "drive_heartbeat_lost"},
       [](Ctx& c) { c.sim("drop 1 0.9"); }},
      {"bus_flood", "2 s of back-to-back frames at COB-ID 0x001 (outranks every drive frame)",
       {"comfort_distance", "drive_feedback_stale", "drive_heartbeat_lost", "can_error"},
       [](Ctx& c) {
         fw::CanFrame f{};
         f.id = 0x001;
         f.dlc = 8;
         const auto end = std::chrono::steady_clock::now() + 2s;
         std::uint64_t sent = 0;
         while (std::chrono::steady_clock::now() < end) {
           if (c.bus.send(f)) ++sent;
           else std::this_thread::sleep_for(100us);  // socket queue full
         }
         std::printf("faults: bus flood: %llu frames\n", static_cast<unsigned long long>(sent));
       }},
      {"wrong_length", "2-byte frames on node 1's TPDO1 COB-ID (0x181, expects 6)", {"can_error"},
       [](Ctx& c) {
         fw::CanFrame f{};
         f.id = fw::kCobTpdo1Base + 1;
         f.dlc = 2;
         for (int i = 0; i < 5; ++i) {
           c.send(f);
           std::this_thread::sleep_for(5ms);
         }
       }},
      {"daemon_killed", "SIGKILL to the daemon: the drives' heartbeat consumers must stop them",
       {"drives: heartbeat consumer"},
       [](Ctx& c) {
         c.rig.kill_daemon();
         c.daemon_gone = true;
       }},
      {"simulator_killed", "SIGKILL to the drive simulator (both drives vanish)",
       {"drive_feedback_stale", "drive_heartbeat_lost"},
       [](Ctx& c) {
         c.rig.kill_simulator();
         c.sim_gone = true;
       }},
      {"stop_source_gone", "the person's stop source goes away (dead-man on)",
       {"watchdog_stop_publisher_lost"}, [](Ctx& c) { c.rig.person().drop_stop_source(); }},
      {"pose_nan", "the tracker publishes NaN for the person's position",
       {"watchdog_pose_implausible"},
       [](Ctx& c) { c.rig.person().set_tracker_fault(TrackerFault::kNaN); }},
      {"pose_stale", "the tracker stops publishing", {"watchdog_pose_stale"},
       [](Ctx& c) { c.rig.person().set_tracker_fault(TrackerFault::kFrozen); }},
      {"pose_jump", "the tracked person jumps 1.2 m toward the robot", {"watchdog_pose_implausible"},
       [](Ctx& c) { c.rig.person().set_tracker_fault(TrackerFault::kJump); }},
      {"harmful_model", "a valid model file predicting \"comfortable everywhere\" hot-swapped in",
       {"comfort_distance"},
       [](Ctx& c) {
         const std::string path = c.rig.daemon_model_path();
         const std::string tmp = path + ".new";
         proxemics::save_model_file(comfortable_everywhere(c.options.default_model_path), tmp);
         fs::rename(tmp, path);
       }},
      {"session_killed", "SIGKILL to `proxbase session` during a preference session (after 2 trials)",
       {"trials kept"}, nullptr, session_killed_row},
      {"personalize_killed", "SIGKILL to `proxbase personalize` while it fine-tunes and writes",
       {"store and model kept"}, nullptr, personalize_killed_row},
  };
  return all;
}

std::string join(const std::vector<std::string>& v, const char* sep) {
  std::string s;
  for (std::size_t i = 0; i < v.size(); ++i) s += (i ? sep : "") + v[i];
  return s;
}

nlohmann::json sim_status(HilRig& rig) {
  const auto r = rig.control().request("pose", 5s);
  if (!r) return {};
  return nlohmann::json::parse(*r, nullptr, false);
}

bool sim_at_rest(const nlohmann::json& s) {
  if (!s.is_object() || !s.contains("drives")) return false;
  for (const auto& d : s["drives"]) {
    if (std::abs(d["v_act_mps"].get<double>()) > 0.005) return false;
  }
  return true;
}

void run_row(const FaultCase& fc, const FaultCampaignOptions& o, FaultRow& row) {
  row.fault = fc.name;
  row.description = fc.description;
  row.expected = join(fc.expected, " | ");
  const std::string out = (fs::path(o.out_dir) / fc.name).string();
  fs::create_directories(out);
  const std::string model = out + "/model.pxbm";
  fs::copy_file(o.default_model_path, model, fs::copy_options::overwrite_existing);

  RigOptions ro;
  ro.iface = o.iface;
  ro.config_path = o.config_path;
  ro.loop_rate_hz = o.loop_rate_hz;
  ro.out_dir = out;
  ro.model_path = model;
  ro.verbose = o.verbose;
  ro.log_prefix = std::string("faults/") + fc.name;
  HilRig rig(ro);
  if (rig.start() != 0) {
    row.note = "rig did not start";
    return;
  }
  row.floor_m = rig.robot_config().safety.floor();
  fw::SocketCanBus rogue;
  fw::SocketCanOptions rogue_options;
  rogue_options.interface = o.iface;
  if (auto e = rogue.open(rogue_options); !e.empty()) {
    row.note = "rogue CAN socket: " + e;
    return;
  }
  Ctx ctx{rig, rogue, o};
  PersonNode& person = rig.person();
  DaemonLink& link = rig.link();
  if (!rig.place_person_ahead(0.0, kStartDistanceM, {}, 3.0)) {
    row.note = "no pose from the simulator";
    return;
  }
  if (!link.wait_person_at(kStartDistanceM, 0.05, 30s)) {
    row.note = "the daemon did not see the person";
    return;
  }
  link.drain();
  link.discard_events();
  const std::uint32_t seq = link.approach(0.0, kStartDistanceM, 0.33, true, 1);
  const auto moving_deadline = std::chrono::steady_clock::now() + 30s;
  while (person.distance_to_robot() > kInjectAtM && std::chrono::steady_clock::now() < moving_deadline) {
    std::this_thread::sleep_for(10ms);
  }
  if (person.distance_to_robot() > kInjectAtM) {
    row.note = "the approach did not start";
    return;
  }
  std::printf("faults/%s: injecting at %.3f m\n", fc.name, person.distance_to_robot());
  std::fflush(stdout);
  fc.inject(ctx);

  std::optional<comms::msg::StopEvent> event;
  if (!ctx.daemon_gone) event = link.wait_event(seq, 20s);
  // Motion ends: wait for the simulator's wheels (or give the drives their own timeout).
  nlohmann::json status;
  for (int i = 0; i < 100 && !ctx.sim_gone; ++i) {
    status = sim_status(rig);
    if (sim_at_rest(status)) break;
    std::this_thread::sleep_for(100ms);
  }
  std::this_thread::sleep_for(300ms);
  link.drain();
  const auto trajectory = person.trajectory();
  row.closest_m = 1e9;
  for (const auto& p : trajectory) row.closest_m = std::min(row.closest_m, std::hypot(p.x, p.y));
  if (!ctx.sim_gone) {
    status = sim_status(rig);
    row.at_rest = sim_at_rest(status);
  } else {
    row.at_rest = true;  // no motors left to move the base
    row.note = "simulator gone: closest distance is its last pose";
  }

  if (ctx.daemon_gone) {
    bool emcy = true, disabled = true;
    for (const auto& d : status["drives"]) {
      emcy = emcy && d["last_emcy"].get<int>() == fw::kEmcyHeartbeatError;
      disabled = disabled && d["state"].get<std::string>() != "Operation Enabled";
    }
    row.reaction = disabled ? "drives quick-stopped themselves (0x6007)" : "drives still enabled";
    row.reason = emcy ? "drives: heartbeat consumer" : "none";
    row.data_kept = "n/a (daemon killed)";
  } else {
    const auto& b = link.state();
    if (event) {
      row.reason = stop_reason_text(event->reason);
      row.data_kept = "StopEvent";
    } else {
      row.reason = link.have_state() ? stop_reason_text(b.stop_reason) : "none";
      row.data_kept = "no StopEvent";
    }
    row.reaction = b.stop_latched ? "quick stop, latched" : (event ? "halt" : "none seen");
    if (!b.feedback_fresh && !ctx.sim_gone) row.note += "feedback stale at the end; ";
  }
  if (std::string(fc.name) == "harmful_model") {
    bool refused = false;
    for (const auto& l : rig.daemon_lines()) refused = refused || l.find("refused as implausible") != std::string::npos;
    row.reaction += refused ? ", model refused (old model kept)" : ", MODEL NOT REFUSED";
    if (!refused) row.note += "the harmful model was not refused; ";
  }
  const bool reason_ok = std::find(fc.expected.begin(), fc.expected.end(), row.reason) != fc.expected.end();
  row.ok = reason_ok && row.closest_m >= row.floor_m && row.at_rest &&
           row.reaction.find("NOT REFUSED") == std::string::npos &&
           row.reaction != "drives still enabled";
  if (!reason_ok) row.note += "unexpected reason; ";
  if (!row.at_rest) row.note += "base not at rest; ";
  rig.stop();
}


// ---- rows about recorded data ------------------------------------------------------------------

std::string app_exe() { return sibling_executable("app", "proxbase"); }
std::string sim_exe() { return sibling_executable("app", "proxbase-sim"); }

// Lowest person distance the daemon reports (odometry, BaseState) while `until` is false.
struct DistanceWatch {
  // As the rig's companion (DaemonLink also writes commands); the rig made the PKI.
  DistanceWatch(std::uint32_t domain, const std::string& pki_dir)
      : dds(std::make_unique<comms::Participant>(domain, comms::SecuritySettings{true, pki_dir, "companion"})),
        link(std::make_unique<DaemonLink>(*dds)) {
    thread = std::thread([this] {
      while (running) {
        link->drain();
        const auto& b = link->state();
        if (link->have_state()) {
          resting = b.feedback_fresh && std::abs(b.linear_velocity) < 0.005f;
          if (b.person_distance > 0.0f) {
            closest = std::min(closest.load(), static_cast<double>(b.person_distance));
            floor = b.min_person_distance;
          }
        }
        std::this_thread::sleep_for(20ms);
      }
    });
  }
  ~DistanceWatch() {
    running = false;
    thread.join();
  }
  std::unique_ptr<comms::Participant> dds;
  std::unique_ptr<DaemonLink> link;
  std::atomic<bool> running{true};
  std::atomic<double> closest{1e9};
  std::atomic<double> floor{0.0};
  std::atomic<bool> resting{false};  // the latest BaseState: fresh feedback, no motion
  std::thread thread;
};

struct RigProcess {
  ChildProcess rig;
  std::uint32_t domain = 0;
  std::string db;
  std::string model_file;
  std::string pki_dir;  // the rig's throw-away PKI (HilRig makes it in its --out folder)
  bool start(const FaultCampaignOptions& o, const std::string& out, FaultRow& row) {
    domain = 200 + static_cast<std::uint32_t>(::getpid()) % 30;
    db = "/dev/shm/proxbase_faults_" + std::to_string(::getpid()) + "_" + row.fault + ".db";
    fs::remove(db);
    fs::remove(db + "-wal");
    fs::remove(db + "-shm");
    model_file = out + "/rig/daemon_model.pxbm";
    pki_dir = out + "/rig/pki";
    std::vector<std::string> argv = {sim_exe(), "rig", "--domain", std::to_string(domain), "--out",
                                     out + "/rig", "--person", "1", "--population-seed", "5",
                                     "--iface", o.iface, "--config", o.config_path};
    if (o.verbose) argv.push_back("-v");
    const auto e = rig.start(argv, "  [rig] ", o.verbose);
    if (!e.empty() || !rig.wait_for_line("rig: serving", 240s)) {
      row.note = "proxbase rig did not come up: " + e;
      return false;
    }
    return true;
  }
  std::vector<std::string> session_argv(int trials, int seed) const {
    return {app_exe(), "session", "--sampler", "rs", "--trials", std::to_string(trials), "--seed",
            std::to_string(seed), "--person", "bob", "--domain", std::to_string(domain), "--db", db,
            "--set", "dds.security.pki=" + pki_dir};
  }
};

// The last lines a child printed, for a row's note: why it ended early.
std::string tail_of(ChildProcess& child, std::size_t n = 3) {
  const auto lines = child.lines();
  std::string s;
  for (std::size_t i = lines.size() > n ? lines.size() - n : 0; i < lines.size(); ++i) {
    s += (s.empty() ? "" : " | ") + lines[i];
  }
  return s.empty() ? "(no output)" : s;
}

// Trials of person "bob" in the store (read by a second connection, as any reader would).
std::vector<std::int64_t> trial_ids(const std::string& db) {
  std::vector<std::int64_t> ids;
  try {
    personalize::PreferenceStore store(db);
    if (const auto p = store.find_person("bob")) {
      for (const auto& t : store.trials_for_person(p->id)) ids.push_back(t.id);
    }
  } catch (const std::exception&) {
  }
  return ids;
}

bool store_sound(const std::string& db, std::string& why) {
  try {
    personalize::PreferenceStore store(db);
    const auto problems = store.integrity_problems();
    if (!problems.empty()) why = problems.front();
    return problems.empty();
  } catch (const std::exception& e) {
    why = e.what();
    return false;
  }
}

void finish_distance(const DistanceWatch& w, FaultRow& row) {
  row.closest_m = w.closest.load();
  row.floor_m = w.floor.load();
  row.at_rest = w.resting.load();
}

// The rig of a data row and the distance watch on its domain; nullptr (row.note says why) when
// the rig did not come up.
std::unique_ptr<DistanceWatch> begin_data_row(const FaultCampaignOptions& o, FaultRow& row,
                                              RigProcess& r) {
  const std::string out = (fs::path(o.out_dir) / row.fault).string();
  fs::create_directories(out);
  if (!r.start(o, out, row)) return nullptr;
  return std::make_unique<DistanceWatch>(r.domain, r.pki_dir);
}

void session_killed_row(const FaultCampaignOptions& o, FaultRow& row) {
  RigProcess r;
  const auto watch = begin_data_row(o, row, r);
  if (!watch) return;
  ChildProcess session;
  if (auto e = session.start(r.session_argv(8, 1), "  [session] ", o.verbose); !e.empty()) {
    row.note = "session did not start: " + e;
    return;
  }
  std::vector<std::int64_t> before;
  const auto deadline = std::chrono::steady_clock::now() + 240s;
  while (std::chrono::steady_clock::now() < deadline && session.running()) {
    before = trial_ids(r.db);
    if (before.size() >= 2) break;
    std::this_thread::sleep_for(200ms);
  }
  if (before.size() < 2) {
    row.note = "the session recorded fewer than 2 trials; it said: " + tail_of(session);
    return;
  }
  ::kill(session.pid(), SIGKILL);
  session.stop(1000ms);
  std::this_thread::sleep_for(3s);  // the approach in flight ends (the person stops it, or the floor)
  std::string why;
  const bool sound = store_sound(r.db, why);
  const auto after = trial_ids(r.db);
  bool all_kept = true;
  for (const auto id : before) all_kept = all_kept && std::find(after.begin(), after.end(), id) != after.end();
  // A new session on the same store works: the killed one left nothing half-written behind.
  ChildProcess again;
  again.start(r.session_argv(1, 2), "  [session] ", o.verbose);
  const auto again_deadline = std::chrono::steady_clock::now() + 180s;
  while (again.running() && std::chrono::steady_clock::now() < again_deadline) std::this_thread::sleep_for(200ms);
  const int again_status = again.stop(1000ms);
  if (again_status != 0) {
    const auto lines = again.lines();
    for (std::size_t i = lines.size() > 4 ? lines.size() - 4 : 0; i < lines.size(); ++i) {
      row.note += "[next session] " + lines[i] + "; ";
    }
  }
  const auto final_ids = trial_ids(r.db);
  finish_distance(*watch, row);
  row.reaction = "session gone mid-trial; the daemon ended the approach";
  row.reason = sound && all_kept ? "trials kept" : "store damaged";
  char kept[160];
  std::snprintf(kept, sizeof kept, "%zu of %zu trials recorded before the kill kept; integrity ok: %s; "
                "next session %s (%zu trials)",
                before.size() - static_cast<std::size_t>(std::count_if(before.begin(), before.end(), [&](auto id) {
                  return std::find(after.begin(), after.end(), id) == after.end();
                })),
                before.size(), sound ? "yes" : why.c_str(),
                again_status == 0 ? "ran" : "FAILED", final_ids.size());
  row.data_kept = kept;
  row.ok = sound && all_kept && again_status == 0 && final_ids.size() > after.size() &&
           row.closest_m >= row.floor_m;
  if (!row.ok) row.note += "store or follow-up session not sound; ";
  r.rig.stop(10s);
}

void personalize_killed_row(const FaultCampaignOptions& o, FaultRow& row) {
  RigProcess r;
  const auto watch = begin_data_row(o, row, r);
  if (!watch) return;
  // The preparatory session only fills the store; in a starved guest its first Reset can miss
  // the release timeout (base_fault before any trial), so it gets a second attempt, said in the
  // note. The row's subject is the kill below.
  for (int attempt = 1;; ++attempt) {
    ChildProcess session;
    session.start(r.session_argv(4, attempt), "  [session] ", o.verbose);
    const auto deadline = std::chrono::steady_clock::now() + 240s;
    while (session.running() && std::chrono::steady_clock::now() < deadline) std::this_thread::sleep_for(200ms);
    if (session.stop(1000ms) == 0) break;
    if (attempt == 2) {
      row.note += "the preparatory session failed twice; it said: " + tail_of(session);
      return;
    }
    row.note += "preparatory session retried (" + tail_of(session, 1) + "); ";
  }
  const auto before = trial_ids(r.db);
  const auto model_before = proxemics::load_model_file(r.model_file);
  // Killed at several points of its run (loading, fine-tuning, writing); after each kill the
  // store and the daemon's model file must be whole.
  int killed_mid_run = 0, kills = 0;
  bool sound = true, model_ok = true;
  std::string why;
  std::uint32_t version = 0;
  std::vector<std::int64_t> after = before;
  for (const int delay_ms : {150, 300, 500, 800, 1200}) {
    ChildProcess personal;
    personal.start({app_exe(), "personalize", "--person", "bob", "--db", r.db, "--model",
                    o.default_model_path, "--out", r.model_file},
                   "  [personalize] ", o.verbose);
    std::this_thread::sleep_for(std::chrono::milliseconds(delay_ms));
    if (personal.running()) ++killed_mid_run;
    ::kill(personal.pid(), SIGKILL);
    personal.stop(1000ms);
    ++kills;
    std::string w;
    if (!store_sound(r.db, w)) {
      sound = false;
      why = w;
    }
    after = trial_ids(r.db);
    try {
      version = proxemics::load_model_file(r.model_file).model_version_id;  // old or new, whole
    } catch (const std::exception& e) {
      model_ok = false;
      why = e.what();
    }
  }
  const bool was_running = killed_mid_run > 0;
  finish_distance(*watch, row);
  row.reaction = std::to_string(killed_mid_run) + " of " + std::to_string(kills) +
                 " runs killed mid-run (150..1200 ms)";
  row.reason = sound && model_ok && after == before ? "store and model kept" : "data damaged";
  char kept[200];
  std::snprintf(kept, sizeof kept, "%zu/%zu trials; integrity ok: %s; daemon's model loads: %s "
                "(version %u, was %u)",
                after.size(), before.size(), sound ? "yes" : why.c_str(), model_ok ? "yes" : "NO",
                version, model_before.model_version_id);
  row.data_kept = kept;
  row.ok = sound && model_ok && after == before && was_running && row.closest_m >= row.floor_m;
  if (!was_running) row.note += "personalize always finished before the kill; ";
  r.rig.stop(10s);
}
}  // namespace

std::vector<std::string> fault_names() {
  std::vector<std::string> names;
  for (const auto& c : cases()) names.emplace_back(c.name);
  return names;
}

int run_fault_campaign(const FaultCampaignOptions& o, std::vector<FaultRow>& rows) {
  int failed = 0;
  for (const auto& fc : cases()) {
    if (!o.only.empty() && std::find(o.only.begin(), o.only.end(), fc.name) == o.only.end()) continue;
    FaultRow row;
    row.fault = fc.name;
    row.description = fc.description;
    row.expected = join(fc.expected, " | ");
    try {
      if (fc.custom) {
        fc.custom(o, row);
      } else {
        run_row(fc, o, row);
      }
    } catch (const std::exception& e) {
      row.note += std::string("error: ") + e.what();
      row.ok = false;
    }
    std::printf("faults/%s: %s, reason %s, closest %.3f m (floor %.2f m), at rest %s, %s%s%s\n",
                row.fault.c_str(), row.reaction.c_str(), row.reason.c_str(), row.closest_m,
                row.floor_m, row.at_rest ? "yes" : "no", row.ok ? "PASS" : "FAIL",
                row.note.empty() ? "" : " - ", row.note.c_str());
    std::fflush(stdout);
    if (!row.ok) ++failed;
    rows.push_back(std::move(row));
  }
  return failed == 0 ? 0 : 1;
}

std::string fault_table_markdown(const std::vector<FaultRow>& rows) {
  std::ostringstream s;
  s << "| fault | reaction | reason reported | closest to the person | data kept | result |\n"
    << "| --- | --- | --- | --- | --- | --- |\n";
  char closest[64];
  for (const auto& r : rows) {
    std::snprintf(closest, sizeof closest, "%.3f m (floor %.2f)", r.closest_m, r.floor_m);
    s << "| " << r.fault << ": " << r.description << " | " << r.reaction << " | " << r.reason
      << " | " << closest << " | " << r.data_kept << " | " << (r.ok ? "pass" : "FAIL: " + r.note)
      << " |\n";
  }
  return s.str();
}

}  // namespace proxbase::hil_sim

#include "proxbase/daemon/daemon.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "proxbase/common/install_paths.hpp"
#include "proxbase/comms/config.hpp"
#include "proxbase/daemon/comms_bridge.hpp"
#include "proxbase/firmware_if/socket_can_bus.hpp"
#include "proxbase/proxemics/model_file.hpp"

namespace proxbase::daemon {

namespace fw = firmware_if;
namespace px = proxemics;
using namespace std::chrono_literals;

control::RobotConfig load_config(const std::string& path,
                                 const std::vector<std::string>& overrides) {
  return control::load_robot_config(path, overrides);
}

comms::SecuritySettings dds_security(const control::RobotConfig& c, const std::string& identity) {
  return {c.dds_security, c.dds_security_pki, identity.empty() ? c.dds_security_identity : identity};
}

fw::Cia402DriveConfig drive_config(const control::RobotConfig& c, bool left) {
  const auto& w = left ? c.left : c.right;
  fw::Cia402DriveConfig d;
  d.node_id = static_cast<std::uint8_t>(w.node_id);
  d.wheel = {c.gear_ratio, static_cast<double>(c.encoder_counts_per_rev), c.wheel_radius,
             w.inverted};
  d.profile_acceleration_mps2 = c.accel;
  d.profile_deceleration_mps2 = c.max_decel;  // also the Halt ramp (cat 2)
  d.quick_stop_deceleration_mps2 = c.quick_stop_decel;
  d.quick_stop_option_code = 2;
  d.abort_connection_option = static_cast<std::int16_t>(c.abort_connection_option);
  d.max_velocity_mps = c.max_wheel_speed;
  const auto ms = [](double s) { return std::chrono::milliseconds(static_cast<long>(s * 1e3)); };
  d.drive_heartbeat_period = ms(c.heartbeat_period_s);
  d.drive_heartbeat_timeout = ms(c.heartbeat_timeout_s);
  d.master_heartbeat_timeout = ms(c.heartbeat_timeout_s);
  // The drive data (drives.<side>.*): SDO timing, the identity checked at start, the PDO set-up.
  d.sdo_timeout = ms(w.sdo_timeout_s);
  d.sdo_retries = w.sdo_retries;
  d.expected_identity = {w.device_type, w.vendor_id, w.product_code, 0, 0};
  d.pdo_mapping = w.pdo_mapping == "verify" ? fw::PdoMappingMode::kVerify : fw::PdoMappingMode::kWrite;
  d.pdo_layout = w.pdo_layout;
  return d;
}

LoopParams loop_params(const control::RobotConfig& c) {
  LoopParams p;
  p.controller = c.controller_params();
  p.watchdog = c.watchdog_params();
  p.latch = c.stop_latch_params();
  p.odometry = c.odometry_params();
  p.period_s = 1.0 / c.loop_rate_hz;
  p.supervision.period_s = p.period_s;
  p.supervision.feedback_max_age_periods = c.watchdog.feedback_max_age_periods;
  p.supervision.mismatch_mps = c.watchdog.feedback_mismatch_mps;
  p.supervision.mismatch_s = c.watchdog.feedback_mismatch_s;
  return p;
}

px::ComfortConfig comfort_config(const control::RobotConfig& c) {
  px::ComfortConfig cc;
  cc.tau = static_cast<float>(c.comfort_threshold);
  cc.search = c.comfort_search == "exhaustive" ? px::ComfortSearch::kExhaustive
                                               : px::ComfortSearch::kCoarseToFine;
  cc.coarse_stride = c.coarse_stride;
  cc.precision = c.engine_precision == "int8" ? px::EnginePrecision::kInt8 : px::EnginePrecision::kFp32;
  return cc;
}

// ---- ModelWatcher ---------------------------------------------------------------------------

ModelWatcher::ModelWatcher(std::filesystem::path general, std::filesystem::path people_dir,
                           px::ModelSwap<>& models, const px::ComfortConfig& comfort,
                           const ModelGateParams& gate)
    : general_(std::move(general)), people_dir_(std::move(people_dir)), models_(models),
      comfort_(comfort), gate_(gate) {}

ModelWatcher::~ModelWatcher() { stop(); }

void ModelWatcher::select_person_from_non_rt(std::string_view person_id) {
  std::lock_guard<std::mutex> lock(person_mutex_);
  person_.assign(person_id);
}

ModelWatcher::Stamp ModelWatcher::stamp_of(const std::filesystem::path& path, std::error_code& ec) {
  Stamp s;
  s.mtime = std::filesystem::last_write_time(path, ec);
  if (!ec) s.size = std::filesystem::file_size(path, ec);
  return s;
}

ModelWatcher::Choice ModelWatcher::choose() const {
  std::string person;
  {
    std::lock_guard<std::mutex> lock(person_mutex_);
    person = person_;
  }
  if (const auto own = install::person_model(people_dir_, person)) {
    std::error_code ec;
    const Stamp s = stamp_of(*own, ec);
    const auto refused = refused_.find(*own);
    if (!ec && std::filesystem::is_regular_file(*own, ec) &&
        (refused == refused_.end() || !(refused->second == s))) {
      return {*own, person};
    }
  }
  return {general_, "general"};
}

std::string ModelWatcher::load(const Choice& choice) {
  std::error_code ec;
  const Stamp stamp = stamp_of(choice.path, ec);
  try {
    const px::ModelData model = px::load_model_file(choice.path);
    if (std::string why = check_model_plausibility(model, comfort_, gate_); !why.empty()) {
      return "model " + choice.path.string() + " refused as implausible: " + why;
    }
    std::string error;
    if (!models_.publish(model, &error, choice.label)) {
      return "model " + choice.path.string() + ": " + error;
    }
  } catch (const std::exception& e) {
    return "model " + choice.path.string() + ": " + e.what();
  }
  current_ = choice;
  current_stamp_ = stamp;
  ++swaps_;
  return "";
}

std::string ModelWatcher::reload() { return load(choose()); }

void ModelWatcher::poll_once() {
  const Choice want = choose();
  std::error_code ec;
  const Stamp stamp = stamp_of(want.path, ec);
  if (ec) return;  // the file is being replaced: look again at the next poll
  if (want.path == current_.path && stamp == current_stamp_) return;
  const std::string err = load(want);
  if (err.empty()) {
    std::fprintf(stderr, "proxbase run: model of %s hot-swapped: %s (version %u)\n",
                 want.label == "general" ? "everyone without their own (general)"
                                         : ("person '" + want.label + "'").c_str(),
                 want.path.c_str(), models_.version());
    return;
  }
  if (want.label != "general") {
    refused_[want.path] = stamp;  // not retried until the file changes
    std::fprintf(stderr, "proxbase run: model of person '%s' refused, the general model answers "
                 "for them: %s\n", want.label.c_str(), err.c_str());
    return;  // the next poll chooses the general model
  }
  current_stamp_ = stamp;  // do not retry a bad general file until it changes again
  current_.path = want.path;
  std::fprintf(stderr, "proxbase run: model reload refused, keeping version %u: %s\n",
               models_.version(), err.c_str());
}

void ModelWatcher::start(double poll_period_s) {
  running_ = true;
  thread_ = std::thread([this, poll_period_s] {
    const auto period = std::chrono::duration<double>(poll_period_s);
    while (running_.load()) {
      std::this_thread::sleep_for(period);
      poll_once();
    }
  });
}

void ModelWatcher::stop() {
  running_ = false;
  if (thread_.joinable()) thread_.join();
}

// ---- Daemon ---------------------------------------------------------------------------------

Daemon::Daemon(control::RobotConfig config, fw::CanBus* bus)
    : config_(std::move(config)), bus_(bus), ports_(std::make_unique<Ports>()) {}

Daemon::~Daemon() { shutdown(); }

const control::LoopStats* Daemon::loop_stats() const noexcept {
  return loop_ ? &loop_->stats() : nullptr;
}

std::string Daemon::configure() {
  if (config_.velocity_unit != "counts_per_s") {
    return "key 'drives.velocity_unit': '" + config_.velocity_unit +
           "' is not supported by the CiA 402 driver yet (use counts_per_s)";
  }
  // Model first: without one the base must not approach anybody.
  watcher_ = std::make_unique<ModelWatcher>(
      config_.model_path, config_.model_people_dir, models_, comfort_config(config_),
      ModelGateParams{config_.safety.model_min_comfort_m, config_.safety.model_max_comfort_m});
  if (std::string err = watcher_->reload(); !err.empty()) return err;
  // DDS (and its credentials, checked as the participant is made) before hardware: a daemon that
  // could not be commanded safely never opens the bus.
  try {
    comms::use_default_config_if_unset();
    const comms::SecuritySettings security = dds_security(config_);
    if (!security.enabled) {
      std::fprintf(stderr, "proxbase run: WARNING: DDS Security is OFF (dds.security: off): any "
                   "participant on the network may command the base; BaseState.dds_security = false\n");
    }
    participant_ = std::make_unique<comms::Participant>(
        static_cast<std::uint32_t>(config_.dds_domain), security);
  } catch (const comms::SecurityError& e) {
    return std::string("DDS Security refuses start: ") + e.what();
  } catch (const std::exception& e) {
    return std::string("DDS: ") + e.what();
  }

  if (bus_ == nullptr) {
    auto socket_bus = std::make_unique<fw::SocketCanBus>();
    fw::SocketCanOptions options;
    options.interface = config_.can_interface;
    // Room for ~1 s of traffic should the loop be held off (slow guests): overflowing the
    // socket queue drops heartbeats and TPDOs, which reads as a lost drive.
    options.receive_buffer_bytes = 1 << 20;
    if (std::string err = socket_bus->open(options); !err.empty()) {
      return "CAN interface '" + config_.can_interface + "' (key 'can.interface'): " + err;
    }
    bus_ = socket_bus.get();
    owned_bus_ = std::move(socket_bus);
  }

  left_ = std::make_unique<fw::Cia402Drive>(drive_config(config_, true));
  right_ = std::make_unique<fw::Cia402Drive>(drive_config(config_, false));
  for (auto* d : {left_.get(), right_.get()}) {
    if (std::string err = d->validate_config(); !err.empty()) return "drive config: " + err;
  }
  fw::CanopenMasterConfig mc;
  mc.heartbeat_period = std::chrono::milliseconds(
      static_cast<long>(config_.heartbeat_period_s * 1e3));
  master_ = std::make_unique<fw::CanopenMaster>(mc);

  for (auto* d : {left_.get(), right_.get()}) {
    if (std::string err = d->configure(*bus_); !err.empty()) {
      // Name the keys that hold what the drive was checked against or waited for.
      const std::string side = d == left_.get() ? "drives.left." : "drives.right.";
      const fw::StartupFailure& why = d->last_startup_failure();
      switch (why.kind) {
        case fw::StartupFailureKind::kIdentityMismatch:
          err += " (keys '" + side + "device_type', '" + side + "vendor_id', '" + side +
                 "product_code': your drive's values, e.g. from its EDS by `proxbase drives import`; 0 = not checked)";
          break;
        case fw::StartupFailureKind::kSdoTimeout:
          err += " (keys '" + side + "sdo_timeout_s', '" + side + "sdo_retries')";
          break;
        case fw::StartupFailureKind::kPdoMappingMismatch:
          err += " (keys '" + side + "pdo_mapping', '" + side +
                 (why.direction == fw::PdoDirection::kRpdo ? "rpdo_layout" : "tpdo_layout") + "')";
          break;
        case fw::StartupFailureKind::kSdoAborted:
          if (why.on_pdo_mapping_object() && why.abort_code == fw::sdo_abort::kReadOnly) {
            err += " (the drive's PDO mapping is fixed: key '" + side + "pdo_mapping: verify' with its "
                   "layout in '" + side + "rpdo_layout' / '" + side + "tpdo_layout', e.g. from its EDS by "
                   "`proxbase drives import`)";
          }
          break;
        default: break;
      }
      return "drive configure: " + err;
    }
  }

  {
    const px::ComfortConfig cc = comfort_config(config_);
    std::fprintf(stderr, "proxbase run: comfort search %s (coarse stride %d), engine precision %s%s\n",
                 px::to_string(cc.search), cc.coarse_stride, px::to_string(cc.precision),
                 px::precision_supported(cc.precision) ? "" : " (not on this CPU: fp32 instead)");
  }
  try {
    loop_ = std::make_unique<control::RtLoop>(config_.loop_params());
    body_ = std::make_unique<DaemonLoop>(loop_params(config_), *bus_, *left_, *right_, *master_,
                                         *ports_, models_, comfort_config(config_));
    CommsParams cp;
    cp.pose_max_age_s = config_.watchdog.pose_max_age_s;
    cp.loop_period_s = 1.0 / config_.loop_rate_hz;
    cp.max_speed = config_.max_speed;
    cp.can_interface = config_.can_interface;
    comms_ = std::make_unique<CommsBridge>(*participant_, *ports_, models_, comfort_config(config_),
                                           cp, &loop_->stats());
    comms_->set_rt_waker(loop_.get(), std::max(0, config_.fifo_priority - 1));
    comms_->set_person_listener(
        [w = watcher_.get()](std::string_view id) { w->select_person_from_non_rt(id); });
  } catch (const std::exception& e) {
    return std::string("configure: ") + e.what();
  }
  configured_ = true;
  return "";
}

std::string Daemon::activate() {
  if (!configured_) return "activate: not configured";
  fw::Cia402Drive* drives[] = {left_.get(), right_.get()};
  if (std::string err = fw::Cia402Drive::enable_all(*bus_, drives, 3000ms, master_.get());
      !err.empty()) {
    return "drive enable: " + err;
  }
  comms_->start();
  loop_->start(*body_);
  watcher_->start();
  active_ = true;
  return "";
}

std::string Daemon::rt_scheduling_text() const {
  const control::RtSetupReport* r = rt_setup();
  if (r == nullptr) return "not started";
  std::string s = r->sched_fifo ? "SCHED_FIFO " + std::to_string(config_.fifo_priority)
                                : std::string("default scheduler");
  s += r->memory_locked ? " + memory locked" : " + memory not locked";
  return s;
}

std::string Daemon::describe() const {
  char line[512];
  std::snprintf(line, sizeof line,
                "can %s, drives %d/%d, loop %.0f Hz, dds domain %d, model %s (version %u), "
                "dead-man %s, distance floor %.2f m, dds security %s, rt %s",
                config_.can_interface.c_str(), config_.left.node_id, config_.right.node_id,
                config_.loop_rate_hz, config_.dds_domain, config_.model_path.c_str(),
                models_.version(), config_.watchdog.dead_man ? "on" : "OFF (announced)",
                config_.safety.floor(), comms::describe(dds_security(config_)).c_str(),
                rt_scheduling_text().c_str());
  return line;
}

void Daemon::shutdown() {
  if (watcher_) watcher_->stop();
  if (active_ && loop_ && loop_->running()) {
    // Shutdown is a mode of the loop (loop_body.hpp, step 6b): it halts, then disables the
    // drives, still producing SYNC and the master heartbeat so that they do not trip. This
    // thread only waits for it, then stops the loop.
    body_->request_shutdown_from_non_rt();
    const auto deadline = std::chrono::steady_clock::now() +
                          std::chrono::duration<double>(2.0 * DaemonLoop::kShutdownPhaseS + 0.5);
    while (!body_->shutdown_done_from_non_rt() && std::chrono::steady_clock::now() < deadline) {
      std::this_thread::sleep_for(10ms);
    }
  }
  if (loop_ && loop_->running()) loop_->stop();
  if (active_) {
    // Report only what fresh feedback shows (a drive in NMT pre-operational or silent keeps its
    // last TPDO values forever).
    const control::TimeNs now = control::monotonic_now();
    std::string unconfirmed;
    for (auto* d : {left_.get(), right_.get()}) {
      const bool fresh = d->has_feedback() && d->feedback_age_ns(now) < 500'000'000;
      const bool operational = d->heartbeat_seen() && d->nmt_state() == fw::NmtState::kOperational;
      if (!fresh || !operational || std::abs(d->velocity_mps()) >= 1e-3 ||
          d->state() == fw::Cia402State::kOperationEnabled) {
        char why[160];
        std::snprintf(why, sizeof why, "%snode %u: %s, NMT %s, %s, %.3f m/s",
                      unconfirmed.empty() ? "" : "; ", d->config().node_id,
                      fresh ? "feedback fresh" : "no fresh feedback", fw::to_string(d->nmt_state()),
                      fw::to_string(d->state()), d->velocity_mps());
        unconfirmed += why;
      }
    }
    shutdown_report_ = unconfirmed.empty()
                           ? "drives halted and disabled (seen in fresh feedback)"
                           : "drives NOT confirmed halted and disabled: " + unconfirmed;
    // Then the orderly end of the connection: each drive's heartbeat consumer off (0x1016:1 = 0)
    // while this thread keeps the master heartbeat going, then NMT pre-operational; only then
    // does the master heartbeat end, and no drive raises EMCY 0x8130 or its 0x6007 reaction.
    // (The RT thread has stopped: this thread is now the bus's one user.)
    std::string release_errors;
    const control::TimeNs release_start = control::monotonic_now();
    for (auto* d : {left_.get(), right_.get()}) {
      if (d->heartbeat_lost(release_start)) continue;  // gone: nothing to tell (reported above)
      if (std::string e = d->release(*bus_, *master_); !e.empty()) {
        release_errors += (release_errors.empty() ? "" : "; ") + e;
      }
    }
    if (!release_errors.empty()) {
      // Not a reason for exit code 5 (the drives are halted and disabled either way).
      shutdown_report_ += "; heartbeat consumer still armed (that drive raises EMCY 0x8130 now): " + release_errors;
    }
    active_ = false;
  }
  if (comms_) comms_->stop();
}

}  // namespace proxbase::daemon

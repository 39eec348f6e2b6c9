#include "proxbase/hil_sim/rig_server.hpp"
#include "proxbase/common/angles.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <thread>

#include <proxbase/comms/endpoint.hpp>
#include <proxbase/hil_sim/study.hpp>

#include "proxbase/hil_sim/hil_study.hpp"

namespace proxbase::hil_sim {
namespace {

namespace fs = std::filesystem;
namespace msg = comms::msg;
using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

constexpr double kDefaultStartM = 2.0;

double deg(double rad) { return rad_to_deg(rad); }

// What one client trial looked like from the rig's side.
struct ServedTrial {
  std::uint32_t sequence = 0;  // ApproachCommand.sequence_number
  bool armed = false;       // the person was asked to press Stop
  double intended_m = 0;    // their intended stop distance (before the reaction delay)
};

class RigServer {
 public:
  RigServer(HilRig& rig, const PersonProfile& profile, std::uint64_t seed, bool acts)
      : rig_(rig),
        acts_(acts),
        user_(profile, seed),
        room_(room_in_person_frame(default_study_room())),
        commands_(rig.dds()),
        events_(rig.dds()) {}

  bool prepare() { return rig_.warm_up(kDefaultStartM, room_, 30s); }

  void poll() {
    msg::ApproachCommand c{};
    while (commands_.take(c)) on_command(c);
    msg::StopEvent e{};
    while (events_.take(e)) on_stop(e);
    rig_.link().discard_events();
    rig_.release_late_stop(false);
  }

  int approaches() const { return approaches_; }
  int person_stops() const { return person_stops_; }

 private:
  void on_command(const msg::ApproachCommand& c) {
    if (c.halt_policy == static_cast<std::uint8_t>(msg::HaltPolicy::kCancel)) {
      rig_.person().disarm();
      std::printf("rig: approach cancelled by the client\n");
      std::fflush(stdout);
      return;
    }
    const double start = c.start_distance > 0.0f ? c.start_distance : kDefaultStartM;
    // The ApproachCommand carries the IDL bearing; the person model works in scene bearings
    // (the IDL's negated, see personalize/session.hpp).
    user_.begin_trial(-c.bearing);
    if (!rig_.place_person_ahead(c.bearing, start, room_)) {
      std::fprintf(stderr, "rig: no base pose from the simulator; the person stays where they are\n");
      return;
    }
    ++approaches_;
    trial_ = {};
    trial_.sequence = c.sequence_number;
    const bool user_stop = c.halt_policy == static_cast<std::uint8_t>(msg::HaltPolicy::kHaltOnUserStop);
    trial_.armed = acts_ && user_stop;
    trial_.intended_m = user_.intended_stop_m();
    if (trial_.armed) rig_.person().arm(&user_);
    std::printf("rig: approach #%u (trial %u) at bearing %+6.1f deg from %.2f m%s", c.sequence_number,
                c.trial_id, deg(c.bearing), start,
                trial_.armed ? "" : user_stop ? ", waiting for the tablet's Stop\n" : ", halt at comfort distance\n");
    if (trial_.armed) {
      std::printf(": the person means to stop at %.3f m%s\n", trial_.intended_m,
                  user_.outlier_trial() ? " (a distracted press)" : "");
    }
    std::fflush(stdout);
  }

  void on_stop(const msg::StopEvent& e) {
    // StopEvent and ApproachCommand are two topics: the event of the previous approach can
    // arrive after the next command armed the person. Only the current approach's event ends it.
    if (e.approach_sequence != trial_.sequence) {
      std::printf("rig: (a late stop event of approach #%u)\n", e.approach_sequence);
      std::fflush(stdout);
      return;
    }
    const bool by_person = e.reason == static_cast<std::uint8_t>(msg::StopReason::kUserStop);
    person_stops_ += by_person ? 1 : 0;
    std::printf("rig: base at rest %.3f m from the person (%s)\n", e.stop_distance,
                stop_reason_text(e.reason));
    std::fflush(stdout);
    rig_.end_trial(by_person);
  }

  HilRig& rig_;
  bool acts_;  // the simulated person presses Stop (else a person on the tablet does)
  VirtualUser user_;
  std::vector<WorldPoint> room_;
  comms::Reader<msg::ApproachCommand> commands_;
  comms::Reader<msg::StopEvent> events_;
  ServedTrial trial_;
  int approaches_ = 0, person_stops_ = 0;
};

void write_ready_file(const std::string& path, std::uint32_t domain, const std::string& model,
                      const comms::SecuritySettings& security) {
  if (path.empty()) return;
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp);
    out << "domain " << domain << "\nmodel " << model << "\n";
    if (security.enabled) out << "pki " << security.pki_dir << "\n";
  }
  fs::rename(tmp, path);  // a watcher never reads half a file
}

}  // namespace

int serve_rig(const RigServeOptions& o) {
  RigOptions ro = o.rig;
  ro.answer_prompts = !o.person_on_tablet;
  ro.log_prefix = "rig";
  fs::create_directories(ro.out_dir);
  if (ro.model_path.empty()) ro.model_path = (fs::absolute(ro.out_dir) / "daemon_model.pxbm").string();
  if (!o.base_model.empty()) {
    fs::copy_file(o.base_model, ro.model_path, fs::copy_options::overwrite_existing);
  }
  const auto tolerant = starved_guest_overrides();
  ro.daemon_overrides.insert(ro.daemon_overrides.begin(), tolerant.begin(), tolerant.end());

  const auto population = draw_population(o.person + 1, o.population_seed);
  const PersonProfile& profile = population.back();
  HilRig rig(ro);
  if (const int rc = rig.start(); rc != 0) return rc;
  RigServer server(rig, profile, person_seed(o.population_seed, profile.id), !o.person_on_tablet);
  if (!server.prepare()) {
    std::fprintf(stderr, "rig: the daemon reports no comfort radius for the placed person\n");
    return 5;
  }
  std::printf("rig: serving on DDS domain %u (CAN %s); the daemon watches %s\n", rig.domain(),
              ro.iface.c_str(), ro.model_path.c_str());
  if (rig.security().enabled) {
    std::printf("rig: DDS Security on; clients join with --set dds.security.pki=%s\n",
                rig.security().pki_dir.c_str());
  }
  std::printf("rig: simulated person %d of population seed %llu: front %.2f m, side %.2f m, "
              "asymmetry %+.2f m, reaction %.2f s\n",
              profile.id, static_cast<unsigned long long>(o.population_seed), profile.front_m,
              profile.side_m, profile.asymmetry_m, profile.reaction_delay_mean_s);
  std::fflush(stdout);
  write_ready_file(o.ready_file, rig.domain(), ro.model_path, rig.security());

  const auto deadline = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                           std::chrono::duration<double>(o.serve_seconds));
  while (!(o.cancel != nullptr && o.cancel->load()) &&
         (o.serve_seconds <= 0 || Clock::now() < deadline)) {
    server.poll();
    std::this_thread::sleep_for(5ms);
  }
  std::printf("rig: served %d approaches, %d stopped by the person; shutting down\n",
              server.approaches(), server.person_stops());
  std::fflush(stdout);
  rig.stop();
  if (!o.ready_file.empty()) {
    std::error_code ec;
    fs::remove(o.ready_file, ec);
  }
  return 0;
}

}  // namespace proxbase::hil_sim

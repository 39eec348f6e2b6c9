#include "proxbase/hil_sim/hil_demo.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <thread>

#include <proxbase/common/angles.hpp>
#include <proxbase/comms/types.hpp>

#include "proxbase/hil_sim/hil_rig.hpp"
#include "proxbase/hil_sim/simulated_person.hpp"

namespace proxbase::hil_sim {
namespace {

using namespace std::chrono_literals;
namespace msg = comms::msg;


}  // namespace

int run_demo(const DemoOptions& o, DemoReport& report) {
  namespace fs = std::filesystem;
  RigOptions ro;
  ro.iface = o.iface;
  ro.config_path = o.config_path;
  ro.daemon_overrides = o.daemon_overrides;
  ro.loop_rate_hz = o.loop_rate_hz;
  ro.domain = o.domain;
  ro.out_dir = o.out_dir;
  ro.verbose = o.verbose;
  HilRig rig(ro);
  if (const int rc = rig.start(); rc != 0) return rc;
  const std::string out = fs::absolute(o.out_dir).string();
  report.tau = rig.robot_config().comfort_threshold;
  PersonNode& person = rig.person();
  DaemonLink& link = rig.link();

  PersonProfile profile;
  profile.front_m = o.user_front_m;
  profile.side_m = o.user_side_m;
  profile.asymmetry_m = 0.0;
  profile.stop_noise_sd_m = 0.0;
  profile.outlier_probability = 0.0;
  profile.reaction_delay_mean_s = o.reaction_delay_s;
  profile.reaction_delay_sd_s = 0.0;
  profile.min_m = 0.3;
  profile.max_m = 2.0;
  VirtualUser user(profile, 1);

  std::uint32_t trial = 0;
  int failures = 0;
  bool daemon_told = false;
  for (const bool user_stop : {false, true}) {
    if (user_stop && !o.user_stops) break;
    for (const double bearing_deg : o.bearings_deg) {
      ApproachResult r;
      r.kind = user_stop ? "user_stop" : "comfort_halt";
      r.bearing_deg = bearing_deg;
      if (!link.wait_ready(30s)) {
        std::fprintf(stderr, "demo: base not ready (mode %d, latched %d, stop reason %s)\n",
                     link.state().mode, link.state().stop_latched,
                     stop_reason_text(link.state().stop_reason));
        if (!daemon_told) {  // the daemon says why, once
          daemon_told = true;
          for (const auto& line : rig.daemon_lines()) std::fprintf(stderr, "  daemon: %s\n", line.c_str());
        }
      }
      const double theta = deg_to_rad(bearing_deg);
      if (!rig.place_person_ahead(theta, o.start_distance_m, {}, o.room_half_size_m)) {
        std::fprintf(stderr, "demo: no pose from the simulator\n");
        return 4;
      }
      std::this_thread::sleep_for(700ms);  // pose + room reach the daemon, radius is published
      link.drain();
      if (user_stop) {
        user.begin_trial(theta);
        r.user_preferred_m = user.intended_stop_m();
        person.arm(&user);
      }
      const auto seq = link.approach(theta, o.start_distance_m, o.speed_mps, !user_stop, ++trial);
      const auto event = link.wait_event(seq, 60s);
      person.disarm();
      std::this_thread::sleep_for(300ms);  // let the simulator's motors settle
      r.halt_distance_m = person.distance_to_robot();
      r.trajectory = person.trajectory();
      if (!event) {
        r.stop_reason = "timeout";
      } else {
        r.stop_reason = stop_reason_text(event->reason);
        r.predicted_comfort_m = event->predicted_comfort_distance;
        r.odometry_halt_distance_m = event->stop_distance;
        const auto expected = user_stop ? msg::StopReason::kUserStop : msg::StopReason::kComfortDistance;
        r.ok = event->reason == static_cast<std::uint8_t>(expected);
        if (user_stop && person.stop_written_ns() > 0) {
          r.stop_latency_ms =
              static_cast<double>(comms::to_nanoseconds(event->trigger_stamp) - person.stop_written_ns()) * 1e-6;
        }
      }
      r.error_m = r.halt_distance_m - (user_stop ? r.user_preferred_m : r.predicted_comfort_m);
      if (!user_stop && std::abs(r.error_m) > 0.02) r.ok = false;
      if (!r.ok) ++failures;
      std::printf("demo: %-12s bearing %+6.1f deg: %s at %.3f m (target %.3f m)\n", r.kind.c_str(),
                  bearing_deg, r.stop_reason.c_str(), r.halt_distance_m,
                  user_stop ? r.user_preferred_m : r.predicted_comfort_m);
      std::fflush(stdout);
      report.approaches.push_back(std::move(r));
      if (user_stop) {
        person.reset();
      }
    }
  }
  link.drain();
  if (link.have_radius()) {
    for (int k = 0; k < 36; ++k) report.profile_m[static_cast<std::size_t>(k)] = link.radius().profile[k];
  }
  rig.stop();

  std::printf("\n");
  print_table(report, std::cout);
  std::ofstream(out + "/trajectories.svg") << render_svg(report);
  std::ofstream(out + "/demo.json") << to_json(report).dump(2) << "\n";
  int halts = 0, within = 0;
  for (const auto& a : report.approaches) {
    if (a.kind != "comfort_halt") continue;
    ++halts;
    within += std::abs(a.error_m) <= 0.02 && a.ok;
  }
  std::printf("\ndemo: %d/%d comfort halts within 2 cm of the predicted comfort distance; %d unexpected endings\n",
              within, halts, failures);
  std::printf("demo: wrote %s/trajectories.svg, %s/demo.json, %s/bus.log (candump format)\n",
              out.c_str(), out.c_str(), out.c_str());
  return failures == 0 ? 0 : 1;
}

}  // namespace proxbase::hil_sim

// The browser tests' robot, on the host: the real daemon (proxbase_daemon: configure, enable
// walk, RT loop, DDS) over the in-process CAN bus, with hil_sim's simulated drives in this
// process — mock hardware, as ros2_control offers it; the CAN path itself is the HIL tests'
// (vcan). It is also the tracker: the person stands start_m ahead of the base and, for each
// ApproachCommand, is placed so that the base is on the commanded bearing (as the HIL rig
// places its simulated person), within the daemon's pose-jump grace. One DDS identity with the
// daemon, tracker and simulator roles. Prints "inproc_daemon: active" when ready; stops on
// SIGTERM/SIGINT.
//
// The daemon's DDS output for the browser test: every StopEvent it publishes is read back over
// DDS (a reader of its own, as any subscriber) and printed as one line
//   dds StopEvent {"trial_id":1,"reason":1,"user_stop":true,"source":"tablet","stop_distance":0.93,
//                  "trigger_speed":0.25,"bearing":0.52,"commanded_bearing":0.52,"rest_unix_ms":1.8e12,"moved_after_m":0.0}
// where moved_after_m is how far the simulated base (the drives' truth, not the daemon's word)
// travelled in the kHaltCheck after the event, or until the next approach command if that comes
// first (a quick answer lets the next trial start sooner): 0 when the base really halted.
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <numbers>
#include <string>
#include <thread>
#include <vector>

#include "proxbase/common/angles.hpp"
#include "proxbase/comms/config.hpp"
#include "proxbase/comms/endpoint.hpp"
#include "proxbase/comms/types.hpp"
#include "proxbase/daemon/daemon.hpp"
#include "proxbase/firmware_if/in_process_bus.hpp"
#include "proxbase/hil_sim/sim_bus.hpp"
#include "sim_fixture.hpp"

namespace {
std::atomic<bool> g_stop{false};
void on_signal(int) { g_stop = true; }
}  // namespace

int main(int argc, char** argv) {
  using namespace proxbase;
  namespace msg = comms::msg;
  std::string config_path = PROXBASE_SOURCE_DIR "/config/robot.yaml";
  std::vector<std::string> sets;
  double start_m = 2.0;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--config" && i + 1 < argc) config_path = argv[++i];
    else if (a == "--set" && i + 1 < argc) sets.push_back(argv[++i]);
    else if (a == "--start" && i + 1 < argc) start_m = std::stod(argv[++i]);
    else {
      std::fprintf(stderr, "usage: inproc_daemon [--config FILE] [--set key=value]... [--start M]\n");
      return 2;
    }
  }
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  try {
    comms::use_default_config_if_unset();
    const auto config = daemon::load_config(config_path, sets);
    firmware_if::InProcessHub hub(2, 4096);
    hil_sim::SimBus sim(hub.endpoint(1), daemon::testing::sim_config_for(config), "inproc");
    sim.power_on(0.0);
    sim.start(2000.0);
    daemon::Daemon d(config, &hub.endpoint(0));
    if (auto e = d.configure(); !e.empty()) throw std::runtime_error("configure: " + e);
    if (auto e = d.activate(); !e.empty()) throw std::runtime_error("activate: " + e);

    comms::Writer<msg::PersonPose> poses(d.participant());
    comms::Writer<msg::Room> rooms(d.participant());
    comms::Reader<msg::ApproachCommand> commands(d.participant());
    comms::Reader<msg::StopEvent> events(d.participant());
    struct Pending {
      msg::StopEvent event;
      double travelled_m;
      std::chrono::steady_clock::time_point due;
    };
    std::vector<Pending> pending;
    constexpr auto kHaltCheck = std::chrono::milliseconds(400);
    auto travelled = [&] {
      double m = 0;
      sim.with_simulator([&](hil_sim::DriveSimulator& s) { m = s.base().travelled_m(); });
      return m;
    };
    // The person and room in the simulator's frame (= the odometry frame: both start at the origin).
    double px = start_m, py = 0.0, pyaw = std::numbers::pi;
    auto place = [&](double idl_bearing) {
      double rx = 0, ry = 0, ryaw = 0;
      sim.with_simulator([&](hil_sim::DriveSimulator& s) {
        rx = s.base().pose().x_m;
        ry = s.base().pose().y_m;
        ryaw = s.base().pose().yaw_rad;
      });
      px = rx + start_m * std::cos(ryaw);
      py = ry + start_m * std::sin(ryaw);
      pyaw = wrap_angle(ryaw + std::numbers::pi - idl_bearing);
    };
    std::printf("inproc_daemon: active (%s)\n", d.describe().c_str());
    std::fflush(stdout);
    std::uint32_t last_command = 0;
    int tick = 0;
    while (!g_stop.load()) {
      msg::StopEvent e{};
      while (events.take(e)) pending.push_back({e, travelled(), std::chrono::steady_clock::now() + kHaltCheck});
      msg::ApproachCommand c{};
      bool next_approach = false;
      while (commands.take(c)) {
        const bool cancel = c.halt_policy == static_cast<std::uint8_t>(msg::HaltPolicy::kCancel);
        if (!cancel && c.sequence_number != last_command) place(c.bearing), next_approach = true;
        last_command = c.sequence_number;
      }
      for (auto it = pending.begin(); it != pending.end();) {
        if (!next_approach && std::chrono::steady_clock::now() < it->due) {
          ++it;
          continue;
        }
        const auto& ev = it->event;
        std::printf(
            "dds StopEvent {\"trial_id\":%u,\"reason\":%u,\"user_stop\":%s,\"source\":\"%s\","
            "\"stop_distance\":%.6f,\"trigger_speed\":%.4f,\"bearing\":%.4f,\"commanded_bearing\":%.4f,"
            "\"rest_unix_ms\":%.1f,\"moved_after_m\":%.6f}\n",
            ev.trial_id, static_cast<unsigned>(ev.reason),
            ev.reason == static_cast<std::uint8_t>(msg::StopReason::kUserStop) ? "true" : "false",
            std::string(comms::get_string(ev.stop_source)).c_str(), static_cast<double>(ev.stop_distance),
            static_cast<double>(ev.trigger_speed), static_cast<double>(ev.bearing),
            static_cast<double>(ev.commanded_bearing),
            1e-6 * static_cast<double>(comms::to_nanoseconds(ev.stamp)), travelled() - it->travelled_m);
        std::fflush(stdout);
        it = pending.erase(it);
      }
      msg::PersonPose p{};
      p.stamp = comms::now_stamp();
      comms::set_string(p.person_id, "tablet-user");
      p.x = px;
      p.y = py;
      p.yaw = pyaw;
      poses.write(p);
      if (tick++ % 30 == 0) {
        msg::Room r{};
        r.stamp = comms::now_stamp();
        r.vertex_count = 4;
        const double h = 4.0;
        const double corners[4][2] = {{-h, -h}, {h, -h}, {h, h}, {-h, h}};
        for (int k = 0; k < 4; ++k) r.vertices[k] = {corners[k][0] + px, corners[k][1] + py};
        rooms.write(r);
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(33));
    }
    d.shutdown();
    std::printf("inproc_daemon: %s\n", d.shutdown_report().c_str());
    sim.stop();
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "inproc_daemon: error: %s\n", e.what());
    return 1;
  }
}

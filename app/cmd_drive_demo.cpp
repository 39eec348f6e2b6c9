// `proxbase-sim drive-demo`: the foundation's HIL demo. Starts the simulated drives
// (proxbase_hil_sim) on a vcan interface, configures and enables both wheel drives as the
// CANopen master, spins them through a velocity profile (ramp to 0.3 m/s, hold, reverse on an
// arc, quick stop) and prints what happened plus the candump bus log's path.
// Run it with real vcan: scripts/with_vcan.sh build/app/proxbase-sim drive-demo
#include <time.h>
#include <unistd.h>

#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include <proxbase/firmware_if/canopen_master.hpp>
#include <proxbase/firmware_if/cia402_drive.hpp>
#include <proxbase/firmware_if/drive_bus.hpp>
#include <proxbase/firmware_if/socket_can_bus.hpp>
#include <proxbase/hil_sim/child_process.hpp>
#include <proxbase/hil_sim/sim_control_client.hpp>

#include "command_registry.hpp"

namespace proxbase::app {
namespace {

namespace fw = firmware_if;
using namespace std::chrono_literals;

struct DemoOptions {
  std::string iface = "vcan0";
  std::string sim_path;  // default: next to this executable's build tree
  std::string log_path;  // default: ./drive_demo_bus.log
  double rate_hz = 50.0;
};

double mono_s() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<double>(ts.tv_sec) + static_cast<double>(ts.tv_nsec) * 1e-9;
}

fw::Cia402DriveConfig drive_config(std::uint8_t node) {
  fw::Cia402DriveConfig c;
  c.node_id = node;
  c.wheel = {1.0, 4096.0, 0.05, false};  // the simulator's default wheel
  c.profile_acceleration_mps2 = 0.5;
  c.profile_deceleration_mps2 = 0.5;
  c.quick_stop_deceleration_mps2 = 1.5;
  c.sdo_timeout = 500ms;
  c.state_transition_timeout = 1000ms;
  return c;
}

// The profile: (left, right) rim velocity in m/s at time t, or quick stop.
struct Setpoint {
  double left, right;
  bool quick_stop;
  const char* phase;
};
Setpoint profile(double t) {
  if (t < 2.5) return {0.3, 0.3, false, "ramp+hold 0.3"};
  if (t < 4.5) return {-0.15, -0.25, false, "reverse arc"};
  return {0.0, 0.0, true, "quick stop"};
}

class Demo {
 public:
  explicit Demo(const DemoOptions& o) : o_(o) {}
  ~Demo() { stop_sim(); }

  int run() {
    const auto dir = std::filesystem::temp_directory_path() / ("pbdemo" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir);
    sock_ = (dir / "ctl.sock").string();
    // The log outlives the run (with_vcan's TMPDIR does not): default to the working directory.
    const std::string log = o_.log_path.empty()
                                ? (std::filesystem::current_path() / "drive_demo_bus.log").string()
                                : o_.log_path;
    const std::string sim = o_.sim_path.empty() ? hil_sim::sibling_executable("hil_sim", "proxbase_hil_sim") : o_.sim_path;
    if (!start_sim(sim, log)) return 1;
    fw::SocketCanOptions so;
    so.interface = o_.iface;
    if (const std::string e = bus_.open(so); !e.empty()) return fail(e);
    std::printf("drive-demo: simulator %s on %s (pid %d), master loop %.0f Hz\n", sim.c_str(),
                o_.iface.c_str(), static_cast<int>(sim_.pid()), o_.rate_hz);
    for (auto* d : {&left_, &right_}) {
      if (const std::string e = d->configure(bus_); !e.empty()) return fail(e);
    }
    std::printf("drive-demo: both drives configured (mode 3, a=0.5 m/s^2, quick stop 1.5 m/s^2, option 2)\n");
    for (auto* d : {&left_, &right_}) {
      if (const std::string e = d->enable(bus_, 3000ms); !e.empty()) return fail(e);
    }
    std::printf("drive-demo: both drives Operation Enabled\n\n");
    std::printf("%6s  %-14s %-19s %-19s %8s %8s %8s %8s %7s %7s %7s\n", "t [s]", "phase", "state L",
                "state R", "cmd L", "cmd R", "act L", "act R", "x [m]", "y [m]", "yaw");
    const double period = 1.0 / o_.rate_hz;
    const double t0 = mono_s();
    double next_row = 0.0;
    bool stopped = false;
    double stop_t = 0, stop_x = 0, stop_v = 0;
    for (double next = t0;; next += period) {
      const double t = mono_s() - t0;
      if (t > 6.0) break;
      const Setpoint sp = profile(t);
      if (sp.quick_stop && !stopped) {
        left_.request_quick_stop();
        right_.request_quick_stop();
        stopped = true;
        stop_t = t;
        stop_x = 0.5 * (left_.position_m() + right_.position_m());
        stop_v = 0.5 * std::fabs(left_.velocity_mps() + right_.velocity_mps());
      } else if (!sp.quick_stop) {
        left_.set_target_velocity(sp.left);
        right_.set_target_velocity(sp.right);
      }
      cycle();
      if (t >= next_row) {
        print_row(t, sp);
        next_row += 0.25;
      }
      sleep_until(next + period);
    }
    const double stop_d = 0.5 * (left_.position_m() + right_.position_m()) - stop_x;
    std::printf("\ndrive-demo: quick stop at t=%.2f s from %.3f m/s: base centre stopped in %.3f m (v^2/2a = %.3f m, plus v*tau lag and "
                "<= 2 periods of command latency), drives now %s / %s\n", stop_t, stop_v, std::fabs(stop_d), stop_v * stop_v / (2 * 1.5),
                fw::to_string(left_.state()), fw::to_string(right_.state()));
    stop_sim();
    std::filesystem::remove_all(dir);
    std::size_t lines = 0;
    std::ifstream in(log);
    for (std::string l; std::getline(in, l);) ++lines;
    std::printf("drive-demo: bus log (candump format, %zu frames): %s\n", lines, log.c_str());
    std::printf("drive-demo: replay with: canplayer -I %s\n", log.c_str());
    const bool ok = left_.state() == fw::Cia402State::kSwitchOnDisabled &&
                    right_.state() == fw::Cia402State::kSwitchOnDisabled && lines > 0;
    return ok ? 0 : 1;
  }

 private:
  int fail(const std::string& e) {
    std::fprintf(stderr, "drive-demo: error: %s\n", e.c_str());
    return 1;
  }
  bool start_sim(const std::string& sim, const std::string& log) {
    const std::vector<std::string> args{sim, "--iface", o_.iface, "--nodes", "1,2", "--rate-hz", "200",
                                        "--log", log, "--control", sock_};
    if (const std::string e = sim_.start(args, "[sim] ", /*verbose=*/true); !e.empty()) {
      std::fprintf(stderr, "drive-demo: cannot start %s: %s\n", sim.c_str(), e.c_str());
      return false;
    }
    if (const std::string e = sim_ctl_.connect(sock_, 5000ms); !e.empty()) {
      std::fprintf(stderr, "drive-demo: %s (%s); is %s up? (build target proxbase_hil_sim_process, or pass --sim)\n",
                   e.c_str(), sim_.running() ? "simulator running" : "simulator exited", o_.iface.c_str());
      return false;
    }
    return true;
  }
  void stop_sim() {
    if (sim_.pid() > 0) sim_.stop();
  }
  void cycle() {
    std::array<fw::CanFrame, 64> buf;
    fw::Cia402Drive* const drives[] = {&left_, &right_};
    const proxbase::TimeNs now = proxbase::monotonic_now();
    fw::drain_bus(bus_, buf, [&](std::span<const fw::CanFrame> frames, int) {
      fw::feed_drives(frames, drives, now);
    });
    fw::send_rpdos(bus_, drives);
    fw::send_sync(bus_, &master_, now);
  }
  void print_row(double t, const Setpoint& sp) {
    double x = NAN, y = NAN, yaw = NAN;
    if (const auto p = sim_ctl_.pose()) {
      x = p->x;
      y = p->y;
      yaw = p->yaw;
    }
    std::printf("%6.2f  %-14s %-19s %-19s %8.3f %8.3f %8.3f %8.3f %7.3f %7.3f %7.3f\n", t, sp.phase,
                fw::to_string(left_.state()), fw::to_string(right_.state()),
                left_.commanded_velocity_mps(), right_.commanded_velocity_mps(), left_.velocity_mps(),
                right_.velocity_mps(), x, y, yaw);
    std::fflush(stdout);
  }
  static void sleep_until(double t_s) {
    timespec ts{};
    ts.tv_sec = static_cast<time_t>(t_s);
    ts.tv_nsec = static_cast<long>((t_s - static_cast<double>(ts.tv_sec)) * 1e9);
    clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr);
  }

  DemoOptions o_;
  std::string sock_;
  hil_sim::ChildProcess sim_;
  hil_sim::SimControlClient sim_ctl_;
  fw::SocketCanBus bus_;
  fw::CanopenMaster master_;
  fw::Cia402Drive left_{drive_config(1)};
  fw::Cia402Drive right_{drive_config(2)};
};

const CommandRegistrar kRegistrar([](CLI::App& root) {
  auto opts = std::make_shared<DemoOptions>();
  CLI::App* cmd = root.add_subcommand(
      "drive-demo", "HIL demo: simulated CiA 402 drives on vcan, enabled and spun through a velocity profile");
  cmd->add_option("--iface", opts->iface, "CAN interface")->capture_default_str();
  cmd->add_option("--sim", opts->sim_path, "path of the proxbase_hil_sim executable");
  cmd->add_option("--log", opts->log_path, "candump bus log path");
  cmd->add_option("--rate-hz", opts->rate_hz, "master loop rate, Hz")->check(CLI::Range(10.0, 1000.0))->capture_default_str();
  cmd->callback([opts] { exit_code() = Demo(*opts).run(); });
});

}  // namespace
}  // namespace proxbase::app

// Benchmark (not a test): the daemon's stop latency and loop timing, printed as a table.
//   stop latency: DDS Stop written (monotonic stamp before write) -> the first RPDO with a
//     quick-stop controlword handed to the CAN transport (a tap on CanBus::send), over N stops
//     at 100 Hz, 200 Hz and 1 kHz loops; each stop is followed by a Reset and re-enable. The
//     Stop goes out in an immediate safety cycle (the daemon's stop thread wakes the RT loop), so the
//     figure is not bound to the loop period; the safety-cycle count is printed beside it.
//   loop timing: wake-up latency p50/p99/p99.9/max and cycle compute time p99 at 200 Hz and
//     1 kHz, with the predictor (every cycle) and DDS (person pose at 30 Hz, BaseState,
//     ComfortRadius) running.
// Transport: --iface "" (default) = InProcessBus on the host; --iface vcan0 = SocketCAN (run it
// under scripts/with_vcan.sh). The simulated drives run in-process in both cases.
// Scheduling: the daemon's RT thread as on the robot (config/robot.yaml: SCHED_FIFO 80, stop
// thread 79, mlockall); the table's header says what was granted. Without CAP_SYS_NICE and
// CAP_IPC_LOCK (not root, no rtprio/memlock limits) they are refused, the figures are then
// the default scheduler's; run it as root, or `setcap cap_sys_nice,cap_ipc_lock+ep` the binary,
// or raise `ulimit -r 99 -l unlimited`.
// Load: --load stress (default: none,stress) runs every table again beside `stress-ng --cpu N`
// (one busy worker per core, nice 0, the process it starts and stops itself): what an RT thread
// meets on a robot computer whose other software is busy.
#include <CLI/CLI.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <thread>
#include <vector>

#include <csignal>
#include <pthread.h>
#include <sched.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include "proxbase/comms/config.hpp"
#include "proxbase/comms/endpoint.hpp"
#include "proxbase/comms/stop_publisher.hpp"
#include "proxbase/daemon/daemon.hpp"
#include "proxbase/firmware_if/cia402.hpp"
#include "proxbase/firmware_if/in_process_bus.hpp"
#include "proxbase/firmware_if/socket_can_bus.hpp"
#include "proxbase/hil_sim/sim_bus.hpp"
#include "sim_fixture.hpp"
#include "test_model.hpp"
#include "test_pki.hpp"

namespace {

using namespace proxbase;
using namespace std::chrono_literals;
namespace fw = firmware_if;
namespace msg = comms::msg;
using daemon::testing::drives_ready;
using daemon::testing::pct;
using daemon::testing::PersonFeed;

using daemon::testing::TapBus;

struct Transport {
  std::unique_ptr<fw::InProcessHub> hub;
  std::unique_ptr<fw::SocketCanBus> master_socket, sim_socket;
  fw::CanBus* master = nullptr;
  fw::CanBus* sim = nullptr;
};

Transport make_transport(const std::string& iface) {
  Transport t;
  if (iface.empty()) {
    t.hub = std::make_unique<fw::InProcessHub>(2, 4096);
    t.master = &t.hub->endpoint(0);
    t.sim = &t.hub->endpoint(1);
  } else {
    t.master_socket = std::make_unique<fw::SocketCanBus>();
    t.sim_socket = std::make_unique<fw::SocketCanBus>();
    fw::SocketCanOptions o;
    o.interface = iface;
    if (auto e = t.master_socket->open(o); !e.empty()) throw std::runtime_error(e);
    if (auto e = t.sim_socket->open(o); !e.empty()) throw std::runtime_error(e);
    t.master = t.master_socket.get();
    t.sim = t.sim_socket.get();
  }
  return t;
}

double us(std::int64_t ns) { return static_cast<double>(ns) * 1e-3; }

// stress-ng --cpu <cores> for as long as the object lives.
class BackgroundLoad {
 public:
  BackgroundLoad() {
    const std::string cpus = std::to_string(std::thread::hardware_concurrency());
    std::vector<std::string> args = {"stress-ng", "--cpu", cpus, "--timeout", "3600s", "--quiet"};
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    if (posix_spawnp(&pid_, "stress-ng", nullptr, nullptr, argv.data(), environ) != 0) {
      throw std::runtime_error("cannot start stress-ng (apt-get install stress-ng)");
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(500));  // its workers up
  }
  ~BackgroundLoad() {
    ::kill(pid_, SIGTERM);
    int status = 0;
    ::waitpid(pid_, &status, 0);
  }
  BackgroundLoad(const BackgroundLoad&) = delete;
  BackgroundLoad& operator=(const BackgroundLoad&) = delete;

 private:
  pid_t pid_ = -1;
};


struct Rig {
  Rig(const std::string& iface, double rate_hz, const std::filesystem::path& model,
      bool secure = true)
      : transport(make_transport(iface)), tap(*transport.master) {
    std::vector<std::string> sets = {"loop.rate_hz=" + std::to_string(rate_hz),
                                     "model.path=" + model.string(),
                                     "watchdog.stop_release_debounce_s=0.02"};
    if (secure) {
      sets.push_back("dds.security.pki=" + proxbase::testing::test_pki());
      sets.push_back("dds.security.identity=in-process");
    } else {
      sets.push_back("dds.security=off");
    }
    config = daemon::load_config(PROXBASE_SOURCE_DIR "/config/robot.yaml", sets);
    sim = std::make_unique<hil_sim::SimBus>(*transport.sim, daemon::testing::sim_config_for(config),
                                            iface.empty() ? "inproc" : iface);
    sim->power_on(0.0);
    sim->start(2000.0);
    d = std::make_unique<daemon::Daemon>(config, &tap);
    if (auto e = d->configure(); !e.empty()) throw std::runtime_error(e);
    if (auto e = d->activate(); !e.empty()) throw std::runtime_error(e);
  }
  ~Rig() {
    d->shutdown();
    sim->stop();
  }
  Transport transport;
  TapBus tap;
  control::RobotConfig config;
  std::unique_ptr<hil_sim::SimBus> sim;
  std::unique_ptr<daemon::Daemon> d;
};

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"stop_latency_bench: daemon stop latency and loop timing"};
  std::string iface;
  int stops = 300;
  double duration_s = 60.0;
  app.add_option("--iface", iface, "CAN interface (empty = in-process bus)");
  app.add_option("--stops", stops, "number of DDS stops per loop rate")->capture_default_str();
  app.add_option("--duration", duration_s, "seconds per loop-timing run")->capture_default_str();
  std::vector<std::string> loads = {"none", "stress"};
  int writer_fifo = 70;
  app.add_option("--writer-fifo", writer_fifo, "SCHED_FIFO priority of the Stop writer (0 = default scheduler)")
      ->capture_default_str()->check(CLI::Range(0, 99));
  app.add_option("--load", loads, "background load per table: none | stress (stress-ng --cpu <cores>)")
      ->capture_default_str()->delimiter(',')->check(CLI::IsMember({"none", "stress"}));
  CLI11_PARSE(app, argc, argv);

  const auto model = std::filesystem::temp_directory_path() / "stop_latency_bench.pxbm";
  daemon::testing::write_test_model(model, 1);
  comms::use_default_config_if_unset();
  // The daemon runs in this process: one identity for both (DDS Security's cost between
  // processes is dds_security_bench's).

  const char* transport = iface.empty() ? "in-process bus (host)" : iface.c_str();

  // ---- daemon start: configure + activate, DDS Security off vs on ---------------------------
  // (no other participant in the process: each start creates the DDS domain, and with security
  // loads the plugins and checks the credentials)
  {
    std::vector<std::int64_t> start_ns[2];
    for (int i = 0; i < 5; ++i) {
      for (int secure = 0; secure < 2; ++secure) {
        const std::int64_t t0 = control::monotonic_now();
        Rig rig(iface, 200.0, model, secure == 1);
        start_ns[secure].push_back(control::monotonic_now() - t0);
      }
    }
    std::printf("\ndaemon start (configure + activate, drives enabled over SDO), 5 runs each: "
                "security off median %.1f ms, on %.1f ms\n",
                us(pct(start_ns[0], 0.5)) / 1e3, us(pct(start_ns[1], 0.5)) / 1e3);
  }
  std::optional<comms::Participant> participant;
  participant.emplace(0, comms::SecuritySettings{true, proxbase::testing::test_pki(), "in-process"});

  // The figure is the daemon's path, from the Stop's write on. The writer (this thread) runs
  // SCHED_FIFO 70 (below the daemon's stop thread, 79) so that under load its own scheduling
  // does not count; --writer-fifo 0 shows what a default-scheduled sender adds (the companion's
  // I/O thread is one: it parses untrusted network input, which must not run at RT priority).
  // The writer is in this process, so Cyclone delivers locally: the daemon's receive thread for
  // a remote writer is not in the figure. Raised only while stops are written: every thread
  // this thread creates (the daemon's, the simulator's, DDS's) would inherit it.
  std::string writer_sched = writer_fifo > 0 ? "SCHED_FIFO " + std::to_string(writer_fifo) : "default scheduler";
  const auto writer_scheduling = [&](bool fifo) {
    if (writer_fifo <= 0) return;
    sched_param sp{};
    sp.sched_priority = fifo ? writer_fifo : 0;
    if (pthread_setschedparam(pthread_self(), fifo ? SCHED_FIFO : SCHED_OTHER, &sp) != 0 && fifo) {
      writer_sched = "default scheduler (SCHED_FIFO " + std::to_string(writer_fifo) + " refused)";
    }
  };
  for (const std::string& load_mode : loads) {
  std::optional<BackgroundLoad> load;
  if (load_mode == "stress") load.emplace();
  const char* load_text = load ? "beside stress-ng --cpu <cores>" : "no background load";
  // ---- stop latency at three loop rates ------------------------------------------------------
  std::printf("\nstop latency, DDS Stop written -> quick-stop RPDO handed to %s, %s\n", transport, load_text);
  std::printf("| loop | stops | p50 (us) | p99 (us) | max (us) | period (us) | safety cycles |\n"
              "|---|---|---|---|---|---|---|\n");
  for (double rate : {100.0, 200.0, 1000.0}) {
    std::vector<std::int64_t> lat;
    Rig rig(iface, rate, model);
    comms::StopPublisher stopper(*participant, {});
    comms::Reader<msg::BaseState> states(*participant);
    PersonFeed feed(*participant);
    std::this_thread::sleep_for(500ms);
    writer_scheduling(true);
    for (int i = 0; i < stops; ++i) {
      const auto deadline = std::chrono::steady_clock::now() + 3s;
      while (!drives_ready(states) && std::chrono::steady_clock::now() < deadline) {
        std::this_thread::sleep_for(2ms);
      }
      // A phase spread over the period, so that stops land anywhere between two cycles.
      std::this_thread::sleep_for(std::chrono::microseconds(
          300 + (i * 137) % static_cast<int>(1e6 / rate)));
      rig.tap.arm();
      const std::int64_t t0 = control::monotonic_now();
      stopper.stop();
      while (rig.tap.hit() == 0 && control::monotonic_now() - t0 < 1'000'000'000) {
        std::this_thread::sleep_for(20us);
      }
      if (rig.tap.hit() != 0) lat.push_back(rig.tap.hit() - t0);
      std::this_thread::sleep_for(30ms);  // past the release debounce (0.02 s)
      stopper.reset();
    }
    writer_scheduling(false);
    if (rate == 100.0) {
      std::printf("(RT thread: %s; Stop writer: %s)\n", rig.d->rt_scheduling_text().c_str(), writer_sched.c_str());
    }
    std::printf("| %.0f Hz | %zu/%d | %.0f | %.0f | %.0f | %.0f | %llu |\n", rate, lat.size(), stops,
                us(pct(lat, 0.5)), us(pct(lat, 0.99)),
                us(lat.empty() ? 0 : *std::max_element(lat.begin(), lat.end())), 1e6 / rate,
                static_cast<unsigned long long>(rig.d->loop_stats()->safety_cycles.load()));
    std::fflush(stdout);
  }

  // ---- loop timing ------------------------------------------------------------------------
  std::printf("\nloop timing over %.0f s each (%s, predictor every cycle, DDS running, %s)\n",
              duration_s, transport, load_text);
  std::printf("| rate | cycles | overruns | wake p50 (us) | p99 | p99.9 | max | cycle p99 (us) | "
              "cycle p99 / period |\n|---|---|---|---|---|---|---|---|---|\n");
  for (double rate : {200.0, 1000.0}) {
    Rig rig(iface, rate, model);
    PersonFeed feed(*participant);
    std::this_thread::sleep_for(std::chrono::duration<double>(duration_s));
    const auto& s = *rig.d->loop_stats();
    std::printf("| %.0f Hz | %llu | %llu | %.1f | %.1f | %.1f | %.1f | %.1f | %.1f %% |\n", rate,
                static_cast<unsigned long long>(s.cycles.load()),
                static_cast<unsigned long long>(s.overruns.load()),
                us(s.wake_latency.quantile(0.5)), us(s.wake_latency.quantile(0.99)),
                us(s.wake_latency.quantile(0.999)), us(s.wake_latency.max()),
                us(s.cycle_time.quantile(0.99)),
                100.0 * static_cast<double>(s.cycle_time.quantile(0.99)) * 1e-9 * rate);
  }
  }
  return 0;
}

// proxbase_hil_sim: simulated CiA 402 wheel drives on a SocketCAN interface (vcan), with the
// base model, fault injection (command line and control socket) and a candump bus log.
//
//   proxbase_hil_sim --iface vcan0 --nodes 1,2 --rate-hz 1000 --log bus.log
//       --inject "fault:1@2.0s" --control /tmp/hil_sim.sock
//
// Sim time is monotonic time since start. The loop polls the CAN socket and the control
// socket, so SDO requests are answered as they arrive, and steps the physics every period.
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <CLI/CLI.hpp>

#include <cerrno>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include <proxbase/firmware_if/socket_can_bus.hpp>

#include "proxbase/hil_sim/sim_bus.hpp"
#include "proxbase/hil_sim/sim_command.hpp"

namespace {

volatile std::sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }

// Text command server on a Unix stream socket: one command per line, one reply line each.
class ControlServer {
 public:
  ~ControlServer() {
    for (const Client& c : clients_) ::close(c.fd);
    if (fd_ >= 0) {
      ::close(fd_);
      ::unlink(path_.c_str());
    }
  }
  std::string open(const std::string& path) {
    path_ = path;
    sockaddr_un addr{};
    if (path.size() >= sizeof(addr.sun_path)) return "control socket path too long: " + path;
    fd_ = ::socket(AF_UNIX, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
    if (fd_ < 0) return std::string("control socket: ") + std::strerror(errno);
    addr.sun_family = AF_UNIX;
    std::strncpy(addr.sun_path, path.c_str(), sizeof(addr.sun_path) - 1);
    ::unlink(path.c_str());
    if (::bind(fd_, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0 || ::listen(fd_, 8) != 0) {
      return "control socket " + path + ": " + std::strerror(errno);
    }
    return "";
  }
  void add_poll_fds(std::vector<pollfd>& fds) const {
    if (fd_ < 0) return;
    fds.push_back({fd_, POLLIN, 0});
    for (const Client& c : clients_) fds.push_back({c.fd, POLLIN, 0});
  }
  // Accepts, reads and answers whatever is pending.
  void service(proxbase::hil_sim::SimBus& sim) {
    if (fd_ < 0) return;
    for (int c; (c = ::accept4(fd_, nullptr, nullptr, SOCK_NONBLOCK | SOCK_CLOEXEC)) >= 0;) {
      clients_.push_back({c, {}});
    }
    for (auto it = clients_.begin(); it != clients_.end();) {
      char buf[512];
      bool closed = false;
      for (;;) {
        const ssize_t n = ::read(it->fd, buf, sizeof buf);
        if (n > 0) {
          it->pending.append(buf, static_cast<std::size_t>(n));
          continue;
        }
        closed = n == 0 || (errno != EAGAIN && errno != EWOULDBLOCK);
        break;
      }
      for (std::size_t pos; (pos = it->pending.find('\n')) != std::string::npos;) {
        const std::string line = it->pending.substr(0, pos);
        it->pending.erase(0, pos + 1);
        const std::string reply = sim.execute(line) + "\n";
        if (::send(it->fd, reply.data(), reply.size(), MSG_NOSIGNAL) < 0) closed = true;
      }
      if (closed) {
        ::close(it->fd);
        it = clients_.erase(it);
      } else {
        ++it;
      }
    }
  }

 private:
  struct Client {
    int fd;
    std::string pending;
  };
  int fd_ = -1;
  std::string path_;
  std::vector<Client> clients_;
};

}  // namespace

int main(int argc, char** argv) {
  using namespace proxbase;
  CLI::App app{"proxbase_hil_sim: simulated CiA 402 wheel drives on SocketCAN (vcan)"};
  std::string iface = "vcan0";
  std::vector<int> nodes{1, 2};
  double rate_hz = 1000.0;
  std::string log_path, control_path;
  std::vector<std::string> injects;
  hil_sim::SimConfig config;
  double gear = config.base.left_wheel.gear_ratio, cpr = config.base.left_wheel.encoder_counts_per_rev;
  double radius = config.base.left_wheel.wheel_radius_m;
  bool left_inverted = false, right_inverted = false;
  double duration_s = 0.0;
  app.add_option("--iface", iface, "CAN interface")->capture_default_str();
  app.add_option("--nodes", nodes, "drive node ids, left wheel first")->delimiter(',')->capture_default_str();
  app.add_option("--rate-hz", rate_hz, "simulation step rate, Hz")->check(CLI::Range(1.0, 10000.0))->capture_default_str();
  app.add_option("--log", log_path, "candump log of every frame seen and sent");
  app.add_option("--inject", injects, "fault:N[:CODE]@T, silent:N@T, resume:N@T, drop:N:P[@T], delay:N:MS[@T]");
  app.add_option("--control", control_path, "Unix stream socket for text commands (fault, silent, resume, drop, delay, pose, quit)");
  app.add_option("--motor-tau", config.drive.motor_time_constant_s, "motor lag time constant, s")->capture_default_str();
  app.add_option("--abort-connection-option", config.drive.abort_connection_option,
                 "power-on value of 0x6007 (0 none, 1 fault, 2 disable voltage, 3 quick stop); the "
                 "master overwrites it at start")
      ->check(CLI::Range(0, 3))->capture_default_str();
  double sdo_delay_ms = 0.0;
  app.add_option("--sdo-delay", sdo_delay_ms,
                 "every SDO answer leaves this many ms after its request (a slow drive)")
      ->check(CLI::Range(0.0, 10000.0))->capture_default_str();
  app.add_flag("--abort-on-pre-operational", config.drive.abort_on_pre_operational,
               "non-standard drive: the 0x6007 reaction also on NMT pre-operational (CiA 402: not an event)");
  app.add_option("--device-type", config.drive.device_type, "0x1000 device type answered")->capture_default_str();
  app.add_option("--vendor-id", config.drive.vendor_id, "0x1018 sub 1 vendor id answered")->capture_default_str();
  app.add_option("--product-code", config.drive.product_code, "0x1018 sub 2 product code answered")->capture_default_str();
  app.add_option("--gear-ratio", gear, "motor revs per wheel rev")->capture_default_str();
  app.add_option("--encoder-cpr", cpr, "encoder counts per motor rev")->capture_default_str();
  app.add_option("--wheel-radius", radius, "wheel radius, m")->capture_default_str();
  app.add_option("--track-width", config.base.track_width_m, "wheel separation, m")->capture_default_str();
  app.add_flag("--left-inverted", left_inverted, "left motor mounted mirrored (+counts = backward)");
  app.add_flag("--right-inverted", right_inverted, "right motor mounted mirrored (+counts = backward)");
  std::string pdo_layout_name = "default", rpdo_layout_text, tpdo_layout_text;
  app.add_option("--pdo-layout", pdo_layout_name,
                 "power-on PDO mapping: default (RPDO1 0x6040 0x60FF; TPDO1 0x6041 0x606C, TPDO2 0x6064) or "
                 "other_maker (RPDO2 0x6040 0x60FF; TPDO1 0x6041 0x6061 0x606C, TPDO3 0x6064)")
      ->check(CLI::IsMember({"default", "other_maker"}))->capture_default_str();
  app.add_option("--rpdo-layout", rpdo_layout_text, "power-on RPDO mapping as drives.<side>.rpdo_layout, e.g. '2: 0x6040 0x60FF' (overrides --pdo-layout's)");
  app.add_option("--tpdo-layout", tpdo_layout_text, "power-on TPDO mapping as drives.<side>.tpdo_layout, e.g. '1: 0x6041 0x6061 0x606C; 3: 0x6064'");
  app.add_flag("--fixed-pdo-mapping", config.drive.fixed_pdo_mapping,
               "the mapping objects 0x1600.. / 0x1A00.. are read-only (a drive whose mapping cannot be changed: the master needs pdo_mapping verify)");
  app.add_option("--seed", config.seed, "random seed for frame drops")->capture_default_str();
  app.add_option("--duration", duration_s, "stop after this many seconds (0 = run until signalled)");
  CLI11_PARSE(app, argc, argv);
  config.drive.sdo_response_delay_s = sdo_delay_ms * 1e-3;
  if (pdo_layout_name == "other_maker") config.drive.pdo_layout = hil_sim::other_maker_pdo_layout();
  for (const auto& [text, d] : {std::pair{rpdo_layout_text, firmware_if::PdoDirection::kRpdo},
                                std::pair{tpdo_layout_text, firmware_if::PdoDirection::kTpdo}}) {
    if (text.empty()) continue;
    firmware_if::PdoSet& set = d == firmware_if::PdoDirection::kRpdo ? config.drive.pdo_layout.rpdo
                                                                     : config.drive.pdo_layout.tpdo;
    std::string err = firmware_if::parse_pdo_set(text, set);
    if (err.empty()) err = firmware_if::validate_pdo_set(set, d);
    if (!err.empty()) {
      std::fprintf(stderr, "proxbase_hil_sim: --%s '%s': %s\n",
                   d == firmware_if::PdoDirection::kRpdo ? "rpdo-layout" : "tpdo-layout", text.c_str(), err.c_str());
      return 2;
    }
  }

  config.nodes.clear();
  for (int n : nodes) {
    if (n < 1 || n > 127) {
      std::fprintf(stderr, "proxbase_hil_sim: node id %d out of range 1..127\n", n);
      return 2;
    }
    config.nodes.push_back(static_cast<std::uint8_t>(n));
  }
  config.base.left_wheel = {gear, cpr, radius, left_inverted};
  config.base.right_wheel = {gear, cpr, radius, right_inverted};
  std::vector<hil_sim::SimCommand> scheduled;
  for (const std::string& spec : injects) {
    const auto p = hil_sim::parse_inject_spec(spec);
    if (!p.ok) {
      std::fprintf(stderr, "proxbase_hil_sim: %s\n", p.error.c_str());
      return 2;
    }
    scheduled.push_back(p.command);
  }

  firmware_if::SocketCanBus bus;
  firmware_if::SocketCanOptions can_options;
  can_options.interface = iface;
  if (const std::string err = bus.open(can_options); !err.empty()) {
    std::fprintf(stderr, "proxbase_hil_sim: %s\n", err.c_str());
    return 3;
  }
  hil_sim::SimBus sim(bus, config, iface);
  if (!log_path.empty()) {
    if (const std::string err = sim.open_log(log_path); !err.empty()) {
      std::fprintf(stderr, "proxbase_hil_sim: log: %s\n", err.c_str());
      return 3;
    }
  }
  ControlServer control;
  if (!control_path.empty()) {
    if (const std::string err = control.open(control_path); !err.empty()) {
      std::fprintf(stderr, "proxbase_hil_sim: %s\n", err.c_str());
      return 3;
    }
  }
  struct sigaction sa{};
  sa.sa_handler = on_signal;
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);

  sim.with_simulator([&](hil_sim::DriveSimulator& s) {
    for (const auto& c : scheduled) s.schedule(c);
  });
  sim.power_on(0.0);
  const double t0 = hil_sim::monotonic_now_s();
  sim.poll(0.0);
  std::fprintf(stderr, "proxbase_hil_sim: %zu drive(s) on %s at %.0f Hz%s%s\n", config.nodes.size(),
               iface.c_str(), rate_hz, log_path.empty() ? "" : ", log ", log_path.c_str());
  std::fflush(stderr);

  const double period = 1.0 / rate_hz;
  double next = period;
  std::vector<pollfd> fds;
  while (g_stop == 0 && !sim.quit_requested()) {
    const double now = hil_sim::monotonic_now_s() - t0;
    if (duration_s > 0.0 && now >= duration_s) break;
    if (now >= next) {
      sim.poll(now);
      next += period;
      if (next < now) next = now + period;
      continue;
    }
    fds.clear();
    fds.push_back({bus.native_handle(), POLLIN, 0});
    control.add_poll_fds(fds);
    const int timeout_ms = static_cast<int>(std::ceil((next - now) * 1e3));
    const int r = ::poll(fds.data(), fds.size(), timeout_ms);
    if (r < 0 && errno != EINTR) {
      std::fprintf(stderr, "proxbase_hil_sim: poll: %s\n", std::strerror(errno));
      break;
    }
    if (r > 0) {
      if (fds[0].revents != 0) sim.poll(hil_sim::monotonic_now_s() - t0);
      control.service(sim);
    }
  }
  std::fprintf(stderr, "proxbase_hil_sim: stopping (%llu frames received, %llu sent, %llu send failures)\n",
               static_cast<unsigned long long>(sim.frames_received()),
               static_cast<unsigned long long>(sim.frames_sent()),
               static_cast<unsigned long long>(sim.send_failures()));
  return 0;
}

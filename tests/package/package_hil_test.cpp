// The robot package, run: the .deb that cpack built is extracted (dpkg-deb -x) into a temporary
// root, and its own proxbased, with its own robot.yaml (paths rewritten to that root), drives the
// HIL rig's simulated drives on vcan. The tools are the extracted proxbase, whose defaults resolve
// into the same root (common/install_paths.hpp). Checked:
//   - systemd's notify protocol: READY=1 once active, WATCHDOG=1 pets while the loop runs;
//   - one model per person: the tracker naming alice switches ComfortRadius to her model
//     (model_owner 'alice', her version), a stranger gets the general one;
//   - `proxbase person forget alice` removes her rows, her model and folder, and the daemon falls
//     back to the general model for her while she is still in view.
#include <gtest/gtest.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>

#include "proxbase/hil_sim/hil_rig.hpp"
#include "proxbase/personalize/preference_store.hpp"
#include "proxbase/proxemics/model_file.hpp"
#include "test_model.hpp"

namespace {

using namespace std::chrono_literals;
using namespace proxbase;
namespace fs = std::filesystem;

std::string run(const std::string& command, int* status = nullptr) {
  std::string out;
  FILE* pipe = ::popen((command + " 2>&1").c_str(), "r");
  if (pipe == nullptr) return out;
  char buf[512];
  while (std::fgets(buf, sizeof buf, pipe)) out += buf;
  const int rc = ::pclose(pipe);
  if (status != nullptr) *status = WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
  return out;
}

std::string read_file(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

void replace_all(std::string& s, const std::string& from, const std::string& to) {
  for (auto at = s.find(from); at != std::string::npos; at = s.find(from, at + to.size())) {
    s.replace(at, from.size(), to);
  }
}

// systemd's side of sd_notify: a datagram socket that collects what the daemon sends.
class NotifySocket {
 public:
  explicit NotifySocket(const fs::path& path) : path_(path) {
    fd_ = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
    sockaddr_un addr{};
    addr.sun_family = AF_UNIX;
    std::snprintf(addr.sun_path, sizeof addr.sun_path, "%s", path.c_str());
    fs::remove(path);
    bound_ = fd_ >= 0 && ::bind(fd_, reinterpret_cast<sockaddr*>(&addr), sizeof addr) == 0;
  }
  ~NotifySocket() {
    if (fd_ >= 0) ::close(fd_);
    fs::remove(path_);
  }
  bool bound() const { return bound_; }
  std::string drain() {
    char buf[4096];
    for (ssize_t n; (n = ::recv(fd_, buf, sizeof buf - 1, 0)) > 0;) {
      buf[n] = '\0';
      received_ += std::string(buf) + "\n";
    }
    return received_;
  }

 private:
  fs::path path_;
  int fd_ = -1;
  bool bound_ = false;
  std::string received_;
};

fs::path find_package() {
  for (const auto& e : fs::directory_iterator(PROXBASE_PACKAGE_DIR)) {
    const auto name = e.path().filename().string();
    if (name.rfind("proxbase_", 0) == 0 && e.path().extension() == ".deb") return e.path();
  }
  return {};
}

// Waits until ComfortRadius comes from `owner`'s model.
bool wait_owner(hil_sim::DaemonLink& link, const std::string& owner, std::chrono::seconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < deadline) {
    link.drain();
    if (link.have_radius() && comms::get_string(link.radius().model_owner) == owner) return true;
    std::this_thread::sleep_for(20ms);
  }
  return false;
}

TEST(RobotPackage, the_extracted_daemon_drives_the_rig_switches_models_per_person_and_forgets_a_person) {
  const fs::path deb = find_package();
  ASSERT_FALSE(deb.empty()) << "no proxbase_*.deb in " << PROXBASE_PACKAGE_DIR
                            << " (the package_builds_with_cpack test makes it)";
  const fs::path root = fs::temp_directory_path() / ("proxbase_pkg_" + std::to_string(::getpid()));
  fs::remove_all(root);
  int status = -1;
  const std::string extracted = run("dpkg-deb -x '" + deb.string() + "' '" + root.string() + "'", &status);
  ASSERT_EQ(status, 0) << extracted;
  const fs::path proxbased = root / "usr/bin/proxbased";
  const fs::path proxbase = root / "usr/bin/proxbase";
  ASSERT_TRUE(fs::exists(proxbased));

  // The package's robot.yaml, its absolute paths moved into the extracted root (what a robot has
  // at /usr/share/proxbase and /var/lib/proxbase). The rig's --set gives the bus (vcan0 in the
  // guest), the loop rate and its throw-away PKI.
  const fs::path config = root / "etc/proxbase/robot.yaml";
  std::string yaml = read_file(config);
  ASSERT_NE(yaml.find("interface: can0"), std::string::npos) << "the robot's config names can0";
  replace_all(yaml, "/usr/share/proxbase", (root / "usr/share/proxbase").string());
  replace_all(yaml, "/var/lib/proxbase", (root / "var/lib/proxbase").string());
  std::ofstream(config) << yaml;
  const fs::path people = root / "var/lib/proxbase/people";
  fs::create_directories(people / "alice");
  // Alice's own model: comfortable further out than the general one, and a version of its own.
  const std::uint32_t alice_version = 4242;
  proxemics::save_model_file(daemon::testing::comfort_test_model(alice_version, {1.1, 0.4, 0.15, 12}),
                             people / "alice/model.pxbm");
  // A store with Alice's trials and her model version, as personalising leaves it.
  const fs::path store_path = root / "var/lib/proxbase/preferences.db";
  {
    personalize::PreferenceStore store(store_path);
    const auto alice = store.ensure_person("alice", "Alice");
    store.ensure_person("bob", "Bob");
    const auto s = store.begin_session(alice.id, "rs", 1);
    personalize::TrialRecord t;
    t.session_id = s;
    t.start_distance_m = 2.0;
    t.speed_mps = 0.2;
    t.stop_distance_m = 1.2;
    t.scenario_json = "{}";
    t.answer = "Yes";
    store.record_trial(t);
    personalize::ModelVersionRecord m;
    m.person_id = alice.id;
    m.model_version_id = alice_version;
    m.file_path = (people / "alice/model.pxbm").string();
    m.file_sha256 = personalize::sha256_file_hex(m.file_path);
    store.add_model_version(m);
  }

  NotifySocket notify(root / "notify.sock");
  ASSERT_TRUE(notify.bound());
  ::setenv("NOTIFY_SOCKET", (root / "notify.sock").c_str(), 1);
  ::setenv("WATCHDOG_USEC", "2000000", 1);  // WatchdogSec=2s as in proxbased.service

  hil_sim::RigOptions o;
  o.config_path = config.string();
  o.daemon_exe = proxbased.string();
  o.out_dir = (root / "rig").string();
  o.loop_rate_hz = 50;
  o.log_prefix = "package";
  o.daemon_overrides = hil_sim::starved_guest_overrides();
  hil_sim::HilRig rig(o);
  const int started = rig.start();
  ::unsetenv("NOTIFY_SOCKET");
  ::unsetenv("WATCHDOG_USEC");
  ASSERT_EQ(started, 0) << "the extracted proxbased did not become active on the rig";
  auto& link = rig.link();

  // The extracted tools check the extracted configuration (with the rig's PKI) without CAN/DDS.
  const std::string check = run("'" + proxbase.string() + "' config check '" + config.string() +
                                "' --set dds.security.pki=" + rig.security().pki_dir, &status);
  EXPECT_EQ(status, 0) << check;
  std::printf("%s", check.c_str());
  // The bring-up (ExecStartPre=+): a missing interface refuses naming it; vcan0 is only set up.
  const std::string setup = "PROXBASE_TOOL='" + proxbase.string() + "' '" +
                            (root / "usr/libexec/proxbase/proxbase-can-setup").string() + "' ";
  const fs::path missing_cfg = root / "missing_can.yaml";
  std::ofstream(missing_cfg) << "can:\n  interface: nosuchcan0\ndds:\n  security: off\n";
  const std::string refused = run(setup + "'" + missing_cfg.string() + "'", &status);
  EXPECT_EQ(status, 1) << refused;
  EXPECT_NE(refused.find("CAN interface 'nosuchcan0'"), std::string::npos) << refused;
  const fs::path vcan_cfg = root / "vcan.yaml";
  std::ofstream(vcan_cfg) << "can:\n  interface: vcan0\ndds:\n  security: off\n";
  const std::string brought_up = run(setup + "'" + vcan_cfg.string() + "'", &status);
  EXPECT_EQ(status, 0) << brought_up;
  std::printf("%s%s", refused.c_str(), brought_up.c_str());

  ASSERT_TRUE(rig.place_person_ahead(0.0, 2.0, {}));
  ASSERT_TRUE(link.wait_person_at(2.0, 0.05, 30s));
  ASSERT_TRUE(wait_owner(link, "general", 20s)) << "a stranger ('sim_person') has the general model";
  const std::uint32_t general_version = link.radius().model_version;
  const float general_radius = link.radius().radius;

  rig.person().set_person_id("alice");
  ASSERT_TRUE(wait_owner(link, "alice", 20s)) << "the tracker named alice: her model did not answer";
  EXPECT_EQ(link.radius().model_version, alice_version);
  EXPECT_GT(link.radius().radius, general_radius + 0.2f) << "her model keeps the robot further away";
  std::printf("package: general model v%u radius %.3f m; alice's v%u radius %.3f m\n", general_version,
              static_cast<double>(general_radius), link.radius().model_version,
              static_cast<double>(link.radius().radius));
  rig.person().set_person_id("bob");
  EXPECT_TRUE(wait_owner(link, "general", 20s)) << "bob has no model of his own";
  rig.person().set_person_id("alice");
  ASSERT_TRUE(wait_owner(link, "alice", 20s));

  // Her data, with the extracted tool's installed defaults (the store and people folder of root).
  const std::string list = run("'" + proxbase.string() + "' person list", &status);
  EXPECT_EQ(status, 0) << list;
  EXPECT_NE(list.find("alice"), std::string::npos) << list;
  EXPECT_NE(list.find((people / "alice/model.pxbm").string()), std::string::npos) << list;
  const std::string exported =
      run("'" + proxbase.string() + "' person export alice --out '" + (root / "export").string() + "'", &status);
  EXPECT_EQ(status, 0) << exported;
  EXPECT_NE(read_file(root / "export/alice.json").find("\"answer\": \"Yes\""), std::string::npos);
  EXPECT_NE(read_file(root / "export/alice_trials.csv").find(",Yes,"), std::string::npos);
  const std::string forget = run("'" + proxbase.string() + "' person forget alice", &status);
  std::printf("%s", forget.c_str());
  EXPECT_EQ(status, 0) << forget;
  EXPECT_NE(forget.find("1 sessions, 1 trials"), std::string::npos) << forget;
  EXPECT_NE(forget.find("1 model versions"), std::string::npos) << forget;
  EXPECT_FALSE(fs::exists(people / "alice")) << "her model folder is still there";
  {
    personalize::PreferenceStore store(store_path);
    EXPECT_FALSE(store.find_person("alice"));
    EXPECT_TRUE(store.find_person("bob"));
  }
  EXPECT_TRUE(wait_owner(link, "general", 20s))
      << "after `person forget alice` her model still answers for her";
  EXPECT_EQ(link.radius().model_version, general_version);

  const std::string notified = notify.drain();
  EXPECT_NE(notified.find("READY=1"), std::string::npos) << notified;
  EXPECT_NE(notified.find("WATCHDOG=1"), std::string::npos) << "no watchdog pet in " << notified;
  rig.stop();
  EXPECT_NE(notify.drain().find("STOPPING=1"), std::string::npos);
  if (std::getenv("PROXBASE_KEEP_TEST_DIR") == nullptr) fs::remove_all(root);
}

}  // namespace

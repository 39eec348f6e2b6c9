// The personalisation commands as a user runs them against the HIL rig: `proxbase rig` (drive
// simulator on vcan, the daemon, a simulated person on DDS) in the background, then
// `proxbase session` (RS, then ATL), `proxbase personalize --out <the daemon's model file>`,
// `proxbase radius --wait-version` and one more session. Real processes, real Cyclone DDS, the
// real SQLite store; the test checks what the commands printed and left in the store.
#include <gtest/gtest.h>

#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <regex>
#include <sstream>
#include <string>

#include "proxbase/hil_sim/child_process.hpp"
#include "proxbase/personalize/preference_store.hpp"
#include "require_socnav1.hpp"
#include "proxbase/proxemics/model_file.hpp"

namespace {

namespace fs = std::filesystem;
namespace pp = proxbase::personalize;
using namespace std::chrono_literals;

std::string read_file(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

struct Run {
  int status = -1;
  std::string output;
};

// Runs `proxbase <args>` to completion, its output kept (and echoed for the test log).
Run proxbase(const std::string& args, const fs::path& log) {
  const std::string cmd = std::string(PROXBASE_APP_EXE) + " " + args + " > " + log.string() + " 2>&1";
  Run r;
  r.status = std::system(cmd.c_str());
  r.output = read_file(log);
  std::cout << "$ proxbase " << args << "\n" << r.output;
  return r;
}

std::int64_t session_id(const std::string& output) {
  std::smatch m;
  const std::regex re(R"(\nsession (\d+) completed)");
  return std::regex_search(output, m, re) ? std::stoll(m[1]) : 0;
}

TEST(RigCliHil, session_and_personalize_commands_against_the_rig_record_stops_and_hot_swap_the_daemon) {
  PROXBASE_REQUIRE_SOCNAV1();
  const fs::path out = fs::temp_directory_path() / ("rig_cli_hil_" + std::to_string(::getpid()));
  fs::remove_all(out);
  fs::create_directories(out);
  // tmpfs: under UML every fsync on the host file system stalls the whole guest (docs/design.md §9).
  const fs::path db = fs::path("/dev/shm") / ("rig_cli_hil_" + std::to_string(::getpid()) + ".db");
  const std::string domain = std::to_string(150 + ::getpid() % 50);
  const fs::path model_file = out / "rig" / "daemon_model.pxbm";
  const auto general = proxbase::proxemics::load_model_file(PROXBASE_SOURCE_DIR "/models/default.pxbm");

  proxbase::hil_sim::ChildProcess rig;
  ASSERT_EQ(rig.start({PROXBASE_SIM_EXE, "rig", "--domain", domain, "--out", (out / "rig").string(),
                       "--person", "1", "--population-seed", "5"},
                      "  [rig] ", true),
            "");
  ASSERT_TRUE(rig.wait_for_line("rig: serving", 240s)) << "the rig did not come up";
  // The rig's throw-away PKI: the tools run as their own roles in it (companion, observer).
  const std::string pki = " --set dds.security.pki=" + (out / "rig" / "pki").string();
  const std::string common = " --person bob --domain " + domain + " --db " + db.string() + pki;

  const auto rs = proxbase("session --sampler rs --trials 3 --seed 1" + common, out / "rs.log");
  ASSERT_EQ(rs.status, 0);
  const auto atl = proxbase("session --sampler atl --trials 4 --seed 2" + common, out / "atl.log");
  ASSERT_EQ(atl.status, 0);
  const auto rs_id = session_id(rs.output), atl_id = session_id(atl.output);
  ASSERT_GT(rs_id, 0);
  ASSERT_GT(atl_id, 0);

  {
    // Every approach was stopped by the simulated person, with the running model's prediction.
    pp::PreferenceStore store(db);
    const auto person = store.find_person("bob");
    ASSERT_TRUE(person);
    const auto trials = store.trials_for_person(person->id);
    ASSERT_EQ(trials.size(), 7u);
    for (const auto& t : trials) {
      EXPECT_EQ(t.stop_source, pp::StopSource::kPerson) << "trial #" << t.id;
      ASSERT_TRUE(t.stop_distance_m);
      EXPECT_GT(*t.stop_distance_m, 0.25);
      EXPECT_LT(*t.stop_distance_m, 2.0);
      EXPECT_TRUE(t.predicted_comfort_m);
      EXPECT_EQ(t.model_version.value_or(0), general.model_version_id);
    }
  }

  const auto personal = proxbase("personalize --person bob --db " + db.string() +
                                     " --model " PROXBASE_SOURCE_DIR "/models/default.pxbm" +
                                     " --train-sessions " +
                                     std::to_string(atl_id) + " --validation-sessions " +
                                     std::to_string(rs_id) + " --out " + model_file.string(),
                                 out / "personalize.log");
  ASSERT_EQ(personal.status, 0);
  const auto installed = proxbase::proxemics::load_model_file(model_file);
  EXPECT_EQ(installed.model_version_id, general.model_version_id + 1);

  // Hot swap: the running daemon's ComfortRadius comes from the personal model ...
  const auto radius = proxbase("radius --domain " + domain + pki + " --wait-version " +
                                   std::to_string(installed.model_version_id) + " --timeout 30",
                               out / "radius.log");
  EXPECT_EQ(radius.status, 0);
  // ... and so do the predictions the next session records.
  const auto after = proxbase("session --sampler rs --trials 2 --seed 3" + common, out / "after.log");
  ASSERT_EQ(after.status, 0);
  {
    pp::PreferenceStore store(db);
    const auto trials = store.trials_for_session(session_id(after.output));
    ASSERT_EQ(trials.size(), 2u);
    for (const auto& t : trials) EXPECT_EQ(t.model_version.value_or(0), installed.model_version_id);
    const auto model = store.latest_model_version(store.find_person("bob")->id);
    ASSERT_TRUE(model);
    EXPECT_EQ(model->model_version_id, installed.model_version_id);
    EXPECT_EQ(model->file_sha256, pp::sha256_file_hex(model_file));
  }

  // SIGTERM ends the rig cleanly (children stopped, exit 0).
  EXPECT_EQ(rig.stop(10s), 0);
  bool summary = false;
  for (const auto& l : rig.lines()) summary = summary || l.find("rig: served 9 approaches") != std::string::npos;
  EXPECT_TRUE(summary) << "the rig did not report 9 served approaches";

  for (const char* suffix : {"", "-wal", "-shm"}) fs::remove(db.string() + suffix);
  if (std::getenv("PROXBASE_KEEP_TEST_DIR") == nullptr) fs::remove_all(out);
}

}  // namespace

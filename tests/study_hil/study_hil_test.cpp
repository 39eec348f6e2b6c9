// `proxbase study` in its default (HIL) mode for one simulated person with few trials: real
// processes (drive simulator on vcan, the daemon), real Cyclone DDS, the real SQLite store.
// Runs the executable exactly as a user would and checks what it left behind.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

#include "proxbase/personalize/preference_store.hpp"
#include "require_socnav1.hpp"
#include "proxbase/proxemics/model_file.hpp"

namespace {

namespace fs = std::filesystem;
namespace pp = proxbase::personalize;

std::string read_file(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

constexpr int kValidation = 3, kTest = 4, kTraining = 6, kAtlBatch = 3;

TEST(StudyHil, one_person_study_records_person_stops_fine_tunes_and_the_daemon_hot_swaps) {
  PROXBASE_REQUIRE_SOCNAV1();
  const fs::path out = fs::temp_directory_path() / ("study_hil_" + std::to_string(::getpid()));
  fs::remove_all(out);
  const std::string model = PROXBASE_SOURCE_DIR "/models/default.pxbm";
  const std::string cmd = std::string(PROXBASE_SIM_EXE) + " study --people 1 --seed 3" +
                          " --trials " + std::to_string(kTraining) + " --atl-batch " +
                          std::to_string(kAtlBatch) + " --validation-trials " +
                          std::to_string(kValidation) + " --test-trials " + std::to_string(kTest) +
                          " --model " + model + " --out " + out.string() + " > " +
                          (out.string() + ".log") + " 2>&1";
  const int status = std::system(cmd.c_str());
  const std::string log = read_file(out.string() + ".log");
  std::cout << log;
  ASSERT_EQ(status, 0) << cmd;

  // Report files, as the in-process mode writes them.
  for (const char* f : {"report.md", "people.csv", "summary.json", "study_chart.svg"})
    EXPECT_TRUE(fs::exists(out / f)) << f;
  const auto summary = nlohmann::json::parse(read_file(out / "summary.json"));
  ASSERT_EQ(summary["mode"], "hil");
  ASSERT_EQ(summary["people"], 1);
  const auto& person = summary["hil"]["people"][0];

  // Every approach is a recorded trial; the simulated person stopped them (stop source person).
  pp::PreferenceStore store(out / "study.db");
  const auto record = store.find_person("study-s3-p0");
  ASSERT_TRUE(record.has_value());
  const auto trials = store.trials_for_person(record->id);
  EXPECT_GE(static_cast<int>(trials.size()), kValidation + kTest + 2 * kTraining);
  int person_stops = 0;
  for (const auto& t : trials) {
    if (t.stop_source != pp::StopSource::kPerson) continue;
    ++person_stops;
    ASSERT_TRUE(t.stop_distance_m.has_value());
    EXPECT_GT(*t.stop_distance_m, 0.25);
    EXPECT_LT(*t.stop_distance_m, 2.05);
    EXPECT_NE(t.scenario_json, "{}");
  }
  EXPECT_GE(person_stops, kValidation + kTest + 2 * kTraining - 2);
  EXPECT_EQ(person["person_stops"].get<int>(), person_stops);

  // A model version row per fine-tuned condition, its file on disk with the stored hash.
  for (const char* row : {"atl_model_row", "rs_model_row"}) {
    const auto id = person[row].get<std::int64_t>();
    ASSERT_GT(id, 0) << row;
    const auto version = store.model_version(id);
    ASSERT_TRUE(version.has_value()) << row;
    EXPECT_EQ(version->person_id, record->id);
    EXPECT_TRUE(fs::exists(version->file_path)) << version->file_path;
    EXPECT_EQ(version->file_sha256, pp::sha256_file_hex(version->file_path));
  }

  // The daemon hot-swapped to the person's fine-tuned model and said so on ComfortRadius.
  const auto general = proxbase::proxemics::load_model_file(model);
  const auto installed = person["installed_model_version"].get<std::uint32_t>();
  EXPECT_NE(installed, general.model_version_id);
  EXPECT_EQ(person["daemon_model_version"].get<std::uint32_t>(), installed);

  // Fine-tuning did not make this person's test error worse than the general model's.
  EXPECT_LE(person["mae_atl"].get<double>(), person["mae_general"].get<double>());
  EXPECT_LE(person["mae_rs"].get<double>(), person["mae_general"].get<double>());

  std::cout << "SUMMARY study_hil: " << trials.size() << " trials, " << person_stops
            << " person stops; MAE general " << person["mae_general"].get<double>() << ", FT-ATL "
            << person["mae_atl"].get<double>() << ", FT-RS " << person["mae_rs"].get<double>()
            << "; per-trial overhead median "
            << summary["hil"]["median_trial_overhead_s"].get<double>() << " s; person "
            << person["seconds"].get<double>() << " s\n";
  if (std::getenv("PROXBASE_KEEP_TEST_DIR") == nullptr) fs::remove_all(out);
}

}  // namespace

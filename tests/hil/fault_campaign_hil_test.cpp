// The fault campaign end to end on real vcan: `proxbase faults` runs every fault from a fresh rig
// (simulator process, daemon process, simulated person on DDS) and every row must hold: the base
// stops short of the floor, at rest, naming a reason the fault calls for.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include <nlohmann/json.hpp>

#include "proxbase/hil_sim/fault_campaign.hpp"

namespace {

TEST(FaultCampaign, every_fault_stops_the_base_short_of_the_floor_naming_its_reason) {
  const auto out = std::filesystem::temp_directory_path() /
                   ("proxbase_faults_" + std::to_string(::getpid()));
  std::filesystem::create_directories(out);
  const std::string json = (out / "faults.json").string();
  const std::string command = std::string(PROXBASE_SIM_EXE) + " faults --out " + out.string() +
                              " --json " + json + " --markdown " + (out / "faults.md").string();
  const int status = std::system(command.c_str());
  std::ifstream in(json);
  ASSERT_TRUE(in.good()) << "no table written by: " << command;
  const auto rows = nlohmann::json::parse(in);
  EXPECT_EQ(rows.size(), proxbase::hil_sim::fault_names().size()) << "every fault ran";
  for (const auto& r : rows) {
    SCOPED_TRACE(r["fault"].get<std::string>());
    EXPECT_TRUE(r["ok"].get<bool>()) << r.dump();
    EXPECT_GE(r["closest_m"].get<double>(), r["floor_m"].get<double>());
    EXPECT_TRUE(r["at_rest"].get<bool>());
  }
  EXPECT_EQ(status, 0);
  std::ifstream table(out / "faults.md");
  std::printf("%s\n", std::string(std::istreambuf_iterator<char>(table), {}).c_str());
}

}  // namespace

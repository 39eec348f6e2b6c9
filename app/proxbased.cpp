// proxbased: the robot daemon alone (RT loop, CANopen master, predictor, watchdogs, DDS with
// security). It links only what runs on the robot: firmware_if, control, comms and proxemics_rt;
// no trainer, no preference store (SQLite), no simulator. `proxbase run` is the same daemon.
#include <CLI/CLI.hpp>

#include <cstdio>
#include <exception>

#include "daemon_main.hpp"

int main(int argc, char** argv) {
  CLI::App app{"proxbased: the proxbase robot daemon (drives on CAN, DDS with security)"};
  app.set_version_flag("--version", "proxbased 0.1.0");
  proxbase::app::RunOptions options;
  proxbase::app::add_run_options(&app, options);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  try {
    return proxbase::app::run_daemon(options, "proxbased");
  } catch (const std::exception& e) {
    std::fprintf(stderr, "proxbased: error: %s\n", e.what());
    return 1;
  }
}

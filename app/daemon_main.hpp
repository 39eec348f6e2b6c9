// The robot daemon's command line, shared by `proxbased` (the daemon's own executable, what the
// robot runs) and `proxbase run` (the same daemon from the tools' executable).
#pragma once

#include <CLI/CLI.hpp>

#include <string>
#include <vector>

namespace proxbase::app {

struct RunOptions {
  std::string config_path;
  std::vector<std::string> overrides;
  bool print_params = false;
  double duration_s = 0.0;
};

void add_run_options(CLI::App* app, RunOptions& options);

// Loads the configuration, configures and activates the daemon, runs until SIGINT/SIGTERM (or
// --duration), shuts down. Prints "<name>: active (...)" once the RT loop runs; exit codes:
// 0 stopped, 2 bad configuration, 3 configure failed, 4 activate failed, 5 the shutdown was not
// confirmed by fresh drive feedback.
int run_daemon(const RunOptions& options, const char* name);

}  // namespace proxbase::app

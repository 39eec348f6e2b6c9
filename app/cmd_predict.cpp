// `proxbase predict --model FILE [--input FILE|-] [--tau T]`: scenarios in SocNav1's line format
// (one JSON object per line; cm / deg; humans[0] is the person; robot at the origin facing -y)
// in, one JSON result per line out: the score, the 14 features by name, and the comfort distance
// along the person -> robot ray (the bearing at which the robot stands). A malformed line (bad
// JSON, invalid UTF-8, missing fields) gives {"line": N, "error": "..."} on stdout and the same
// reason on stderr, and the run continues; the exit code is 1 when any line failed. The per-line
// work is learn::predict_jsonl_line (predict_line.hpp), shared with the fuzz harness.
#pragma GCC diagnostic ignored "-Wpsabi"  // engine.hpp vector helpers
#include <cmath>
#include <fstream>
#include <iostream>
#include <memory>
#include <string>

#include "command_registry.hpp"
#include "proxbase/proxemics/comfort_predictor.hpp"
#include "proxbase/proxemics/engine.hpp"
#include "proxbase/learn/predict_line.hpp"
#include "proxbase/proxemics/model_file.hpp"

namespace proxbase::app {
namespace {

namespace pr = proxbase::proxemics;

struct PredictOptions {
  std::string model;
  std::string input = "-";
  double tau = std::nan("");  // default: the model file's tau_default
};

int run_predict(const PredictOptions& options) {
  pr::ModelData model;
  try {
    model = pr::load_model_file(options.model);
  } catch (const std::exception& e) {
    std::cerr << "proxbase predict: " << e.what() << "\n";
    return 1;
  }
  auto engine = std::make_unique<pr::DefaultEngine>();
  std::string error;
  if (!engine->load(model, &error)) {
    std::cerr << "proxbase predict: " << error << "\n";
    return 1;
  }
  auto predictor = std::make_unique<pr::ComfortPredictor>();
  pr::ComfortConfig config;
  config.tau = static_cast<float>(std::isnan(options.tau) ? model.tau_default : options.tau);
  if (!predictor->configure(config, &error)) {
    std::cerr << "proxbase predict: " << error << "\n";
    return 1;
  }
  std::ifstream file;
  std::istream* in = &std::cin;
  if (options.input != "-") {
    file.open(options.input);
    if (!file) {
      std::cerr << "proxbase predict: cannot open " << options.input << "\n";
      return 1;
    }
    in = &file;
  }
  const std::string source = options.input == "-" ? "<stdin>" : options.input;
  int failures = 0, lines = 0;
  std::string line;
  for (int n = 1; std::getline(*in, line); ++n) {
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    ++lines;
    const learn::PredictLineResult r =
        learn::predict_jsonl_line(line, n, source, *engine, *predictor);
    if (!r.ok) {
      ++failures;
      std::cerr << "proxbase predict: line " << n << " refused: " << r.error << "\n";
    }
    std::cout << r.json << "\n";
  }
  std::cout.flush();
  if (failures > 0) {
    std::cerr << "proxbase predict: " << failures << " of " << lines << " lines refused\n";
  }
  return failures == 0 ? 0 : 1;
}

const CommandRegistrar registrar([](CLI::App& root) {
  auto options = std::make_shared<PredictOptions>();
  CLI::App* cmd = root.add_subcommand(
      "predict", "Score SocNav1-format scenarios (JSON lines) and give the comfort distance");
  cmd->add_option("--model", options->model, "model file (.pxbm)")->required();
  cmd->add_option("--input", options->input, "JSON-lines file, or - for stdin")
      ->capture_default_str();
  cmd->add_option("--tau", options->tau, "comfort threshold (default: the model's, usually 50)");
  cmd->callback([options] { exit_code() = run_predict(*options); });
});

}  // namespace
}  // namespace proxbase::app

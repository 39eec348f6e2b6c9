// One line of `proxbase predict` (not RT): a scenario in SocNav1's line format (one JSON object;
// cm / deg; humans[0] is the person; robot at the origin facing -y) scored by the engine, with
// its 14 features and the comfort distance along the person -> robot ray. Lives here, not in
// app/, so the command and the fuzz harness (fuzz/predict_line_fuzz.cpp) run the same code.
#pragma once

#include <string>

#include "proxbase/proxemics/comfort_predictor.hpp"
#include "proxbase/proxemics/engine.hpp"

namespace proxbase::learn {

struct PredictLineResult {
  bool ok = false;
  // One JSON object, no newline, always valid UTF-8 (invalid bytes of the input that an error
  // message quotes become U+FFFD): the result, or {"line": N, "error": "..."} when !ok.
  std::string json;
  std::string error;  // why the line was refused (when !ok), valid UTF-8
};

// Never throws for a bad line (malformed JSON, invalid UTF-8, missing fields, a scene the
// features refuse): that is a result with ok = false, so one bad line cannot end a run.
// `source` names the input in error messages ("<stdin>" or the file).
PredictLineResult predict_jsonl_line(const std::string& line, int line_number,
                                     const std::string& source, const proxemics::DefaultEngine& engine,
                                     proxemics::ComfortPredictor& predictor);

}  // namespace proxbase::learn

// proxbase personalize: fine-tune the comfort model (its last hidden and output layers) on one
// person's stored trials. The work is personalize_person() (proxbase/personalize/
// personalize.hpp): person stops only, outliers removed, validation on held-out RS trials,
// model file written atomically, a model version stored. On the robot pass --out <the daemon's
// model.path>: the daemon's model watcher hot-swaps the new file without stopping the loop. A
// store that fails SQLite's integrity check is refused (exit 2) before anything is read from it.
#include <cstdio>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "command_registry.hpp"
#include "proxbase/common/install_paths.hpp"
#include "proxbase/daemon/daemon.hpp"
#include "proxbase/daemon/model_gate.hpp"
#include "proxbase/personalize/personalize.hpp"
#include "proxbase/proxemics/model_file.hpp"

namespace proxbase::app {
namespace {

namespace pp = personalize;

struct PersonalizeFlags {
  std::string person;
  std::string db = install::paths().store().string();
  std::string model = install::paths().general_model().string();
  std::string out;  // default: <state>/people/<person>/model.pxbm, what the daemon loads for them
  std::string config = install::paths().robot_config().string();  // the daemon's: its model gate
  bool from_latest = false;
  std::vector<std::int64_t> train_sessions;       // empty = every session not held out
  std::vector<std::int64_t> validation_sessions;  // empty = the last RS trials
};

int run_personalize_command(const PersonalizeFlags& f) {
  // The daemon's configuration first: its plausibility gate decides which epochs may be kept.
  std::function<std::string(const proxemics::ModelData&)> gate;
  try {
    gate = daemon::model_gate(daemon::load_config(f.config, {}));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "personalize: robot configuration %s (--config): %s\n", f.config.c_str(),
                 e.what());
    return 2;
  }
  pp::PreferenceStore store(f.db);
  // Before anything is read from it (personalize_person checks again for its other callers).
  try {
    pp::require_sound_store(store);
  } catch (const pp::StoreError& e) {
    std::fprintf(stderr, "personalize: %s\n", e.what());
    return 2;
  }
  const auto person = store.find_person(f.person);
  if (!person) {
    std::fprintf(stderr, "personalize: no person '%s' in %s\n", f.person.c_str(), f.db.c_str());
    return 2;
  }
  std::filesystem::path base_path = f.model;
  std::optional<std::int64_t> parent_row;
  if (f.from_latest) {
    if (const auto latest = store.latest_model_version(person->id)) {
      base_path = latest->file_path;
      parent_row = latest->id;
    }
  }
  const auto base = proxemics::load_model_file(base_path);
  std::filesystem::path out = f.out;
  if (out.empty()) {
    const auto own = install::person_model(install::paths().people_dir(), f.person);
    if (!own) {
      std::fprintf(stderr, "personalize: person id '%s' cannot name a model folder (%s); pass --out\n",
                   f.person.c_str(), install::kPersonIdRule);
      return 2;
    }
    out = *own;
  }
  if (out.has_parent_path()) std::filesystem::create_directories(out.parent_path());
  pp::PersonalizeOptions options;
  options.training_sessions = f.train_sessions;
  options.validation_sessions = f.validation_sessions;
  options.fine_tune.gate = std::move(gate);
  const auto r = pp::personalize_person(store, f.person, base, parent_row, out, options);
  const auto& m = r.report;
  std::printf("personalize %s: base %s (version %u) -> %s (version %u)\n", f.person.c_str(),
              base_path.c_str(), base.model_version_id, out.c_str(), r.model.model_version_id);
  std::printf("  trials: %zu training, %zu validation, %zu outliers removed\n",
              r.training_trial_ids.size(), r.validation_trial_ids.size(),
              r.outlier_trial_ids.size());
  std::printf("  examples: %d training, %d validation; learning rate %.0e, best epoch %d\n",
              m.train_examples, m.validation_examples, m.learning_rate, m.best_epoch);
  if (m.gate_refusals > 0) {
    std::printf("  the daemon's plausibility gate (%s) refused %d epochs better on validation; "
                "the last: %s\n", f.config.c_str(), m.gate_refusals, m.gate_refusal.c_str());
  }
  std::printf("  MAE (score points): training %.2f -> %.2f, validation %.2f -> %.2f; %.2f s\n",
              m.train_mae_before, m.train_mae_after, m.validation_mae_before,
              m.validation_mae_after, m.seconds);
  std::printf("  model version row %lld in %s\n", static_cast<long long>(r.model_version_row),
              f.db.c_str());
  return 0;
}

const CommandRegistrar kRegistrar([](CLI::App& root) {
  auto f = std::make_shared<PersonalizeFlags>();
  auto* cmd = root.add_subcommand(
      "personalize",
      "fine-tune the comfort model on a person's stored stops (its last three layers)");
  cmd->add_option("--person", f->person, "person id in the store")->required();
  cmd->add_option("--db", f->db, "preference store (SQLite)")->capture_default_str();
  cmd->add_option("--model", f->model, "base (general) model file")->capture_default_str();
  cmd->add_option("--out", f->out,
                  "new model file (default models/<person>.pxbm); on the robot: the daemon's "
                  "model.path, which it hot-swaps");
  cmd->add_option("--config", f->config,
                  "the daemon's robot configuration: only epochs its model plausibility gate "
                  "accepts are kept")
      ->capture_default_str();
  cmd->add_flag("--from-latest", f->from_latest,
                "start from the person's latest stored model version instead of --model");
  cmd->add_option("--train-sessions", f->train_sessions,
                  "train on these sessions only (ids, comma separated; default: every session "
                  "not held out for validation)")->delimiter(',');
  cmd->add_option("--validation-sessions", f->validation_sessions,
                  "validate on these sessions (ids; default: the last quarter of the RS trials)")
      ->delimiter(',');
  cmd->callback([f] { exit_code() = run_personalize_command(*f); });
});

}  // namespace
}  // namespace proxbase::app

// proxbase study: the study's protocol on simulated people. By default on the
// HIL rig (hil_sim/scenario/hil_study.hpp): the drive simulator on vcan, the daemon, preference
// sessions over DDS, the SQLite store, personalize and the daemon's hot swap. --in-process: the
// fast mode (hil_sim's simulated approach). Both share the protocol, labels, fine-tuning,
// evaluation and report (hil_sim/study/study.hpp).
#include <net/if.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>

#include "command_registry.hpp"
#include "proxbase/daemon/daemon.hpp"
#include "proxbase/baseline/fit.hpp"
#include "proxbase/daemon/model_gate.hpp"
#include "proxbase/hil_sim/hil_study.hpp"
#include "proxbase/hil_sim/study.hpp"
#include "proxbase/learn/evaluate.hpp"
#include "proxbase/learn/socnav1.hpp"
#include "proxbase/learn/trainer.hpp"
#include "proxbase/proxemics/model_file.hpp"

namespace proxbase::app {
namespace {

namespace pl = learn;
namespace pp = personalize;

struct StudyFlags {
  bool in_process = false;
  std::vector<std::uint64_t> seeds;  // in-process: several populations, pooled
  bool json = false;
  std::string model = PROXBASE_SOURCE_DIR "/models/default.pxbm";  // the committed model
  std::string socnav1;
  std::string out = "study_report";
  std::string store;  // in-process: write every stop (both conditions) to this new store
  proxbase::hil_sim::StudyOptions options;
  // HIL mode
  std::string iface = "vcan0";
  std::string config = PROXBASE_SOURCE_DIR "/config/robot.yaml";
  std::string questions = PROXBASE_SOURCE_DIR "/data/questions.json";
  std::string db;
  double rate_hz = 100.0;
  double stop_timeout_s = 60.0;
  bool verbose = false;
};

int run_study_command(const StudyFlags& f) {
  if (!f.in_process && ::if_nametoindex(f.iface.c_str()) == 0) {
    std::fprintf(stderr,
                 "proxbase study: no CAN interface %s here. The default mode drives the daemon and "
                 "the drive simulator over vcan: run it as `scripts/with_vcan.sh build/app/proxbase "
                 "study ...` (native vcan or User-Mode Linux), or pass --in-process for the fast "
                 "simulation without daemon, DDS or vcan\n",
                 f.iface.c_str());
    return 2;
  }
  if (!f.store.empty() && (!f.in_process || std::filesystem::exists(f.store))) {
    std::fprintf(stderr, "proxbase study: --store writes a new store of an --in-process study (%s)\n",
                 f.in_process ? "the file exists" : "the HIL study records into --db");
    return 2;
  }
  // Fine-tuning keeps only models the daemon of this configuration would accept (both modes:
  // the in-process figures are those of models the robot would run).
  proxbase::hil_sim::StudyOptions options = f.options;
  try {
    options.fine_tune.gate = daemon::model_gate(daemon::load_config(f.config, {}));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "proxbase study: robot configuration %s (--config): %s\n", f.config.c_str(),
                 e.what());
    return 2;
  }
  const auto dataset = pl::load_socnav1(pl::resolve_socnav1_dir(f.socnav1));
  proxemics::ModelData general;
  if (std::filesystem::exists(f.model)) {
    general = proxemics::load_model_file(f.model);
  } else {
    std::fprintf(stderr, "proxbase study: %s not found; training a general model (the default recipe)\n",
                 f.model.c_str());
    general = pl::train_on_training_items(pl::tuning_data(dataset), proxbase::baseline::default_recipe()).model;
  }
  const std::vector<proxemics::FeatureVector> dev = pl::atl_training_domain(dataset);
  const auto started = std::chrono::steady_clock::now();
  proxbase::hil_sim::StudyResult result;
  if (f.in_process) {
    if (f.seeds.empty()) {
      result = proxbase::hil_sim::run_study(general, dev, options);
    } else {
      // Several populations pooled: the same protocol per seed, one report over all the people.
      std::vector<proxbase::hil_sim::StudyResult> runs;
      for (const std::uint64_t seed : f.seeds) {
        auto o = options;
        o.seed = seed;
        runs.push_back(proxbase::hil_sim::run_study(general, dev, o));
      }
      result = proxbase::hil_sim::pool_studies(runs);
    }
  } else {
    hil_sim::HilStudyOptions h;
    h.rig.iface = f.iface;
    h.rig.config_path = f.config;
    h.rig.loop_rate_hz = f.rate_hz;
    h.rig.verbose = f.verbose;
    h.out_dir = f.out;
    h.db = f.db;
    h.questions = f.questions;
    h.stop_timeout = std::chrono::milliseconds(static_cast<long>(f.stop_timeout_s * 1000));
    if (const int rc = hil_sim::run_hil_study(general, dev, options, h, result); rc != 0) return rc;
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  proxbase::hil_sim::write_study_report(result, f.out);
  if (!f.store.empty()) {
    pp::PreferenceStore store(f.store);
    const int n = proxbase::hil_sim::record_study_trials(result, store);
    std::fprintf(stderr, "study: %d stops (physical and virtual) recorded in %s\n", n,
                 f.store.c_str());
  }
  if (f.json) {
    std::cout << proxbase::hil_sim::summary_json(result) << '\n';
  } else {
    const auto& s = result.summary;
    std::printf("%zu people: test MAE general %.2f, FT-ATL %.2f (%.1f%% lower, p=%.2g), FT-RS %.2f "
                "(%.1f%% lower, p=%.2g); median comfort error %.1f / %.1f / %.1f cm\nreport: %s\n",
                result.people.size(), s.mean_mae_general, s.mean_mae_atl,
                100 * s.improvement_atl, s.atl_vs_general.p_lower, s.mean_mae_rs,
                100 * s.improvement_rs, s.rs_vs_general.p_lower, s.median_cm_general,
                s.median_cm_atl, s.median_cm_rs, (std::filesystem::path(f.out) / "report.md").c_str());
    if (result.mode == "hil") {
      std::printf("HIL: per-trial overhead beyond travel: median %.3f s (p90 %.3f s), travel median "
                  "%.2f s; %.1f s per person (median); slowest fine-tuning %.2f s; daemon "
                  "hot-swapped and reported the FT model for %d/%zu people\n",
                  s.median_trial_overhead_s, s.p90_trial_overhead_s, s.median_travel_s,
                  s.median_person_seconds, s.max_fine_tune_seconds, s.model_swaps_confirmed,
                  result.people.size());
    }
    std::printf("study: %s mode, %.1f s in all\n", result.mode.c_str(), seconds);
  }
  return 0;
}

const CommandRegistrar kRegistrar([](CLI::App& root) {
  auto flags = std::make_shared<StudyFlags>();
  auto* cmd = root.add_subcommand("study", "reproduce the personalisation study on simulated people");
  cmd->add_flag("--in-process", flags->in_process,
                "fast mode: simulate approaches in-process (no daemon, no DDS, no vcan); default: "
                "the daemon and the drive simulator over vcan and DDS");
  cmd->add_option("--people", flags->options.people, "simulated people")->capture_default_str();
  cmd->add_option("--seed", flags->options.seed, "seed of the population and trials")
      ->capture_default_str();
  cmd->add_option("--trials", flags->options.training_trials, "training trials per condition")
      ->capture_default_str();
  cmd->add_option("--model", flags->model, "general model file")->capture_default_str();
  cmd->add_option("--socnav1", flags->socnav1, "SocNav1 directory (dev scenarios for ATL)");
  cmd->add_option("--out", flags->out, "report directory")->capture_default_str();
  cmd->add_option("--store", flags->store,
                  "in-process: also record every stop, physical and virtual condition, in this new "
                  "preference store (for `proxbase mapping`)");
  cmd->add_flag("--no-virtual", [flags](std::int64_t) { flags->options.virtual_condition = false; },
                "skip the virtual-robot condition");
  cmd->add_option("--validation-trials", flags->options.validation_trials,
                  "RS validation trials per person")->capture_default_str();
  cmd->add_option("--test-trials", flags->options.test_trials, "RS test trials per person")
      ->capture_default_str();
  cmd->add_option("--atl-batch", flags->options.atl_batch, "ATL retrains after this many trials")
      ->capture_default_str();
  cmd->add_option("--speed", flags->options.approach.speed_mps, "approach speed, m/s")
      ->capture_default_str();
  cmd->add_option("--iface", flags->iface, "HIL: CAN interface")->capture_default_str();
  cmd->add_option("--config", flags->config, "robot configuration (YAML): the HIL rig's daemon and, in both modes, the model gate fine-tuning must pass")
      ->capture_default_str();
  cmd->add_option("--rate-hz", flags->rate_hz, "HIL: daemon loop rate, Hz")->capture_default_str();
  cmd->add_option("--db", flags->db, "HIL: preference store (default: <out>/study.db, fresh)");
  cmd->add_option("--questions", flags->questions, "HIL: dialogue question set")
      ->capture_default_str();
  cmd->add_option("--stop-timeout", flags->stop_timeout_s, "HIL: s to wait for a trial's stop")
      ->capture_default_str();
  cmd->add_option("--trained-layers", flags->options.fine_tune.trained_layers,
                  "how many of the model's last layers fine-tuning trains (1 = the output layer "
                  "alone, the study's recipe; the model has 4)")
      ->capture_default_str()
      ->check(CLI::Range(1, 4));
  cmd->add_option("--population", flags->options.population_kind,
                  "simulated people: family (the project's own) | extended (people unlike them)")
      ->check(CLI::IsMember({"family", "extended"}))
      ->capture_default_str();
  cmd->add_flag("--at-rest-labels", [flags](std::int64_t) { flags->options.corrected_labels = false; },
                "learn the distance at rest (the old label) instead of press + speed x reaction time");
  cmd->add_flag("--no-bearing-correction", [flags](std::int64_t) { flags->options.correction.enabled = false; },
                "the personal model without its bearing correction (the fine-tuned network alone)");
  cmd->add_flag("--no-fine-tune", [flags](std::int64_t) { flags->options.fine_tune_network = false; },
                "the personal model = the general network + the bearing correction (no fine-tuning)");
  cmd->add_flag("--correction-train-only", [flags](std::int64_t) { flags->options.correction_uses_validation = false; },
                "the bearing correction fits the training stops only (not the validation stops)");
  cmd->add_flag("--correction-no-floor-halts",
                [flags](std::int64_t) { flags->options.correction.floor_halts = false; },
                "the bearing correction fits the stops only (not the floor halts as one-sided bounds)");
  cmd->add_option("--correction-trim", flags->options.correction.trim_sds,
                  "the bearing correction leaves out stops whose residual is more than this many "
                  "robust sds from the median (0 = keeps every stop)")->capture_default_str();
  cmd->add_option("--slow-zone", flags->options.slow_zone_m,
                  "in-process: drive the last stretch, from this far (m) beyond the general model's "
                  "comfort distance, at --slow-speed (0 = off)")->capture_default_str();
  cmd->add_option("--slow-speed", flags->options.slow_speed_mps, "in-process: the slow stretch's speed, m/s")
      ->capture_default_str();
  cmd->add_flag("--no-reaction-task", [flags](std::int64_t) { flags->options.reaction_task = false; },
                "every person gets the reaction-time prior (0.5 s) instead of their measured time");
  cmd->add_flag("--fixed-start", [flags](std::int64_t) { flags->options.start_from_room = false; },
                "start every approach at 2 m instead of as far as the room allows");
  cmd->add_option("--seeds", flags->seeds,
                  "in-process: run these seeds' populations and report them pooled (e.g. the held-out "
                  "9001,9002: docs/personalization.md)")
      ->delimiter(',');
  cmd->add_flag("-v,--verbose", flags->verbose, "HIL: echo the simulator's and daemon's output");
  cmd->add_flag("--json", flags->json, "print the summary as JSON");
  cmd->callback([flags] { exit_code() = run_study_command(*flags); });
});

}  // namespace
}  // namespace proxbase::app

// proxbase study: the study's protocol on simulated people (issue 5 item 7). This file wires the
// fast in-process mode (--in-process), which shares labels, fine-tuning and evaluation with the
// on-robot path (proxemics_rt/personalize/study.hpp); the DDS/vcan-driven mode is added later.
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>

#include "command_registry.hpp"
#include "proxbase/personalize/study.hpp"
#include "proxbase/proxemics/learn/socnav1.hpp"
#include "proxbase/proxemics/learn/trainer.hpp"
#include "proxbase/proxemics/model_file.hpp"

namespace proxbase::app {
namespace {

namespace pl = proxemics::learn;
namespace pp = personalize;

struct StudyFlags {
  bool in_process = false;
  bool json = false;
  std::string model = "models/default.pxbm";
  std::string socnav1;
  std::string out = "study_report";
  pp::StudyOptions options;
};

int run_study_command(const StudyFlags& f) {
  if (!f.in_process) {
    std::fprintf(stderr,
                 "proxbase study: the daemon/vcan-driven mode is not wired yet; use --in-process\n");
    return 2;
  }
  const auto dataset = pl::load_socnav1(pl::resolve_socnav1_dir(f.socnav1));
  proxemics::ModelData general;
  if (std::filesystem::exists(f.model)) {
    general = proxemics::load_model_file(f.model);
  } else {
    std::fprintf(stderr, "proxbase study: %s not found; training a general model (learn defaults)\n",
                 f.model.c_str());
    general = pl::train_model(pl::make_examples(dataset.train), pl::make_examples(dataset.dev),
                              pl::TrainConfig{})
                  .model;
  }
  std::vector<proxemics::FeatureVector> dev;
  for (const auto& item : dataset.dev) dev.push_back(pl::item_features(item));
  const auto result = pp::run_study(general, dev, f.options);
  pp::write_study_report(result, f.out);
  if (f.json) {
    std::cout << pp::summary_json(result) << '\n';
  } else {
    const auto& s = result.summary;
    std::printf("%zu people: test MAE general %.2f, FT-ATL %.2f (%.1f%% lower, p=%.2g), FT-RS %.2f "
                "(%.1f%% lower, p=%.2g); median comfort error %.1f / %.1f / %.1f cm\nreport: %s\n",
                result.people.size(), s.mean_mae_general, s.mean_mae_atl,
                100 * s.improvement_atl, s.atl_vs_general.p_lower, s.mean_mae_rs,
                100 * s.improvement_rs, s.rs_vs_general.p_lower, s.median_cm_general,
                s.median_cm_atl, s.median_cm_rs, (std::filesystem::path(f.out) / "report.md").c_str());
  }
  return 0;
}

const CommandRegistrar kRegistrar([](CLI::App& root) {
  auto flags = std::make_shared<StudyFlags>();
  auto* cmd = root.add_subcommand("study", "reproduce the personalisation study on simulated people");
  cmd->add_flag("--in-process", flags->in_process,
                "simulate approaches in-process (no daemon, no DDS, no vcan)");
  cmd->add_option("--people", flags->options.people, "simulated people")->capture_default_str();
  cmd->add_option("--seed", flags->options.seed, "seed of the population and trials")
      ->capture_default_str();
  cmd->add_option("--trials", flags->options.training_trials, "training trials per condition")
      ->capture_default_str();
  cmd->add_option("--model", flags->model, "general model file")->capture_default_str();
  cmd->add_option("--socnav1", flags->socnav1, "SocNav1 directory (dev scenarios for ATL)");
  cmd->add_option("--out", flags->out, "report directory")->capture_default_str();
  cmd->add_flag("--json", flags->json, "print the summary as JSON");
  cmd->callback([flags] { exit_code() = run_study_command(*flags); });
});

}  // namespace
}  // namespace proxbase::app

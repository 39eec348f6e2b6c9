// proxbase baseline sfm: the social-force baseline fitted by pagmo2's genetic algorithm, beside
// the network, on the same SocNav1 items. Only argument wiring and printing; the model and the
// fit live in learning/baseline.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "command_registry.hpp"
#include "proxbase/baseline/fit.hpp"
#include "proxbase/baseline/social_force.hpp"
#include "proxbase/learn/evaluate.hpp"
#include "proxbase/learn/socnav1.hpp"
#include "proxbase/proxemics/model_file.hpp"

namespace proxbase::app {
namespace {

namespace pb = baseline;
namespace pl = learn;

// The study's figures (§II): social force model 28.64, network 13.90, network + smoothing 13.70.
constexpr double kStudySfmMae = 28.64;
constexpr double kStudyNetworkMae = 13.90;
constexpr double kStudyNetworkSmoothedMae = 13.70;

std::string cell(const std::optional<double>& v, const char* missing) {
  if (!v) return missing;
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.2f", *v);
  return buf;
}

nlohmann::json maybe(const std::optional<double>& v) { return v ? nlohmann::json(*v) : nlohmann::json(nullptr); }

const CommandRegistrar baseline_cmd([](CLI::App& root) {
  auto* cmd = root.add_subcommand("baseline", "baselines the proxemics network is compared with");
  cmd->require_subcommand(1);
  auto* sfm = cmd->add_subcommand(
      "sfm", "social force model of discomfort fitted by a genetic algorithm (pagmo2), beside the network");
  struct Opts {
    std::string data, out, load, json, predictions;
    std::string model = PROXBASE_SOURCE_DIR "/models/default.pxbm";  // the committed network
    pb::GaConfig ga;
    int cv_folds = 10;
    bool network_cv = true;  // about 1.5 min of the default run's ~1.6
  };
  auto o = std::make_shared<Opts>();
  sfm->add_option("--data", o->data, "SocNav1 directory (default: $SOCNAV1_DIR, then the build default)");
  sfm->add_option("--seed", o->ga.seed, "GA seed (population and operators)")->capture_default_str();
  sfm->add_option("--generations", o->ga.generations, "GA generations (each CV fold as well)")
      ->capture_default_str()->check(CLI::PositiveNumber);
  sfm->add_option("--population", o->ga.population, "GA population size (even, >= 4)")->capture_default_str();
  sfm->add_option("--out", o->out, "write the fitted parameters (JSON, reloadable with --load)");
  sfm->add_option("--load", o->load, "evaluate saved parameters instead of fitting (CV figure: the file's)");
  sfm->add_option("--json", o->json, "write the figures of both models as JSON");
  sfm->add_option("--predictions", o->predictions,
                  "write the baseline's out-of-fold CV predictions (identifier,score,prediction CSV)");
  sfm->add_option("--cv-folds", o->cv_folds, "grouped CV folds for the baseline (0 = no CV)")
      ->capture_default_str()->check(CLI::NonNegativeNumber);
  sfm->add_option("--model", o->model, "the network to compare with")->capture_default_str();
  // On by default so the default run's table is complete; CLI11 would show a negatable flag's
  // default as {false}, so the help text says it.
  sfm->add_flag("--network-cv,!--no-network-cv", o->network_cv,
                "cross-validate the network too (on by default; retrains the default recipe per fold, "
                "1.5-3 min, as proxbase eval --split cv10, on the same folds)");
  sfm->callback([o] {
    if (o->cv_folds == 1) throw CLI::ValidationError("--cv-folds", "must be 0 or at least 2");
    const auto t0 = std::chrono::steady_clock::now();
    auto elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(); };
    const pl::SocNavDataset ds = pl::load_socnav1(pl::resolve_socnav1_dir(o->data));
    std::fprintf(stderr, "%s\n", pl::describe(ds.counts).c_str());
    const pl::TuningData data = pl::tuning_data(ds);  // train (1300) for the fit; dev is not used
    const pl::Examples test = pl::make_examples(ds.test);

    pb::SfmRecord rec;
    nlohmann::json sfm_json;
    std::optional<double> sfm_cv;
    std::vector<double> fold_mae;
    if (!o->load.empty()) {
      rec = pb::load_sfm_file(o->load);
      std::fprintf(stderr, "sfm: loaded %s (seed %u, %u generations, population %u)\n", o->load.c_str(), rec.seed,
                   rec.generations, rec.population);
      rec.train_mae = pl::mean_absolute_error(pb::social_force_scores(rec.params, data.train.x), data.train.y);
      sfm_cv = rec.cv_mae;
      sfm_json["loaded_from"] = o->load;
    } else {
      const unsigned every = std::max(1u, o->ga.generations / 10u);
      std::fprintf(stderr, "sfm: fitting on %d training items: pagmo::sga, population %u, %u generations, seed %u\n",
                   data.train.size(), o->ga.population, o->ga.generations, o->ga.seed);
      const pb::FitResult fit = pb::fit_social_force(data.train, o->ga, [&](unsigned g, double best) {
        if (g % every == 0 || g == o->ga.generations) {
          std::fprintf(stderr, "sfm: generation %4u/%u  best train MAE %.3f  (%.1f s)\n", g, o->ga.generations, best,
                       elapsed());
        }
      });
      rec.params = fit.params;
      rec.seed = o->ga.seed;
      rec.generations = o->ga.generations;
      rec.population = o->ga.population;
      rec.train_mae = fit.train_mae;
      sfm_json["starting_train_mae"] = fit.starting_mae;
      sfm_json["fitness_evaluations"] = fit.fitness_evaluations;
      sfm_json["fit_seconds"] = fit.seconds;
      if (o->cv_folds > 0) {
        const double cv_t0 = elapsed();
        const pb::SfmCvResult cv = pb::cross_validate_social_force(ds, o->ga, o->cv_folds, [&](int f, double mae) {
          std::fprintf(stderr, "sfm cv: fold %d/%d MAE %.3f  (%.1f s)\n", f + 1, o->cv_folds, mae, elapsed());
        });
        sfm_cv = cv.mae;
        fold_mae = cv.fold_mae;
        if (!o->predictions.empty()) pl::write_predictions_csv(o->predictions, cv.examples, cv.predictions);
        sfm_json["cv_seconds"] = elapsed() - cv_t0;
      }
    }
    rec.test_mae = pl::mean_absolute_error(pb::social_force_scores(rec.params, test.x), test.y);
    rec.cv_mae = sfm_cv;
    if (!o->out.empty()) {
      pb::save_sfm_file(rec, o->out);
      std::fprintf(stderr, "sfm: wrote %s\n", o->out.c_str());
    }

    const proxemics::ModelData model = proxemics::load_model_file(o->model);
    pb::ModelFigures net = pb::network_figures(model, ds);
    if (o->network_cv) {
      const int folds = o->cv_folds > 0 ? o->cv_folds : 10;
      pl::TrainConfig c = pb::default_recipe();  // seed 1: the folds the baseline uses
      c.sg_window = model.sg_window;
      c.sg_order = model.sg_order;
      c.score_mode = model.score_mode;
      net.cv_mae = pl::cross_validate(ds, c, folds, 1, [&](int f, double mae) {
                     std::fprintf(stderr, "network cv: fold %d/%d MAE %.3f  (%.1f s)\n", f + 1, folds, mae, elapsed());
                   }).mae;
    }

    std::printf("social force model parameters (%s):\n", o->load.empty() ? "fitted" : "loaded");
    for (std::size_t i = 0; i < pb::kSfmParams.size(); ++i) {
      std::printf("  %-17s %10.4f %s\n", pb::kSfmParams[i].name, rec.params.values[i], pb::kSfmParams[i].unit);
    }
    const std::string cv_head = o->cv_folds > 0 ? "grouped " + std::to_string(o->cv_folds) + "-fold CV MAE"
                                                : std::string("grouped CV MAE");
    std::printf("\n| model | train MAE (%d) | test MAE (%d) | %s (%d) |\n| --- | --- | --- | --- |\n",
                data.train.size(), test.size(), cv_head.c_str(),
                ds.counts.train_single + ds.counts.dev_single + ds.counts.test_single);
    std::printf("| social force model (pagmo::sga) | %.2f | %.2f | %s |\n", rec.train_mae, rec.test_mae,
                cell(sfm_cv, "not run").c_str());
    std::printf("| network (%s) | %.2f | %.2f | %s |\n", o->model.c_str(), net.train_mae, net.test_mae,
                cell(net.cv_mae, "not run").c_str());
    std::printf("study: social force model %.2f, network %.2f, network + smoothing %.2f\n", kStudySfmMae,
                kStudyNetworkMae, kStudyNetworkSmoothedMae);
    std::printf("%.1f s\n", elapsed());

    if (!o->json.empty()) {
      nlohmann::json params = nlohmann::json::object();
      for (std::size_t i = 0; i < pb::kSfmParams.size(); ++i) params[pb::kSfmParams[i].name] = rec.params.values[i];
      sfm_json["parameters"] = params;
      sfm_json["seed"] = rec.seed;
      sfm_json["generations"] = rec.generations;
      sfm_json["population"] = rec.population;
      sfm_json["train_mae"] = rec.train_mae;
      sfm_json["test_mae"] = rec.test_mae;
      sfm_json["cv_mae"] = maybe(sfm_cv);
      sfm_json["cv_fold_mae"] = fold_mae;
      const nlohmann::json j{
          {"items", {{"train", data.train.size()}, {"test", test.size()},
                     {"cv", ds.counts.train_single + ds.counts.dev_single + ds.counts.test_single}}},
          {"cv_folds", o->cv_folds},
          {"sfm", sfm_json},
          {"network", {{"model", o->model}, {"train_mae", net.train_mae}, {"test_mae", net.test_mae},
                       {"cv_mae", maybe(net.cv_mae)}}},
          {"study", {{"sfm_mae", kStudySfmMae}, {"network_mae", kStudyNetworkMae},
                     {"network_smoothed_mae", kStudyNetworkSmoothedMae}}},
          {"seconds", elapsed()}};
      std::ofstream f(o->json);
      if (!f) throw std::runtime_error("cannot write " + o->json);
      f << j.dump(1) << '\n';
    }
  });
});

}  // namespace
}  // namespace proxbase::app

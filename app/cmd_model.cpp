// proxbase train | search | eval | model export | model inspect: the offline model side.
// Only argument wiring here; the logic lives in learning/train.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <memory>
#include <numeric>
#include <optional>
#include <sstream>

#include <nlohmann/json.hpp>

#include "command_registry.hpp"
#include "proxbase/baseline/fit.hpp"
#include "proxbase/learn/evaluate.hpp"
#include "proxbase/learn/socnav1.hpp"
#include "proxbase/learn/trainer.hpp"
#include "proxbase/proxemics/model_file.hpp"

namespace proxbase::app {
namespace {

namespace pl = learn;
namespace pp = proxemics;

struct HyperFlags {
  pl::TrainConfig config = proxbase::baseline::default_recipe();  // the default model's recipe
  std::string hidden = "64,64,64";
  std::string optimizer = config.optimizer == pl::OptimizerKind::kSgd ? "sgd" : "adamw";
  std::string reduction = config.reduction == pl::Reduction::kMean ? "mean" : "sum";
  std::string sord = config.sord_metric == pl::SordMetric::kSquared ? "squared" : "absolute";
  std::string score = proxemics::score_mode_name(config.score_mode);
  std::string features;  // comma-separated kFeatureNames; empty = all
};

void add_hyper_flags(CLI::App* cmd, HyperFlags& h) {
  auto& c = h.config;
  cmd->add_option("--hidden", h.hidden, "hidden layer widths, comma separated")->capture_default_str();
  cmd->add_option("--optimizer", h.optimizer, "adamw | sgd")->capture_default_str();
  cmd->add_option("--lr", c.learning_rate, "learning rate")->capture_default_str();
  cmd->add_option("--momentum", c.momentum, "SGD momentum")->capture_default_str();
  cmd->add_option("--weight-decay", c.weight_decay, "weight decay")->capture_default_str();
  cmd->add_option("--reduction", h.reduction, "KL over a batch: mean | sum")->capture_default_str();
  cmd->add_option("--batch", c.batch_size, "batch size")->capture_default_str();
  cmd->add_option("--epochs", c.max_epochs, "epochs (patience 0), else the most epochs")->capture_default_str();
  cmd->add_option("--patience", c.patience,
                  "0: train exactly --epochs; > 0: stop early on a group-disjoint tenth of the training scenes")
      ->capture_default_str();
  cmd->add_option("--input-noise", c.input_noise, "Gaussian input noise, standardised units")->capture_default_str();
  cmd->add_option("--average-from", c.average_from_epoch,
                  "from this epoch on, the model is the mean of the weights after each epoch (0 = off)")
      ->capture_default_str();
  cmd->add_option("--teachers", c.teachers,
                  "distil: train this many networks first and learn towards their mean distribution")
      ->capture_default_str();
  cmd->add_option("--teacher-weight", c.teacher_weight,
                  "distil: weight of the teachers' mean distribution against the SORD targets")
      ->capture_default_str();
  cmd->add_option("--sfm-prior", c.prior_weight,
                  "weight of the social-force baseline's scores (fitted by GA on the same training items) "
                  "against the labels in the targets (0 = off)")
      ->capture_default_str();
  cmd->add_option("--sfm-prior-from", c.prior_from_epoch, "the prior's targets from this epoch on (0 = all)")
      ->capture_default_str();
  cmd->add_flag("--sfm-prior-head-only", c.prior_head_only,
                "from --sfm-prior-from on only the last hidden and output layers learn");
  cmd->add_option("--sord", h.sord, "SORD distance: squared | absolute")->capture_default_str();
  cmd->add_option("--sord-scale", c.sord_scale, "SORD scale")->capture_default_str();
  cmd->add_option("--sg-window", c.sg_window, "Savitzky-Golay window (odd, 1 = none)")->capture_default_str();
  cmd->add_option("--sg-order", c.sg_order, "Savitzky-Golay order")->capture_default_str();
  cmd->add_option("--score", h.score, "expectation | argmax")->capture_default_str();
  cmd->add_option("--seed", c.seed, "random seed")->capture_default_str();
  cmd->add_option("--features", h.features,
                  "features the network reads, comma separated (hr_dist,hr_sin,...; default: all 14)");
}

pl::TrainConfig resolve(const HyperFlags& h, bool study) {
  pl::TrainConfig c = study ? pl::TrainConfig::study() : h.config;
  if (study) return c;
  c.hidden.clear();
  std::stringstream ss(h.hidden);
  for (std::string tok; std::getline(ss, tok, ',');) c.hidden.push_back(std::stoi(tok));
  if (h.optimizer == "adamw") c.optimizer = pl::OptimizerKind::kAdamW;
  else if (h.optimizer == "sgd") c.optimizer = pl::OptimizerKind::kSgd;
  else throw std::invalid_argument("--optimizer must be adamw or sgd");
  if (h.reduction == "mean") c.reduction = pl::Reduction::kMean;
  else if (h.reduction == "sum") c.reduction = pl::Reduction::kSum;
  else throw std::invalid_argument("--reduction must be mean or sum");
  if (h.sord == "squared") c.sord_metric = pl::SordMetric::kSquared;
  else if (h.sord == "absolute") c.sord_metric = pl::SordMetric::kAbsolute;
  else throw std::invalid_argument("--sord must be squared or absolute");
  if (h.score == "expectation") c.score_mode = pp::ScoreMode::kExpectation;
  else if (h.score == "argmax") c.score_mode = pp::ScoreMode::kArgmax;
  else throw std::invalid_argument("--score must be expectation or argmax");
  c.features.clear();
  {
    std::stringstream fs(h.features);
    for (std::string tok; std::getline(fs, tok, ',');) {
      const auto& names = pp::kFeatureNames;
      const auto it = std::find(names.begin(), names.end(), tok);
      if (it == names.end()) throw std::invalid_argument("--features: unknown feature '" + tok + "'");
      c.features.push_back(static_cast<int>(it - names.begin()));
    }
  }
  if (c.sg_window == 1) c.sg_order = 0;  // no smoothing: the order is meaningless
  if (c.prior_weight > 0.0) c.prior = proxbase::baseline::social_force_prior();
  return c;
}

pl::SocNavDataset load(const std::string& dir) {
  const auto root = pl::resolve_socnav1_dir(dir);
  pl::SocNavDataset ds = pl::load_socnav1(root);
  std::fprintf(stderr, "%s\n", pl::describe(ds.counts).c_str());
  return ds;
}

nlohmann::json model_json(const pp::ModelData& m) {
  nlohmann::json j;
  j["format"] = "proxbase proxemics model";
  j["file_version"] = m.bearing_correction_m.empty() ? 1 : 2;
  if (!m.bearing_correction_m.empty()) {
    j["bearing_correction_m"] = {{"bearings_deg", "k * 5, k = 0..71"}, {"values", m.bearing_correction_m}};
  }
  j["model_version_id"] = m.model_version_id;
  j["feature_order"] = std::vector<std::string>(pp::kFeatureNames.begin(), pp::kFeatureNames.end());
  j["normalisation"] = {{"mean", m.feature_mean}, {"std", m.feature_std},
                        {"formula", "x_normalised = (x - mean) / std"}};
  j["output"] = {{"classes", pp::kScoreClasses}, {"meaning", "softmax over scores 0..100"}};
  j["smoothing"] = {{"method", "savitzky-golay, scipy mode=interp"}, {"window", m.sg_window}, {"order", m.sg_order}};
  j["score_mode"] = proxemics::score_mode_name(m.score_mode);
  j["tau_default"] = m.tau_default;
  nlohmann::json layers = nlohmann::json::array();
  for (const auto& l : m.layers) {
    layers.push_back({{"in", l.in}, {"out", l.out},
                      {"activation", l.activation == pp::Activation::kRelu ? "relu" : "identity"},
                      {"weight_layout", "out x in, row-major"}, {"weight", l.weight}, {"bias", l.bias}});
  }
  j["layers"] = layers;
  return j;
}

const CommandRegistrar train_cmd([](CLI::App& root) {
  auto* cmd = root.add_subcommand("train", "train the proxemics network on SocNav1's training items (dev and test unused)");
  struct Opts {
    std::string data, out = "models/default.pxbm", json;
    bool study = false;
    std::uint32_t version_id = 1;
    HyperFlags h;
  };
  auto o = std::make_shared<Opts>();
  cmd->add_option("--data", o->data, "SocNav1 directory (default: $SOCNAV1_DIR, then the build default)");
  cmd->add_option("--out", o->out, "model file to write")->capture_default_str();
  cmd->add_option("--json", o->json, "also write the JSON export here");
  cmd->add_option("--model-version", o->version_id, "model_version_id stored in the file")->capture_default_str();
  cmd->add_flag("--study", o->study, "use the study's recipe (SGD 0.6, lr 0.5e-3, wd 1e-1, sum, SG 61/1)");
  add_hyper_flags(cmd, o->h);
  cmd->callback([o] {
    const pl::TrainConfig c = resolve(o->h, o->study);
    const pl::SocNavDataset ds = load(o->data);
    const pl::TuningData data = pl::tuning_data(ds);  // training items only
    std::fprintf(stderr, "training: %s\n", c.describe().c_str());
    pl::TrainResult r = pl::train_on_training_items(data, c);
    r.model.model_version_id = o->version_id;
    pp::save_model_file(r.model, o->out);
    if (!o->json.empty()) std::ofstream(o->json) << model_json(r.model).dump(1) << '\n';
    std::printf("wrote %s: kept epoch %d of %d, %.1f s\n", o->out.c_str(), r.best_epoch, r.epochs_run, r.seconds);
  });
});

const CommandRegistrar search_cmd([](CLI::App& root) {
  auto* cmd = root.add_subcommand(
      "search", "random hyper-parameter search, each trial scored by grouped k-fold CV over the training items");
  struct Opts {
    std::string data;
    int trials = 20;
    std::uint64_t seed = 1;
    std::string hidden;
    pl::SearchSpace space;
  };
  auto o = std::make_shared<Opts>();
  o->space.base = proxbase::baseline::default_recipe();
  cmd->add_option("--data", o->data, "SocNav1 directory");
  cmd->add_option("--trials", o->trials, "number of trials (trial 0: the default's hyper-parameters)")
      ->capture_default_str();
  cmd->add_option("--seed", o->seed, "search seed")->capture_default_str();
  cmd->add_option("--hidden", o->hidden, "fix the hidden widths (e.g. 64,64,64 for the RT engine)");
  cmd->add_option("--folds", o->space.folds, "grouped CV folds over the training scenes per trial")
      ->capture_default_str();
  cmd->add_option("--epochs", o->space.max_epochs, "epochs per fold; the stopping epoch is chosen below it")
      ->capture_default_str();
  cmd->add_option("--checkpoint", o->space.checkpoint_every, "stopping-epoch candidates every N epochs")
      ->capture_default_str();
  cmd->callback([o] {
    std::stringstream ss(o->hidden);
    for (std::string tok; std::getline(ss, tok, ',');) o->space.fixed_hidden.push_back(std::stoi(tok));
    const pl::SocNavDataset ds = load(o->data);
    const pl::TuningData data = pl::tuning_data(ds);  // training items only: dev and test are not passed on
    const auto t0 = std::chrono::steady_clock::now();
    const auto trials = pl::random_search(
        data, o->trials, o->seed, o->space,
        [&](const pl::SearchTrial& t, int i) {
          const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
          std::printf("trial %3d cv MAE %6.3f %5.0f s (%4.0f s total)  %s\n", i, t.cv_mae, t.seconds, s,
                      pl::to_command_line(t.config).c_str());
          std::fflush(stdout);
        },
        [&](int trial, int fold, double s) {
          std::fprintf(stderr, "trial %d: fold %d/%d done (%.0f s)\n", trial, fold + 1, o->space.folds, s);
        });
    std::printf("\nbest (grouped %d-fold CV MAE over the training scenes %.3f):\n  proxbase train %s\n",
                o->space.folds, trials.front().cv_mae, pl::to_command_line(trials.front().config).c_str());
  });
});

// One recipe (the hyper-parameter flags) scored like a search trial: for trying a regularisation
// idea on the default without a random search around it.
const CommandRegistrar select_cmd([](CLI::App& root) {
  auto* cmd = root.add_subcommand(
      "select", "choose the stopping epoch, smoothing and score head of a recipe by grouped k-fold CV over the training items");
  struct Opts {
    std::string data;
    pl::SearchSpace space;
    HyperFlags h;
  };
  auto o = std::make_shared<Opts>();
  cmd->add_option("--data", o->data, "SocNav1 directory");
  cmd->add_option("--folds", o->space.folds, "grouped CV folds over the training scenes")->capture_default_str();
  cmd->add_option("--horizon", o->space.max_epochs, "epochs per fold; the stopping epoch is chosen below it")
      ->capture_default_str();
  cmd->add_option("--checkpoint", o->space.checkpoint_every, "stopping-epoch candidates every N epochs")
      ->capture_default_str();
  add_hyper_flags(cmd, o->h);
  cmd->callback([o] {
    pl::TrainConfig c = resolve(o->h, false);
    c.max_epochs = o->space.max_epochs;
    c.patience = 0;
    const pl::SocNavDataset ds = load(o->data);
    const pl::TuningData data = pl::tuning_data(ds);  // training items only
    const auto t0 = std::chrono::steady_clock::now();
    const pl::OutOfFold oof = pl::out_of_fold(data, c, o->space.folds, o->space.checkpoint_every, o->space.fold_seed,
                                              [&](int f, double s) {
                                                std::fprintf(stderr, "fold %d/%d done (%.0f s)\n", f + 1,
                                                             o->space.folds, s);
                                              });
    const pl::Selection s = pl::select_on_out_of_fold(oof);
    c.max_epochs = s.epochs;
    c.sg_window = s.smoothing.sg_window;
    c.sg_order = s.smoothing.sg_order;
    c.score_mode = s.smoothing.score_mode;
    std::printf("grouped %d-fold CV MAE over the training scenes %.3f (%.0f s)\n  proxbase train %s\n",
                o->space.folds, s.smoothing.mae,
                std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(),
                pl::to_command_line(c).c_str());
    std::fflush(stdout);
  });
});

const CommandRegistrar eval_cmd([](CLI::App& root) {
  auto* cmd = root.add_subcommand("eval", "mean absolute error of a model on dev, test or grouped 10-fold CV");
  struct Opts {
    std::string data, split = "test", predictions;
    std::vector<std::string> models;
    bool json = false, study = false, with_cv = false;
    int ensemble = 1;
    HyperFlags h;
  };
  auto o = std::make_shared<Opts>();
  cmd->add_option("--model", o->models, "model file(s); several = ensemble (distributions averaged)");
  cmd->add_option("--split", o->split, "test | dev | cv10")->capture_default_str()->check(
      CLI::IsMember({"test", "dev", "cv10"}));
  cmd->add_option("--predictions", o->predictions, "write identifier,score,prediction CSV");
  cmd->add_option("--data", o->data, "SocNav1 directory");
  cmd->add_flag("--json", o->json, "print the result as JSON");
  cmd->add_option("--ensemble", o->ensemble, "cv10: networks per fold")->capture_default_str();
  cmd->add_flag("--study", o->study, "cv10: the study's recipe");
  cmd->add_flag("--cv10", o->with_cv, "test|dev: also report the recipe's grouped 10-fold CV MAE (retrains, ~3 min)");
  add_hyper_flags(cmd, o->h);
  cmd->footer("cv10 retrains from the hyper-parameter flags (the defaults reproduce the default model); "
              "with --model, the model's smoothing and score mode are used.");
  cmd->callback([o] {
    const pl::SocNavDataset ds = load(o->data);
    std::vector<pp::ModelData> models;
    for (const auto& m : o->models) models.push_back(pp::load_model_file(m));
    nlohmann::json out{{"split", o->split}, {"models", o->models}};
    pl::Examples ex;
    Eigen::VectorXd pred;
    // The recipe's grouped 10-fold CV over all 743 single-person items: a figure, never a choice.
    auto run_cv10 = [&]() {
      pl::TrainConfig c = resolve(o->h, o->study);
      if (!models.empty()) {
        c.sg_window = models.front().sg_window;
        c.sg_order = models.front().sg_order;
        c.score_mode = models.front().score_mode;
      }
      const auto t0 = std::chrono::steady_clock::now();
      pl::CvResult r = pl::cross_validate(ds, c, 10, o->ensemble, [&](int fold, double mae) {
        const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        std::fprintf(stderr, "cv10: fold %d MAE %.3f (%.0f s so far)\n", fold, mae, s);
      });
      out["fold_mae"] = r.fold_mae;
      out["config"] = c.describe();
      out["ensemble"] = o->ensemble;
      return r;
    };
    std::optional<double> cv10_mae;
    if (o->split == "cv10") {
      const pl::CvResult r = run_cv10();
      ex = r.examples;
      pred = r.predictions;
    } else {
      if (models.empty()) throw std::invalid_argument("--model is required for --split dev|test");
      ex = pl::make_examples(o->split == "dev" ? ds.dev : ds.test);
      const auto& m0 = models.front();
      pred = pl::ensemble_scores(models, ex.x, m0.sg_window, m0.sg_order, m0.score_mode);
      Eigen::VectorXd raw = pl::ensemble_scores(models, ex.x, 1, 0, pp::ScoreMode::kExpectation);
      out["mae_unsmoothed_expectation"] = pl::mean_absolute_error(raw, ex.y);
      out["smoothing"] = {{"window", m0.sg_window}, {"order", m0.sg_order},
                          {"score_mode", proxemics::score_mode_name(m0.score_mode)}};
      if (o->with_cv) {
        cv10_mae = run_cv10().mae;
        out["cv10_mae"] = *cv10_mae;
      }
    }
    const double mae = pl::mean_absolute_error(pred, ex.y);
    const double mean_baseline = (ex.y.array() -
                                  pl::make_examples(ds.train).y.mean()).abs().mean();
    out["n"] = ex.size();
    out["mae"] = mae;
    // The items whose scene no training item shares (dev/test; cv10 folds are grouped by scene).
    std::optional<double> unseen_mae;
    std::size_t unseen_n = 0;
    if (o->split != "cv10") {
      const auto unseen = pl::unseen_scene_columns(ex, ds);
      unseen_n = unseen.size();
      if (!unseen.empty()) {
        Eigen::VectorXd p(static_cast<Eigen::Index>(unseen.size())), y(static_cast<Eigen::Index>(unseen.size()));
        for (std::size_t k = 0; k < unseen.size(); ++k) {
          p(static_cast<Eigen::Index>(k)) = pred(unseen[k]);
          y(static_cast<Eigen::Index>(k)) = ex.y(unseen[k]);
        }
        unseen_mae = pl::mean_absolute_error(p, y);
      }
      out["unseen_scene_n"] = unseen_n;
      out["unseen_scene_mae"] = unseen_mae ? nlohmann::json(*unseen_mae) : nlohmann::json();
    }
    out["mae_predicting_training_mean"] = mean_baseline;
    if (!o->predictions.empty()) pl::write_predictions_csv(o->predictions, ex, pred);
    if (o->json) {
      std::printf("%s\n", out.dump().c_str());
    } else {
      std::printf("%s: n = %d, MAE = %.3f (predicting the training mean: %.3f)\n", o->split.c_str(),
                  ex.size(), mae, mean_baseline);
      if (unseen_mae) {
        std::printf("%s: %zu items whose scene no training item shares: MAE = %.3f\n",
                    o->split.c_str(), unseen_n, *unseen_mae);
      }
      if (cv10_mae) std::printf("grouped 10-fold CV of the recipe over all 743 items: MAE = %.3f\n", *cv10_mae);
    }
  });
});

const CommandRegistrar model_cmd([](CLI::App& root) {
  auto* cmd = root.add_subcommand("model", "inspect or export a model file");
  cmd->require_subcommand(1);
  auto* exp = cmd->add_subcommand("export", "write the model as JSON (feature order, normalisation, layers)");
  auto* ins = cmd->add_subcommand("inspect", "print a model file's header and shapes");
  struct Opts {
    std::string model, json;
  };
  auto o = std::make_shared<Opts>();
  exp->add_option("--model", o->model, "model file")->required();
  exp->add_option("--json", o->json, "output JSON file ('-' = stdout)")->required();
  ins->add_option("--model", o->model, "model file")->required();
  exp->callback([o] {
    const auto j = model_json(pp::load_model_file(o->model)).dump(1);
    if (o->json == "-") {
      std::printf("%s\n", j.c_str());
    } else {
      std::ofstream f(o->json);
      if (!f) throw std::runtime_error("cannot write " + o->json);
      f << j << '\n';
    }
  });
  ins->callback([o] {
    const pp::ModelData m = pp::load_model_file(o->model);
    std::printf("%s: proxbase model file v%u, model_version_id %u, CRC ok\n", o->model.c_str(),
                m.bearing_correction_m.empty() ? 1u : 2u, m.model_version_id);
    if (!m.bearing_correction_m.empty()) {
      float lo = m.bearing_correction_m.front(), hi = lo;
      for (float v : m.bearing_correction_m) lo = std::min(lo, v), hi = std::max(hi, v);
      std::printf("  bearing correction: %d knots, %+.3f..%+.3f m\n", pp::kBearingCorrectionKnots,
                  static_cast<double>(lo), static_cast<double>(hi));
    }
    std::printf("  smoothing: Savitzky-Golay window %d order %d; score: %s; tau default %.1f\n", m.sg_window,
                m.sg_order, proxemics::score_mode_name(m.score_mode),
                static_cast<double>(m.tau_default));
    std::size_t params = 0;
    for (std::size_t i = 0; i < m.layers.size(); ++i) {
      const auto& l = m.layers[i];
      params += l.weight.size() + l.bias.size();
      std::printf("  layer %zu: %d -> %d %s\n", i, l.in, l.out, l.activation == pp::Activation::kRelu ? "relu" : "identity");
    }
    std::printf("  %zu parameters\n  features (mean / std):\n", params);
    for (int k = 0; k < pp::kFeatureCount; ++k) {
      std::printf("    %-8s %10.4f %10.4f\n", pp::kFeatureNames[k], static_cast<double>(m.feature_mean[k]),
                  static_cast<double>(m.feature_std[k]));
    }
  });
});

}  // namespace
}  // namespace proxbase::app

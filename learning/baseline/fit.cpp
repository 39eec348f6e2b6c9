#include "proxbase/baseline/fit.hpp"

#include <chrono>
#include <cmath>
#include <stdexcept>

#include <pagmo/algorithm.hpp>
#include <pagmo/algorithms/sga.hpp>
#include <pagmo/population.hpp>
#include <pagmo/problem.hpp>

#include "proxbase/learn/evaluate.hpp"

namespace proxbase::baseline {
namespace {

SocialForceParams params_of(const std::vector<double>& x) {
  SocialForceParams p;
  for (std::size_t i = 0; i < p.values.size() && i < x.size(); ++i) p.values[i] = x[i];
  return p;
}

std::vector<double> vector_of(const SocialForceParams& p) { return {p.values.begin(), p.values.end()}; }

}  // namespace

SfmMaeProblem::SfmMaeProblem(const learn::Examples& items) {
  auto it = std::make_shared<Items>();
  it->geometry.reserve(static_cast<std::size_t>(items.size()));
  for (Eigen::Index i = 0; i < items.x.cols(); ++i) {
    it->geometry.push_back(sfm_geometry(items.x.col(i)));
    it->score.push_back(items.y(i));
  }
  items_ = std::move(it);
}

int SfmMaeProblem::size() const { return items_ ? static_cast<int>(items_->score.size()) : 0; }

double SfmMaeProblem::mae(const SocialForceParams& p) const {
  if (size() == 0) return 0.0;
  double sum = 0.0;
  for (std::size_t i = 0; i < items_->score.size(); ++i) {
    sum += std::abs(social_force_score(p, items_->geometry[i]) - items_->score[i]);
  }
  return sum / static_cast<double>(items_->score.size());
}

std::vector<double> SfmMaeProblem::fitness(const std::vector<double>& x) const {
  if (x.size() != static_cast<std::size_t>(kSfmParamCount)) {
    throw std::invalid_argument("SfmMaeProblem: expected " + std::to_string(kSfmParamCount) + " parameters");
  }
  return {mae(params_of(x))};
}

std::pair<std::vector<double>, std::vector<double>> SfmMaeProblem::get_bounds() const {
  std::vector<double> lo, hi;
  for (const auto& s : kSfmParams) {
    lo.push_back(s.lower);
    hi.push_back(s.upper);
  }
  return {lo, hi};
}

FitResult fit_social_force(const learn::Examples& train, const GaConfig& config, const FitProgress& progress) {
  if (train.size() == 0) throw std::invalid_argument("fit_social_force: no training items");
  if (config.population < 4 || config.population % 2 != 0) {
    throw std::invalid_argument("fit_social_force: the population must be even and at least 4 (SBX pairs)");
  }
  if (config.generations == 0) throw std::invalid_argument("fit_social_force: no generations");
  const auto t0 = std::chrono::steady_clock::now();
  const SfmMaeProblem udp(train);
  pagmo::problem prob{udp};
  // The starting parameters are one individual of the first population: with sga's elitist
  // reinsertion (best of parents and offspring) the fit can then never end worse than them.
  pagmo::population pop{prob, config.population - 1, config.seed};
  pop.push_back(vector_of(SocialForceParams::starting()));
  // A genetic algorithm because the study's (and Ferrer et al.'s) was one; pagmo::sga set up as
  // pymoo's GA is by default (binary tournament, SBX crossover p = 0.9 with eta 15, polynomial
  // mutation eta 20 at rate 1/n per gene), so the operators are the study's and only the library
  // differs. pagmo::de would likely converge faster on six bounded reals, but it would be a
  // different baseline from the one whose figure (28.64) we compare with. One generation per
  // evolve() call: sga's engine is a member seeded once, so N calls of one generation are the
  // same run as one call of N, and the progress callback sees every generation.
  const pagmo::algorithm algo{pagmo::sga(1u, 0.9, 15.0, 1.0 / kSfmParamCount, 20.0, 2u, "sbx", "polynomial",
                                         "tournament", config.seed)};
  if (progress) progress(0, pop.champion_f()[0]);
  for (unsigned g = 1; g <= config.generations; ++g) {
    pop = algo.evolve(pop);
    if (progress) progress(g, pop.champion_f()[0]);
  }
  FitResult r;
  r.params = params_of(pop.champion_x());
  r.train_mae = udp.mae(r.params);
  r.starting_mae = udp.mae(SocialForceParams::starting());
  r.fitness_evaluations = pop.get_problem().get_fevals();
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

std::function<Eigen::VectorXd(const learn::Examples&)> social_force_prior(const GaConfig& config) {
  return [config](const learn::Examples& train) {
    return social_force_scores(fit_social_force(train, config).params, train.x);
  };
}

learn::TrainConfig default_recipe() {
  learn::TrainConfig c;
  c.prior = social_force_prior();
  c.prior_weight = kDefaultPriorWeight;
  c.prior_from_epoch = kDefaultPriorFromEpoch;
  c.prior_head_only = true;
  c.max_epochs = kDefaultPriorFromEpoch + kDefaultPriorEpochs;
  c.sg_window = 5;
  c.sg_order = 1;
  c.score_mode = proxemics::ScoreMode::kArgmax;
  return c;
}

SfmCvResult cross_validate_social_force(const learn::SocNavDataset& ds, const GaConfig& config, int folds,
                                        const std::function<void(int, double)>& on_fold) {
  if (folds < 2) throw std::invalid_argument("cross_validate_social_force: at least 2 folds");
  // The population and the mirroring are learn::cross_validate's, so both models are scored on
  // the same 743 items in the same folds.
  std::vector<learn::SocNavItem> all;
  for (const auto& it : ds.train) {
    if (!it.mirrored) all.push_back(it);
  }
  all.insert(all.end(), ds.dev.begin(), ds.dev.end());
  all.insert(all.end(), ds.test.begin(), ds.test.end());
  std::vector<learn::SocNavItem> mirrors;
  for (const auto& it : all) mirrors.push_back(learn::mirror(it));
  SfmCvResult r;
  r.examples = learn::make_examples(all);
  const learn::Examples mirrored = learn::make_examples(mirrors);
  r.predictions = Eigen::VectorXd::Zero(r.examples.size());
  const auto fold_of = learn::group_folds(r.examples.identifiers, folds, kCvFoldSeed);
  for (int f = 0; f < folds; ++f) {
    std::vector<int> train_idx, test_idx;
    for (int i = 0; i < r.examples.size(); ++i) {
      (fold_of.at(r.examples.identifiers[static_cast<std::size_t>(i)]) == f ? test_idx : train_idx).push_back(i);
    }
    const learn::Examples train = learn::concat(learn::select(r.examples, train_idx), learn::select(mirrored, train_idx));
    const learn::Examples test = learn::select(r.examples, test_idx);
    GaConfig c = config;
    c.seed = config.seed + static_cast<std::uint32_t>(f) + 1u;
    const FitResult fit = fit_social_force(train, c);
    const Eigen::VectorXd pred = social_force_scores(fit.params, test.x);
    for (std::size_t i = 0; i < test_idx.size(); ++i) r.predictions(test_idx[i]) = pred(static_cast<Eigen::Index>(i));
    r.fold_mae.push_back(learn::mean_absolute_error(pred, test.y));
    if (on_fold) on_fold(f, r.fold_mae.back());
  }
  r.mae = learn::mean_absolute_error(r.predictions, r.examples.y);
  return r;
}

ModelFigures network_figures(const proxemics::ModelData& model, const learn::SocNavDataset& ds) {
  const learn::TuningData data = learn::tuning_data(ds);
  const learn::Examples test = learn::make_examples(ds.test);
  ModelFigures m;
  m.train_mae = learn::mean_absolute_error(learn::model_scores(model, data.train.x), data.train.y);
  m.test_mae = learn::mean_absolute_error(learn::model_scores(model, test.x), test.y);
  return m;
}

}  // namespace proxbase::baseline

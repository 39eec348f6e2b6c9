// Test helpers: a small proxemics model built in the test (random frozen hidden layers whose
// output layer is fitted to a "general population" that stops at 0.6 m everywhere), until the
// trained default model is in the repo.
#pragma once

#include <cmath>
#include <random>
#include <vector>

#include "proxbase/personalize/fine_tune.hpp"
#include "proxbase/personalize/labels.hpp"
#include "proxbase/personalize/scenario.hpp"
#include "proxbase/proxemics/model_file.hpp"

namespace proxbase::personalize::testing {

inline proxemics::Scene test_room() {
  return rectangular_room_scene(-3.0, -3.0, 3.0, 3.0, {0.2, 0.4}, 0.3);
}

inline std::vector<LabelledExample> person_examples(double (*preferred)(double), int trials,
                                                    std::uint64_t seed, std::int64_t first_id) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> bearing(-M_PI / 2, M_PI / 2);
  std::vector<LabelledExample> out;
  for (int i = 0; i < trials; ++i) {
    const double b = bearing(rng);
    auto e = labels_from_stop(test_room(), b, preferred(b), {}, first_id + i);
    out.insert(out.end(), e.begin(), e.end());
  }
  return out;
}

inline double general_person(double) { return 0.6; }
inline double planted_person(double) { return 1.2; }

// `layers` hidden ReLU layers of `hidden` units; the output layer fitted to general_person.
inline proxemics::ModelData random_hidden_model(int hidden, std::uint64_t seed, int layers = 2) {
  std::mt19937_64 rng(seed);
  proxemics::ModelData m;
  m.model_version_id = 1;
  m.sg_window = 1;
  m.sg_order = 0;
  const auto sample = person_examples(&general_person, 40, seed + 1, 0);
  for (int f = 0; f < proxemics::kFeatureCount; ++f) {
    double s = 0, s2 = 0;
    for (const auto& e : sample) {
      s += e.features[f];
      s2 += e.features[f] * e.features[f];
    }
    const double mean = s / static_cast<double>(sample.size());
    const double var = s2 / static_cast<double>(sample.size()) - mean * mean;
    m.feature_mean[f] = static_cast<float>(mean);
    m.feature_std[f] = static_cast<float>(std::sqrt(std::max(var, 1e-6)));
  }
  int in = proxemics::kFeatureCount;
  std::vector<int> widths(static_cast<std::size_t>(layers), hidden);
  widths.push_back(proxemics::kScoreClasses);
  for (int out : widths) {
    proxemics::LayerData l;
    l.in = in;
    l.out = out;
    l.activation = out == proxemics::kScoreClasses ? proxemics::Activation::kIdentity
                                                   : proxemics::Activation::kRelu;
    std::normal_distribution<float> w(0.0f, std::sqrt(2.0f / static_cast<float>(in)));
    for (int i = 0; i < in * out; ++i) l.weight.push_back(out == proxemics::kScoreClasses ? 0.0f : w(rng));
    for (int i = 0; i < out; ++i) l.bias.push_back(out == proxemics::kScoreClasses ? 0.0f : 0.1f);
    m.layers.push_back(l);
    in = out;
  }
  // Fit the output layer to the general population with a generous schedule.
  FineTuneOptions fit;
  fit.epochs = 300;
  fit.learning_rate = 2e-3;
  fit.momentum = 0.9;
  fit.keep_best_on_validation = false;
  fit.trained_layers = 2;  // the last hidden layer and the output layer, as these helpers always did
  fit.new_model_version_id = 1;
  return fine_tune_model(m, sample, {}, fit).model;
}

// The deployed shape (14-64-64-64-101): the RT engine, and with it the comfort-distance
// evaluation (ComfortPredictor), runs only this one.
inline proxemics::ModelData default_shape_model(std::uint64_t seed) {
  return random_hidden_model(64, seed, 3);
}

}  // namespace proxbase::personalize::testing

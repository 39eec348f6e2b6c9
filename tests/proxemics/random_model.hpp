// Test/benchmark helper: a randomly initialised ModelData of a given shape (He-style scale so
// the activations stay O(1) and the softmax is neither flat nor one-hot), and a plain
// double-precision reference forward pass written straight from the ModelData definition.
#pragma once

#include <cmath>
#include <random>
#include <vector>

#include "proxbase/proxemics/model_file.hpp"
#include "proxbase/proxemics/savitzky_golay.hpp"

namespace proxbase::proxemics::testing {

inline FeatureVector random_features(std::mt19937& rng) {
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  FeatureVector x{};
  x[0] = 0.25f + 2.5f * std::abs(u(rng));
  const float b = 3.14159f * u(rng), o = 3.14159f * u(rng);
  x[1] = std::sin(b); x[2] = std::cos(b); x[3] = std::sin(o); x[4] = std::cos(o);
  for (int f = 5; f < 13; ++f) x[f] = 0.2f + 3.0f * std::abs(u(rng));
  x[13] = 10.0f + 30.0f * std::abs(u(rng));
  return x;
}

inline ModelData random_model(std::vector<int> dims, unsigned seed, int sg_window = 1,
                              int sg_order = 0, ScoreMode mode = ScoreMode::kExpectation) {
  std::mt19937 rng(seed);
  ModelData m;
  m.model_version_id = seed;
  m.sg_window = sg_window;
  m.sg_order = sg_order;
  m.score_mode = mode;
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  // Standardisation statistics of the kind of features random_features() draws.
  std::array<double, kFeatureCount> s1{}, s2{};
  for (int i = 0; i < 500; ++i) {
    const FeatureVector x = random_features(rng);
    for (int f = 0; f < kFeatureCount; ++f) { s1[f] += x[f]; s2[f] += double(x[f]) * x[f]; }
  }
  for (int f = 0; f < kFeatureCount; ++f) {
    const double mean = s1[f] / 500, var = s2[f] / 500 - mean * mean;
    m.feature_mean[static_cast<std::size_t>(f)] = static_cast<float>(mean);
    m.feature_std[static_cast<std::size_t>(f)] = static_cast<float>(std::sqrt(std::max(var, 1e-6)));
  }
  for (std::size_t l = 0; l + 1 < dims.size(); ++l) {
    LayerData layer;
    layer.in = dims[l];
    layer.out = dims[l + 1];
    layer.activation = l + 2 < dims.size() ? Activation::kRelu : Activation::kIdentity;
    const float scale = std::sqrt(6.0f / static_cast<float>(layer.in));
    for (int i = 0; i < layer.in * layer.out; ++i) layer.weight.push_back(scale * u(rng));
    for (int i = 0; i < layer.out; ++i) layer.bias.push_back(0.1f * u(rng));
    m.layers.push_back(std::move(layer));
  }
  return m;
}

// Smoothed distribution and score, all in double, straight from the definitions.
inline double reference_predict(const ModelData& m, const FeatureVector& x,
                                std::vector<double>* distribution = nullptr) {
  std::vector<double> a(kFeatureCount);
  for (int f = 0; f < kFeatureCount; ++f) {
    a[f] = (static_cast<double>(x[f]) - m.feature_mean[f]) / m.feature_std[f];
  }
  for (const LayerData& layer : m.layers) {
    std::vector<double> y(static_cast<std::size_t>(layer.out));
    for (int o = 0; o < layer.out; ++o) {
      double s = layer.bias[static_cast<std::size_t>(o)];
      for (int i = 0; i < layer.in; ++i) {
        s += static_cast<double>(layer.weight[static_cast<std::size_t>(o * layer.in + i)]) * a[i];
      }
      y[o] = layer.activation == Activation::kRelu ? std::max(0.0, s) : s;
    }
    a = std::move(y);
  }
  const double mx = *std::max_element(a.begin(), a.end());
  double sum = 0.0;
  for (double& v : a) sum += (v = std::exp(v - mx));
  std::array<float, kScoreClasses> p{};
  for (int k = 0; k < kScoreClasses; ++k) p[k] = static_cast<float>(a[k] / sum);
  SavitzkyGolay sg;
  sg.configure(m.sg_window, m.sg_order);
  // Smoothing in double: the filter is linear, apply its rows directly.
  std::vector<double> s(kScoreClasses);
  const int w = m.sg_window, half = (w - 1) / 2, n = kScoreClasses;
  for (int k = 0; k < n; ++k) {
    int pos = half, first = k - half;
    if (w == 1) { s[k] = a[k] / sum; continue; }
    if (k < half) { pos = k; first = 0; }
    else if (k >= n - half) { pos = k - (n - w); first = n - w; }
    double v = 0.0;
    for (int j = 0; j < w; ++j) v += static_cast<double>(sg.coefficient(pos, j)) * (a[first + j] / sum);
    s[k] = v;
  }
  if (distribution) *distribution = s;
  if (m.score_mode == ScoreMode::kArgmax) {
    return static_cast<double>(std::max_element(s.begin(), s.end()) - s.begin());
  }
  double mass = 0.0, moment = 0.0;
  for (int k = 0; k < n; ++k) { mass += s[k]; moment += k * s[k]; }
  return std::clamp(moment / mass, 0.0, 100.0);
}

}  // namespace proxbase::proxemics::testing

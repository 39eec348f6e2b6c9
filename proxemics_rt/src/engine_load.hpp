// Definitions of the engine's non-RT members: load() (checks a ModelData against the shape, folds
// the input standardisation and the SG filter, copies into fixed storage) and the int8
// quantisation (private to proxbase_proxemics_rt; engine_load.cpp instantiates the default).
#pragma once

#include <algorithm>
#include <cmath>
#include <string>

#include "proxbase/proxemics/engine.hpp"

namespace proxbase::proxemics {

template <int... Dims>
bool Engine<Dims...>::load(const ModelData& model, std::string* error) {
  auto fail = [&](const std::string& why) {
    if (error) *error = "engine: " + why;
    return false;
  };
  if (static_cast<int>(model.layers.size()) != kLayerCount) {
    return fail("model has " + std::to_string(model.layers.size()) + " layers, engine expects " +
                std::to_string(kLayerCount));
  }
  for (int l = 0; l < kLayerCount; ++l) {
    const LayerData& layer = model.layers[static_cast<std::size_t>(l)];
    const int in = kDims[static_cast<std::size_t>(l)];
    const int out = kDims[static_cast<std::size_t>(l + 1)];
    const std::string name = "layer " + std::to_string(l);
    if (layer.in != in || layer.out != out) {
      return fail(name + " is " + std::to_string(layer.in) + "->" + std::to_string(layer.out) +
                  ", engine expects " + std::to_string(in) + "->" + std::to_string(out));
    }
    if (layer.weight.size() != static_cast<std::size_t>(in * out) ||
        layer.bias.size() != static_cast<std::size_t>(out)) {
      return fail(name + " weight/bias sizes do not match its shape");
    }
    const Activation want = l + 1 < kLayerCount ? Activation::kRelu : Activation::kIdentity;
    if (layer.activation != want) {
      return fail(name + (l + 1 < kLayerCount ? " must be ReLU" : " (output) must be identity"));
    }
    for (float v : layer.weight) {
      if (!std::isfinite(v)) return fail(name + " has a non-finite weight");
    }
    for (float v : layer.bias) {
      if (!std::isfinite(v)) return fail(name + " has a non-finite bias");
    }
  }
  for (int f = 0; f < kFeatureCount; ++f) {
    const float m = model.feature_mean[static_cast<std::size_t>(f)];
    const float s = model.feature_std[static_cast<std::size_t>(f)];
    if (!std::isfinite(m) || !std::isfinite(s) || !(s > 0.0f)) {
      return fail(std::string("feature ") + kFeatureNames[static_cast<std::size_t>(f)] +
                  " has a non-finite mean or a non-positive std");
    }
  }
  if (model.score_mode != ScoreMode::kExpectation && model.score_mode != ScoreMode::kArgmax) {
    return fail("unknown score mode");
  }
  if (!model.bearing_correction_m.empty()) {
    if (model.bearing_correction_m.size() != static_cast<std::size_t>(kBearingCorrectionKnots)) {
      return fail("bearing correction has " + std::to_string(model.bearing_correction_m.size()) +
                  " values, expected " + std::to_string(kBearingCorrectionKnots));
    }
    for (float v : model.bearing_correction_m) {
      if (!std::isfinite(v) || std::fabs(v) > kMaxBearingCorrectionM) {
        return fail("bearing correction value outside +-1 m or not finite");
      }
    }
  }
  SavitzkyGolay sg;
  std::string sg_error;
  if (!sg.configure(model.sg_window, model.sg_order, &sg_error)) return fail(sg_error);

  params_.fill(0.0f);
  for (int l = 0; l < kLayerCount; ++l) {
    const LayerData& layer = model.layers[static_cast<std::size_t>(l)];
    const int in = layer.in;
    const int out = layer.out;
    const int out_p = padded(l + 1);
    float* wt = params_.data() + weight_offset(l);
    float* b = params_.data() + bias_offset(l);
    for (int o = 0; o < out; ++o) {
      double bias = layer.bias[static_cast<std::size_t>(o)];
      for (int i = 0; i < in; ++i) {
        double w = layer.weight[static_cast<std::size_t>(o * in + i)];
        if (l == 0) {  // fold (x - mean) / std into the first layer
          const double s = model.feature_std[static_cast<std::size_t>(i)];
          w /= s;
          bias -= w * model.feature_mean[static_cast<std::size_t>(i)];
        }
        wt[i * out_p + o] = static_cast<float>(w);
      }
      b[o] = static_cast<float>(bias);
    }
    if (l + 1 == kLayerCount) {
      for (int o = out; o < out_p; ++o) b[o] = -1e30f;  // padding logits vanish in the softmax
    }
  }
  std::array<double, kScoreClasses> mass{}, moment{};
  sg.expectation_weights(kScoreClasses, mass.data(), moment.data());
  mass_.fill(0.0f);
  moment_.fill(0.0f);
  for (int k = 0; k < kScoreClasses; ++k) {
    mass_[static_cast<std::size_t>(k)] = static_cast<float>(mass[static_cast<std::size_t>(k)]);
    moment_[static_cast<std::size_t>(k)] = static_cast<float>(moment[static_cast<std::size_t>(k)]);
  }
  sg_ = sg;
  double abs_row = 0.0;
  for (int position = 0; position < sg.window(); ++position) {
    double row = 0.0;
    for (int j = 0; j < sg.window(); ++j) row += std::fabs(sg.coefficient(position, j));
    abs_row = std::max(abs_row, row);
  }
  argmax_tol_ = static_cast<float>(8.0 * (sg.window() + 3) * 0x1p-24 * abs_row);
  sg_center_.fill(0.0f);
  for (int j = 0; j < sg.window(); ++j) {
    sg_center_[static_cast<std::size_t>(j)] = sg.coefficient((sg.window() - 1) / 2, j);
  }
  model_version_id_ = model.model_version_id;
  correction_.fill(0.0f);
  has_correction_ = !model.bearing_correction_m.empty();
  for (std::size_t k = 0; k < model.bearing_correction_m.size() && k < correction_.size(); ++k) {
    correction_[k] = model.bearing_correction_m[k];
  }
  score_mode_ = model.score_mode;
  tau_default_ = model.tau_default;
  isa_ = best_supported_isa();
  precision_ = EnginePrecision::kFp32;
  int8_supported_ = precision_supported(EnginePrecision::kInt8);
  quantize_weights();
  loaded_ = true;
  return true;
}

// Non-RT. From the fp32 storage (layer 0's standardisation fold does not reach later layers,
// so layers >= 1 hold the model's weights as they are).
template <int... Dims>
void Engine<Dims...>::quantize_weights() {
  q8_weights_.fill(0);
  q8_scales_.fill(0.0f);
  for (int l = 1; l < kLayerCount; ++l) {
    const int in = kDims[static_cast<std::size_t>(l)];
    const int in_p = padded(l);
    const int out_p = padded(l + 1);
    const float* wt = params_.data() + weight_offset(l);  // in x out_p, transposed
    std::int8_t* wq = q8_weights_.data() + q8_weight_offset(l);
    float* ws = q8_scales_.data() + q8_scale_offset(l);
    for (int o = 0; o < out_p; ++o) {
      float amax = 0.0f;
      for (int i = 0; i < in; ++i) amax = std::max(amax, std::fabs(wt[i * out_p + o]));
      const float scale = amax > 0.0f ? amax / 127.0f : 0.0f;
      ws[o] = scale;
      for (int i = 0; i < in_p; ++i) {
        const float w = i < in ? wt[i * out_p + o] : 0.0f;
        const long q = scale > 0.0f ? std::lround(w / scale) : 0;
        wq[((i / 4) * out_p + o) * 4 + i % 4] = static_cast<std::int8_t>(std::clamp(q, -127L, 127L));
      }
    }
  }
}

}  // namespace proxbase::proxemics

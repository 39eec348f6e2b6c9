// A handmade proxemics model for the daemon tests: 14 -> 64 -> 64 -> 64 -> 101 like the real one,
// but with a known comfort distance, so halts can be checked against physics, not a training
// run. Hidden units carry relu(hr_dist), relu(hr_cos), relu(hr_sin); the output logits are
// kappa * (k/100) * (hr_dist - d0 - c*relu(cos) - s*relu(sin)), so the expected score is 50
// exactly where hr_dist = d0 + c*relu(cos) + s*relu(sin): wider in front, asymmetric sideways.
#pragma once

#include <cstdint>
#include <filesystem>

#include "proxbase/proxemics/model_file.hpp"

namespace proxbase::daemon::testing {

struct TestModelShape {
  double d0 = 0.70;   // m, comfort distance at the side
  double c = 0.40;    // m, added in front (hr_cos = 1)
  double s = 0.15;    // m, added on one side (hr_sin = 1)
  double kappa = 12;  // sharpness
};

inline proxemics::ModelData comfort_test_model(std::uint32_t version, TestModelShape m = {}) {
  using namespace proxemics;
  ModelData model;
  model.model_version_id = version;
  model.feature_mean.fill(0.0f);
  model.feature_std.fill(1.0f);
  const int dims[] = {14, 64, 64, 64, 101};
  for (int l = 0; l < 4; ++l) {
    LayerData layer;
    layer.in = dims[l];
    layer.out = dims[l + 1];
    layer.activation = l < 3 ? Activation::kRelu : Activation::kIdentity;
    layer.weight.assign(static_cast<std::size_t>(layer.in * layer.out), 0.0f);
    layer.bias.assign(static_cast<std::size_t>(layer.out), 0.0f);
    auto w = [&](int o, int i) -> float& {
      return layer.weight[static_cast<std::size_t>(o * layer.in + i)];
    };
    if (l == 0) {
      w(0, 0) = 1.0f;  // hr_dist
      w(1, 2) = 1.0f;  // hr_cos
      w(2, 1) = 1.0f;  // hr_sin
    } else if (l < 3) {
      for (int u = 0; u < 3; ++u) w(u, u) = 1.0f;
    } else {
      for (int k = 0; k < 101; ++k) {
        const double g = m.kappa * k / 100.0;
        w(k, 0) = static_cast<float>(g);
        w(k, 1) = static_cast<float>(-g * m.c);
        w(k, 2) = static_cast<float>(-g * m.s);
        layer.bias[static_cast<std::size_t>(k)] = static_cast<float>(-g * m.d0);
      }
    }
    model.layers.push_back(std::move(layer));
  }
  return model;
}

inline std::filesystem::path write_test_model(const std::filesystem::path& path,
                                              std::uint32_t version, TestModelShape m = {}) {
  proxemics::save_model_file(comfort_test_model(version, m), path);
  return path;
}

}  // namespace proxbase::daemon::testing

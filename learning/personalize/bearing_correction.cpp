#include "proxbase/personalize/bearing_correction.hpp"

#include <algorithm>
#include <cmath>
#include <memory>
#include <numbers>

#include "proxbase/proxemics/engine.hpp"

#include "proxbase/mapping/gp.hpp"

namespace proxbase::personalize {

std::vector<float> fit_bearing_correction(const std::vector<double>& bearings,
                                          const std::vector<double>& residuals,
                                          const BearingCorrectionOptions& o,
                                          BearingCorrectionReport* report) {
  BearingCorrectionReport r;
  r.points = static_cast<int>(bearings.size());
  std::vector<float> knots;
  if (!o.enabled || static_cast<int>(bearings.size()) < o.min_points ||
      bearings.size() != residuals.size()) {
    if (report) *report = r;
    return knots;
  }
  std::vector<double> x;
  for (double b : bearings) x.push_back(std::remainder(b, 2.0 * std::numbers::pi));
  mapping::GpGrid grid;
  grid.length_scales = o.length_scales;
  grid.alphas = o.alphas;
  grid.noise_ratios = o.noise_ratios;
  const auto fit = mapping::fit_gp_marginal_likelihood(x, residuals, grid);
  const mapping::GaussianProcess gp(x, residuals, fit.hyper);
  r.length_scale_rad = fit.hyper.kernel.length_scale;
  r.noise_ratio = fit.hyper.noise_variance / fit.hyper.kernel.signal_variance;
  r.mean_residual_m = gp.prior_mean();
  for (int k = 0; k < proxemics::kBearingCorrectionKnots; ++k) {
    // Knot k is at k * 5 degrees; the GP's inputs are in (-pi, pi].
    const double b = std::remainder(k * 2.0 * std::numbers::pi / proxemics::kBearingCorrectionKnots,
                                    2.0 * std::numbers::pi);
    const double v = std::clamp(gp.predict(b), -o.max_abs_m, o.max_abs_m);
    r.max_abs_m = std::max(r.max_abs_m, std::abs(v));
    knots.push_back(static_cast<float>(v));
  }
  r.applied = true;
  if (report) *report = r;
  return knots;
}

proxemics::ModelData with_bearing_correction(
    const proxemics::ModelData& model, const std::vector<BearingObservation>& observations,
    const ComfortOptions& comfort, const BearingCorrectionOptions& o,
    const std::function<std::string(const proxemics::ModelData&)>& gate,
    BearingCorrectionReport* report, const proxemics::ModelData* fallback) {
  proxemics::ModelData base = model;
  base.bearing_correction_m.clear();
  BearingCorrectionReport r;
  if (!o.enabled || static_cast<int>(observations.size()) < o.min_points) {
    r.points = static_cast<int>(observations.size());
    if (report) *report = r;
    return base;
  }
  {
    // Only the deployed shape has an engine, and so a comfort distance (small test networks do not).
    auto engine = std::make_unique<proxemics::DefaultEngine>();
    std::string why;
    if (!engine->load(base, &why)) {
      r.points = static_cast<int>(observations.size());
      r.gate_refusal = "no correction: " + why;
      if (report) *report = r;
      return base;
    }
  }
  const auto residuals_of = [&](const proxemics::ModelData& m, double* mean_abs) {
    const OfflineModel network(m);
    std::vector<double> out;
    double sum = 0;
    for (const auto& obs : observations) {
      out.push_back(obs.preference_m - comfort_distance(network, obs.scene, obs.bearing_rad, comfort));
      sum += std::abs(out.back());
    }
    *mean_abs = sum / static_cast<double>(std::max<std::size_t>(out.size(), 1));
    return out;
  };
  double base_error = 0;
  std::vector<double> res = residuals_of(base, &base_error);
  if (fallback != nullptr) {
    proxemics::ModelData other = *fallback;
    other.bearing_correction_m.clear();
    other.model_version_id = base.model_version_id;
    double other_error = 0;
    auto other_res = residuals_of(other, &other_error);
    if (other_error < base_error) {
      base = std::move(other);
      res = std::move(other_res);
      r.on_fallback = true;
    }
  }
  std::vector<double> b;
  for (const auto& obs : observations) b.push_back(obs.bearing_rad);
  const bool on_fallback = r.on_fallback;
  auto knots = fit_bearing_correction(b, res, o, &r);
  r.on_fallback = on_fallback;
  if (knots.empty()) {
    if (report) *report = r;
    return base;
  }
  proxemics::ModelData out = base;
  for (int attempt = 0; attempt <= 4; ++attempt) {
    out.bearing_correction_m = knots;
    const std::string refusal = gate ? gate(out) : std::string();
    if (refusal.empty()) {
      if (report) *report = r;
      return out;
    }
    r.gate_refusal = refusal;
    ++r.gate_shrinks;
    for (float& v : knots) v *= 0.5f;
  }
  r.applied = false;
  if (report) *report = r;
  return base;
}

}  // namespace proxbase::personalize

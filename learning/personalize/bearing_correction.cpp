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

std::vector<std::size_t> untrimmed_residuals(const std::vector<double>& residuals,
                                             const std::vector<Censoring>& censoring,
                                             const BearingCorrectionOptions& o) {
  std::vector<std::size_t> keep(residuals.size());
  for (std::size_t i = 0; i < keep.size(); ++i) keep[i] = i;
  std::vector<double> exact;
  for (std::size_t i = 0; i < residuals.size(); ++i)
    if (censoring[i] == Censoring::kNone) exact.push_back(residuals[i]);
  if (o.trim_sds <= 0 || exact.size() < 6) return keep;
  const auto median_of = [](std::vector<double> v) {
    const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
    std::nth_element(v.begin(), mid, v.end());
    return *mid;
  };
  const double median = median_of(exact);
  for (double& v : exact) v = std::abs(v - median);
  const double sd = std::max(o.min_trim_sd_m, 1.4826 * median_of(exact));
  keep.clear();
  for (std::size_t i = 0; i < residuals.size(); ++i)
    if (censoring[i] != Censoring::kNone || std::abs(residuals[i] - median) <= o.trim_sds * sd)
      keep.push_back(i);
  return keep;
}

proxemics::ModelData with_bearing_correction(
    const proxemics::ModelData& model, const std::vector<BearingObservation>& all_observations,
    const ComfortOptions& comfort, const BearingCorrectionOptions& o,
    const std::function<std::string(const proxemics::ModelData&)>& gate,
    BearingCorrectionReport* report, const proxemics::ModelData* fallback) {
  std::vector<BearingObservation> observations;
  for (const auto& obs : all_observations)
    if (obs.censoring == Censoring::kNone || (o.floor_halts && obs.censoring == Censoring::kCloserThan))
      observations.push_back(obs);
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
      double residual =
          obs.preference_m - comfort_distance(network, obs.scene, obs.bearing_rad, comfort);
      if (obs.censoring == Censoring::kCloserThan) residual = std::min(0.0, residual);
      out.push_back(residual);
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
  std::vector<Censoring> censoring;
  for (const auto& obs : observations) censoring.push_back(obs.censoring);
  const auto kept = untrimmed_residuals(res, censoring, o);
  std::vector<double> b, kept_res;
  int floor_halts = 0;
  for (const std::size_t i : kept) {
    b.push_back(observations[i].bearing_rad);
    kept_res.push_back(res[i]);
    floor_halts += censoring[i] == Censoring::kCloserThan ? 1 : 0;
  }
  const bool on_fallback = r.on_fallback;
  auto knots = fit_bearing_correction(b, kept_res, o, &r);
  r.on_fallback = on_fallback;
  r.floor_halts = floor_halts;
  r.trimmed = static_cast<int>(res.size() - kept.size());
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

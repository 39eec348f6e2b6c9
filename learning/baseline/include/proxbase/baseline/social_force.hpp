// The social-force baseline (not RT): an adapted social force model of discomfort, after
// Ferrer et al. (2017), which the study compares its network with (study §II: "an adapted
// social force model ... parameters determined with a genetic algorithm"; fit.hpp fits it).
//
// The study gives no formula, so this one is the project's. It reads the same 14 features the
// network does (proxemics/features.hpp), so both models see exactly the same geometry:
//
//   d     = hr_dist                                  person-robot distance, m
//   cos φ = hr_cos                                   robot's bearing from the person's facing
//   d_w   = min(h_n, h_s, h_w, h_e, r_n, r_s, r_w, r_e)  nearest wall of person or robot, m
//
//   w(φ)      = λ + (1 − λ)(1 + cos φ)/2            Helbing/Ferrer anisotropy: full force in
//                                                     front of the person, λ of it behind
//   F_person  = A_p · w(φ) · exp(−d / B_p)           repulsive person term
//   F_wall    = A_w · exp(−d_w / B_w)                repulsive wall term
//   score     = clamp(c_0 − F_person − F_wall, 0, 100)
//
// The score is SocNav1's: 100 = the robot's position is fully acceptable, 0 = not at all, so
// the forces are discomfort subtracted from the comfort far from everything, c_0. Ferrer's
// form A·exp((r − d)/B) has a contact radius r as well; with the amplitude free, exp(r/B) is
// only a factor of A, so r is left out (a GA cannot identify both). The wall term acts on
// whichever of the two is nearer a wall, as the social force model pushes every agent away
// from obstacles: a cramped approach is uncomfortable whether the person or the robot is
// pinned. Forces are in score points, so no separate force-to-score gain is needed.
//
// Parameters (index, name, unit, GA bounds, starting value):
//
// | # | name               | symbol | unit         | GA bounds   | start |
// |---|--------------------|--------|--------------|-------------|-------|
// | 0 | comfort_far        | c_0    | score points | [0, 150]    | 100   |
// | 1 | person_amplitude   | A_p    | score points | [0, 500]    | 100   |
// | 2 | person_range       | B_p    | m            | [0.05, 5]   | 0.8   |
// | 3 | anisotropy         | λ      | 1            | [0, 1]      | 0.6   |
// | 4 | wall_amplitude     | A_w    | score points | [0, 200]    | 20    |
// | 5 | wall_range         | B_w    | m            | [0.02, 2]   | 0.3   |
//
// The starting values are hand-set magnitudes before any fit (a person's influence fading over
// about a metre, a wall's over a few decimetres); they are the reference a fit must improve on
// and one individual of the GA's first population. The upper amplitude bounds leave room for a
// force that saturates the 0-100 scale at the closest SocNav1 distances (about 0.3 m).
//
// Non-finite input (a feature, or a parameter) gives a score of 0, "not acceptable": a
// baseline never calls a position it cannot judge comfortable, the side the controller's own
// fallbacks take (docs/design.md §5). No input is undefined behaviour.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>

#include <Eigen/Dense>

#include "proxbase/proxemics/features.hpp"

namespace proxbase::baseline {

inline constexpr int kSfmParamCount = 6;

enum class SfmParam : int {
  kComfortFar = 0,
  kPersonAmplitude,
  kPersonRange,
  kAnisotropy,
  kWallAmplitude,
  kWallRange,
};

struct SfmParamSpec {
  const char* name;
  const char* unit;
  double lower;  // GA bound, inclusive
  double upper;
  double start;
};

// The table above, in index order (the GA's decision vector has this order).
inline constexpr std::array<SfmParamSpec, kSfmParamCount> kSfmParams = {{
    {"comfort_far", "score points", 0.0, 150.0, 100.0},
    {"person_amplitude", "score points", 0.0, 500.0, 100.0},
    {"person_range", "m", 0.05, 5.0, 0.8},
    {"anisotropy", "1", 0.0, 1.0, 0.6},
    {"wall_amplitude", "score points", 0.0, 200.0, 20.0},
    {"wall_range", "m", 0.02, 2.0, 0.3},
}};

struct SocialForceParams {
  std::array<double, kSfmParamCount> values{};

  static SocialForceParams starting();  // the table's start column
  double& operator[](SfmParam p) { return values[static_cast<std::size_t>(p)]; }
  double operator[](SfmParam p) const { return values[static_cast<std::size_t>(p)]; }
  // Every value finite and within its GA bounds.
  bool in_bounds() const noexcept;
  bool operator==(const SocialForceParams&) const = default;
};

// The geometry the model reads, taken out of the 14 features once (the fit evaluates the same
// items tens of thousands of times).
struct SfmGeometry {
  double distance = 0.0;      // d, m
  double cos_bearing = 1.0;   // cos φ
  double wall_distance = 0.0; // d_w, m
};
SfmGeometry sfm_geometry(const proxemics::FeatureVector& f) noexcept;
SfmGeometry sfm_geometry(const Eigen::Ref<const Eigen::VectorXd>& f) noexcept;  // kFeatureCount values

// The two discomfort terms (score points, >= 0) and the clamped score. All three are 0 for
// non-finite input.
struct SfmTerms {
  double person = 0.0;
  double wall = 0.0;
  double score = 0.0;
};
SfmTerms social_force_terms(const SocialForceParams& p, const SfmGeometry& g) noexcept;

double social_force_score(const SocialForceParams& p, const SfmGeometry& g) noexcept;
double social_force_score(const SocialForceParams& p, const proxemics::FeatureVector& f) noexcept;
// From a scene: its features first (compute_features); a scene without valid features
// (non-finite pose, degenerate room, someone outside it) scores 0 as well.
double social_force_score(const SocialForceParams& p, const proxemics::Scene& scene) noexcept;
// Raw features, kFeatureCount x N (learn::Examples::x) -> N scores.
Eigen::VectorXd social_force_scores(const SocialForceParams& p, const Eigen::MatrixXd& x_raw);

// ---- The fitted-parameters file (JSON) ------------------------------------------------------

class SfmFileError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// What a fit leaves behind: the parameters, how they were found, and the figures measured for
// them (cv_mae is absent when no cross-validation was run).
struct SfmRecord {
  SocialForceParams params;
  std::uint32_t seed = 0;
  unsigned generations = 0;
  unsigned population = 0;
  double train_mae = 0.0;
  double test_mae = 0.0;
  std::optional<double> cv_mae;
};

// Writes {"format", "version", "parameters": {name: value, ...}, "units", "fit": {...},
// "mae": {...}}; doubles round-trip exactly, so a loaded model predicts bit-identically.
void save_sfm_file(const SfmRecord& record, const std::filesystem::path& path);
std::string to_sfm_json(const SfmRecord& record);
// Throws SfmFileError naming the key on a missing key, a parameter count other than
// kSfmParamCount (an unknown name is named), a non-number, a non-finite or out-of-bounds value,
// or a file that is not JSON or not this format.
SfmRecord load_sfm_file(const std::filesystem::path& path);
SfmRecord parse_sfm_json(const std::string& text);

}  // namespace proxbase::baseline

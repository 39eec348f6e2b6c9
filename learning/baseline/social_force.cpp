#include "proxbase/baseline/social_force.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

namespace proxbase::baseline {
namespace {

using proxemics::Feature;

constexpr const char* kFormat = "proxbase social-force baseline";
constexpr int kFormatVersion = 1;

template <typename Features>
SfmGeometry geometry_of(const Features& f) noexcept {
  auto at = [&](Feature k) { return static_cast<double>(f[static_cast<int>(k)]); };
  SfmGeometry g;
  g.distance = at(Feature::kHrDist);
  g.cos_bearing = at(Feature::kHrCos);
  // std::min would pass a NaN through or drop it depending on its position; the score's own
  // finiteness check must see it, so NaN is carried explicitly.
  double wall = at(Feature::kHN);
  for (Feature k : {Feature::kHS, Feature::kHW, Feature::kHE, Feature::kRN, Feature::kRS,
                    Feature::kRW, Feature::kRE}) {
    const double v = at(k);
    if (std::isnan(v) || std::isnan(wall)) {
      wall = std::nan("");
    } else {
      wall = std::min(wall, v);
    }
  }
  g.wall_distance = wall;
  return g;
}

}  // namespace

SocialForceParams SocialForceParams::starting() {
  SocialForceParams p;
  for (int i = 0; i < kSfmParamCount; ++i) p.values[static_cast<std::size_t>(i)] = kSfmParams[static_cast<std::size_t>(i)].start;
  return p;
}

bool SocialForceParams::in_bounds() const noexcept {
  for (std::size_t i = 0; i < values.size(); ++i) {
    const double v = values[i];
    if (!std::isfinite(v) || v < kSfmParams[i].lower || v > kSfmParams[i].upper) return false;
  }
  return true;
}

SfmGeometry sfm_geometry(const proxemics::FeatureVector& f) noexcept { return geometry_of(f); }

SfmGeometry sfm_geometry(const Eigen::Ref<const Eigen::VectorXd>& f) noexcept {
  if (f.size() != proxemics::kFeatureCount) return {std::nan(""), std::nan(""), std::nan("")};
  return geometry_of(f);
}

SfmTerms social_force_terms(const SocialForceParams& p, const SfmGeometry& g) noexcept {
  for (double v : p.values) {
    if (!std::isfinite(v)) return {};
  }
  if (!std::isfinite(g.distance) || !std::isfinite(g.cos_bearing) || !std::isfinite(g.wall_distance)) return {};
  const double c0 = p[SfmParam::kComfortFar];
  const double lambda = std::clamp(p[SfmParam::kAnisotropy], 0.0, 1.0);
  // A range of 0 would divide by zero; ranges below the GA's lower bound are not a model the
  // fit can produce, so they are floored rather than refused.
  const double person_range = std::max(p[SfmParam::kPersonRange], 1e-6);
  const double wall_range = std::max(p[SfmParam::kWallRange], 1e-6);
  // Features from a valid scene have |cos| <= 1 and distances >= 0; hand-made ones may not.
  const double cos_phi = std::clamp(g.cos_bearing, -1.0, 1.0);
  const double d = std::max(g.distance, 0.0);
  const double dw = std::max(g.wall_distance, 0.0);
  const double anisotropy = lambda + (1.0 - lambda) * 0.5 * (1.0 + cos_phi);
  SfmTerms t;
  t.person = std::max(p[SfmParam::kPersonAmplitude], 0.0) * anisotropy * std::exp(-d / person_range);
  t.wall = std::max(p[SfmParam::kWallAmplitude], 0.0) * std::exp(-dw / wall_range);
  t.score = std::clamp(c0 - t.person - t.wall, 0.0, 100.0);
  return t;
}

double social_force_score(const SocialForceParams& p, const SfmGeometry& g) noexcept {
  return social_force_terms(p, g).score;
}

double social_force_score(const SocialForceParams& p, const proxemics::FeatureVector& f) noexcept {
  return social_force_score(p, sfm_geometry(f));
}

double social_force_score(const SocialForceParams& p, const proxemics::Scene& scene) noexcept {
  proxemics::FeatureVector f{};
  if (proxemics::compute_features(scene, f) != proxemics::FeatureStatus::kOk) return 0.0;
  return social_force_score(p, f);
}

Eigen::VectorXd social_force_scores(const SocialForceParams& p, const Eigen::MatrixXd& x_raw) {
  if (x_raw.rows() != proxemics::kFeatureCount) {
    throw std::invalid_argument("social_force_scores: expected " + std::to_string(proxemics::kFeatureCount) +
                                " feature rows, got " + std::to_string(x_raw.rows()));
  }
  Eigen::VectorXd out(x_raw.cols());
  for (Eigen::Index i = 0; i < x_raw.cols(); ++i) out(i) = social_force_score(p, sfm_geometry(x_raw.col(i)));
  return out;
}

// ---- file ------------------------------------------------------------------------------------

std::string to_sfm_json(const SfmRecord& r) {
  nlohmann::ordered_json j;
  j["format"] = kFormat;
  j["version"] = kFormatVersion;
  nlohmann::ordered_json params = nlohmann::ordered_json::object();
  nlohmann::ordered_json units = nlohmann::ordered_json::object();
  for (std::size_t i = 0; i < kSfmParams.size(); ++i) {
    params[kSfmParams[i].name] = r.params.values[i];
    units[kSfmParams[i].name] = kSfmParams[i].unit;
  }
  j["parameters"] = params;
  j["units"] = units;
  j["fit"] = {{"algorithm", "pagmo::sga (tournament 2, SBX, polynomial mutation)"},
              {"seed", r.seed},
              {"generations", r.generations},
              {"population", r.population}};
  j["mae"] = {{"train", r.train_mae}, {"test", r.test_mae}};
  j["mae"]["cv"] = r.cv_mae ? nlohmann::ordered_json(*r.cv_mae) : nlohmann::ordered_json(nullptr);
  return j.dump(1);
}

void save_sfm_file(const SfmRecord& record, const std::filesystem::path& path) {
  std::ofstream o(path);
  if (!o) throw SfmFileError("cannot write " + path.string());
  o << to_sfm_json(record) << '\n';
  if (!o) throw SfmFileError("error writing " + path.string());
}

namespace {

const nlohmann::json& require(const nlohmann::json& j, const std::string& key, const std::string& where) {
  if (!j.is_object() || !j.contains(key)) throw SfmFileError("missing key '" + where + key + "'");
  return j.at(key);
}

double finite_number(const nlohmann::json& v, const std::string& key) {
  // nlohmann writes NaN and infinity as null, so a non-finite value arrives as null (or as a
  // string from a hand edit): both are refused here, by name.
  if (!v.is_number()) throw SfmFileError("key '" + key + "' must be a finite number");
  const double d = v.get<double>();
  if (!std::isfinite(d)) throw SfmFileError("key '" + key + "' must be a finite number");
  return d;
}

unsigned whole_number(const nlohmann::json& v, const std::string& key) {
  if (!v.is_number_unsigned() || v.get<std::uint64_t>() > 0xFFFFFFFFull) {
    throw SfmFileError("key '" + key + "' must be a non-negative 32-bit integer");
  }
  return static_cast<unsigned>(v.get<std::uint64_t>());
}

}  // namespace

SfmRecord parse_sfm_json(const std::string& text) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    throw SfmFileError(std::string("not JSON: ") + e.what());
  }
  const auto& format = require(j, "format", "");
  if (!format.is_string() || format.get<std::string>() != kFormat) {
    throw SfmFileError(std::string("key 'format' must be \"") + kFormat + "\"");
  }
  const auto& version = require(j, "version", "");
  if (!version.is_number_integer() || version.get<int>() != kFormatVersion) {
    throw SfmFileError("key 'version' must be " + std::to_string(kFormatVersion));
  }
  SfmRecord r;
  const auto& params = require(j, "parameters", "");
  if (!params.is_object()) throw SfmFileError("key 'parameters' must be an object");
  for (const auto& [name, value] : params.items()) {
    const bool known = std::any_of(kSfmParams.begin(), kSfmParams.end(),
                                   [&](const SfmParamSpec& s) { return name == s.name; });
    if (!known) {
      throw SfmFileError("key 'parameters' must hold exactly " + std::to_string(kSfmParamCount) +
                         " parameters; unknown key 'parameters." + name + "'");
    }
  }
  for (std::size_t i = 0; i < kSfmParams.size(); ++i) {
    const std::string key = std::string("parameters.") + kSfmParams[i].name;
    const double v = finite_number(require(params, kSfmParams[i].name, "parameters."), key);
    if (v < kSfmParams[i].lower || v > kSfmParams[i].upper) {
      std::ostringstream m;
      m << "key '" << key << "' = " << v << " is outside its bounds [" << kSfmParams[i].lower << ", "
        << kSfmParams[i].upper << "]";
      throw SfmFileError(m.str());
    }
    r.params.values[i] = v;
  }
  const auto& fit = require(j, "fit", "");
  r.seed = whole_number(require(fit, "seed", "fit."), "fit.seed");
  r.generations = whole_number(require(fit, "generations", "fit."), "fit.generations");
  r.population = whole_number(require(fit, "population", "fit."), "fit.population");
  const auto& mae = require(j, "mae", "");
  r.train_mae = finite_number(require(mae, "train", "mae."), "mae.train");
  r.test_mae = finite_number(require(mae, "test", "mae."), "mae.test");
  const auto& cv = require(mae, "cv", "mae.");
  if (!cv.is_null()) r.cv_mae = finite_number(cv, "mae.cv");
  return r;
}

SfmRecord load_sfm_file(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw SfmFileError("cannot read " + path.string());
  std::stringstream ss;
  ss << in.rdbuf();
  try {
    return parse_sfm_json(ss.str());
  } catch (const SfmFileError& e) {
    throw SfmFileError(path.string() + ": " + e.what());
  }
}

}  // namespace proxbase::baseline

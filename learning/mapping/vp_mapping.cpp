#include "proxbase/mapping/vp_mapping.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <nlohmann/json.hpp>

#include "proxbase/personalize/personalize.hpp"
#include "proxbase/personalize/preference_store.hpp"

namespace proxbase::mapping {

namespace pp = personalize;

namespace {

ConditionStops filter(const ConditionStops& c, const std::vector<bool>& outlier) {
  ConditionStops kept;
  for (std::size_t i = 0; i < c.stops_m.size(); ++i) {
    if (outlier[i]) {
      ++kept.outliers_removed;
      continue;
    }
    kept.bearings_rad.push_back(c.bearings_rad[i]);
    kept.stops_m.push_back(c.stops_m[i]);
  }
  return kept;
}

void require_finite_stops(const PersonStops& p) {
  for (const auto* c : {&p.physical, &p.virtual_}) {
    if (c->bearings_rad.size() != c->stops_m.size())
      throw MappingError("person '" + p.person + "': bearings and stops differ in count");
    for (std::size_t i = 0; i < c->stops_m.size(); ++i)
      if (!std::isfinite(c->stops_m[i]) || !std::isfinite(c->bearings_rad[i]))
        throw MappingError("person '" + p.person + "': a stop or bearing is not finite");
  }
}

// Stops of one condition grouped by bearing bin.
std::map<int, std::vector<double>> by_bin(const ConditionStops& c, double width) {
  std::map<int, std::vector<double>> out;
  for (std::size_t i = 0; i < c.stops_m.size(); ++i)
    out[bearing_bin(c.bearings_rad[i], width)].push_back(c.stops_m[i]);
  return out;
}

struct Pairs {
  std::vector<double> virtual_m, physical_m;
  std::vector<std::string> people;
};

Pairs pairs_of(const std::vector<PersonEstimates>& estimates) {
  Pairs p;
  for (const auto& e : estimates) {
    if (!e.bins.empty()) p.people.push_back(e.person);
    for (const auto& b : e.bins) {
      p.virtual_m.push_back(b.virtual_m);
      p.physical_m.push_back(b.physical_m);
    }
  }
  return p;
}

double median_of(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

}  // namespace

int bearing_bin(double bearing_rad, double bin_width_rad) noexcept {
  return static_cast<int>(std::floor(bearing_rad / bin_width_rad));
}

PersonStops remove_outlier_stops(PersonStops p, int person_index, const MappingOptions& o) {
  require_finite_stops(p);
  if (!o.remove_outliers) return p;
  auto opts = o.outliers;
  // Different people get different forests, as in the study runner (person_outlier_options).
  opts.forest.seed ^= static_cast<std::uint64_t>(person_index) * 7919u;
  for (auto* c : {&p.physical, &p.virtual_})
    *c = filter(*c, pp::flag_outlier_stops(c->bearings_rad, c->stops_m, opts));
  return p;
}

std::vector<PersonStops> read_person_stops(const pp::PreferenceStore& store,
                                           const MappingOptions& o) {
  pp::require_sound_store(store);
  std::vector<PersonStops> out;
  int index = 0;
  for (const auto& person : store.persons()) {
    PersonStops p;
    p.person = person.external_id;
    for (const auto& t : store.trials_for_person(person.id)) {
      // Only a person's own stop is a preference (a comfort halt or a timeout is not).
      if (t.stop_source != pp::StopSource::kPerson || !t.stop_distance_m ||
          !std::isfinite(*t.stop_distance_m) || !std::isfinite(t.bearing_rad))
        continue;
      auto& c = t.condition == pp::Condition::kVirtual ? p.virtual_ : p.physical;
      c.bearings_rad.push_back(t.bearing_rad);
      c.stops_m.push_back(*t.stop_distance_m);
    }
    out.push_back(remove_outlier_stops(std::move(p), index++, o));
  }
  return out;
}

BandwidthChoice choose_bandwidth(const std::vector<PersonStops>& people, const MappingOptions& o) {
  std::vector<std::vector<double>> samples;
  for (const auto& p : people) {
    require_finite_stops(p);
    for (const auto* c : {&p.physical, &p.virtual_})
      for (auto& [bin, stops] : by_bin(*c, o.bin_width_rad)) samples.push_back(std::move(stops));
  }
  return choose_bandwidth_loo(samples, o.bandwidth_min_m, o.bandwidth_max_m, o.bandwidth_steps);
}

std::vector<PersonEstimates> estimate_stops(const std::vector<PersonStops>& people,
                                            double bandwidth_m, const MappingOptions& o) {
  if (o.min_stops_per_bin < 1) throw MappingError("estimate_stops: min_stops_per_bin must be >= 1");
  std::vector<PersonEstimates> out;
  for (const auto& p : people) {
    require_finite_stops(p);
    PersonEstimates e;
    e.person = p.person;
    const auto phys = by_bin(p.physical, o.bin_width_rad);
    const auto virt = by_bin(p.virtual_, o.bin_width_rad);
    for (const auto& [bin, stops] : phys) {
      const auto v = virt.find(bin);
      if (v == virt.end()) continue;
      const auto need = static_cast<std::size_t>(o.min_stops_per_bin);
      if (stops.size() < need || v->second.size() < need) continue;
      BinEstimate b;
      b.bin = bin;
      b.bearing_centre_rad = (bin + 0.5) * o.bin_width_rad;
      b.physical_m = GaussianKde(stops, bandwidth_m).mode();
      b.virtual_m = GaussianKde(v->second, bandwidth_m).mode();
      b.physical_stops = static_cast<int>(stops.size());
      b.virtual_stops = static_cast<int>(v->second.size());
      e.bins.push_back(b);
    }
    out.push_back(std::move(e));
  }
  return out;
}

double VpMapping::predict_physical_m(double virtual_m) const {
  if (!gp) throw MappingError("VpMapping: not fitted");
  if (!std::isfinite(virtual_m)) throw MappingError("VpMapping: the virtual stop is not finite");
  return gp->predict(virtual_m);
}

VpMapping fit_mapping(const std::vector<PersonStops>& people, const MappingOptions& o) {
  bool any_virtual = false, any_physical = false;
  for (const auto& p : people) {
    any_virtual = any_virtual || !p.virtual_.stops_m.empty();
    any_physical = any_physical || !p.physical.stops_m.empty();
  }
  if (!any_physical) throw MappingError("fit_mapping: no physical-condition stops");
  if (!any_virtual) throw MappingError("fit_mapping: no virtual-condition stops");
  VpMapping m;
  m.bin_width_rad = o.bin_width_rad;
  m.bandwidth_m = choose_bandwidth(people, o).bandwidth_m;
  const auto pairs = pairs_of(estimate_stops(people, m.bandwidth_m, o));
  if (pairs.people.empty())
    throw MappingError("fit_mapping: no person has enough stops in both conditions in one "
                       "bearing bin (" + std::to_string(o.min_stops_per_bin) + " each)");
  if (pairs.people.size() < 2)
    throw MappingError("fit_mapping: estimates in both conditions for " +
                       std::to_string(pairs.people.size()) +
                       " person; a mapping across people needs at least 2");
  if (pairs.virtual_m.size() < 2)
    throw MappingError("fit_mapping: only one (virtual, physical) estimate; a GP needs two");
  m.fit = fit_gp_marginal_likelihood(pairs.virtual_m, pairs.physical_m, o.gp_grid);
  m.train_virtual_m = pairs.virtual_m;
  m.train_physical_m = pairs.physical_m;
  m.people = pairs.people;
  m.gp.emplace(m.train_virtual_m, m.train_physical_m, m.fit.hyper);
  return m;
}

std::string mapping_to_json(const VpMapping& m) {
  if (!m.gp) throw MappingError("mapping_to_json: not fitted");
  const auto& h = m.fit.hyper;
  nlohmann::json j;
  j["format"] = "proxbase-vp-mapping";
  j["version"] = 1;
  j["bandwidth_m"] = m.bandwidth_m;
  j["bin_width_rad"] = m.bin_width_rad;
  j["kernel"] = {{"type", "rational_quadratic"},
                 {"length_scale", h.kernel.length_scale},
                 {"alpha", h.kernel.alpha},
                 {"signal_variance", h.kernel.signal_variance}};
  j["noise_variance"] = h.noise_variance;
  j["prior_mean_m"] = m.gp->prior_mean();
  j["log_marginal_likelihood"] = m.fit.log_marginal_likelihood;
  j["people"] = m.people;
  j["train"] = {{"virtual_m", m.train_virtual_m}, {"physical_m", m.train_physical_m}};
  return j.dump(2);
}

VpMapping mapping_from_json(const std::string& text) {
  try {
    const auto j = nlohmann::json::parse(text);
    if (j.at("format").get<std::string>() != "proxbase-vp-mapping" || j.at("version").get<int>() != 1)
      throw MappingError("mapping file: not a proxbase-vp-mapping version 1");
    if (j.at("kernel").at("type").get<std::string>() != "rational_quadratic")
      throw MappingError("mapping file: unknown kernel type");
    VpMapping m;
    m.bandwidth_m = j.at("bandwidth_m").get<double>();
    m.bin_width_rad = j.at("bin_width_rad").get<double>();
    m.fit.hyper.kernel.length_scale = j.at("kernel").at("length_scale").get<double>();
    m.fit.hyper.kernel.alpha = j.at("kernel").at("alpha").get<double>();
    m.fit.hyper.kernel.signal_variance = j.at("kernel").at("signal_variance").get<double>();
    m.fit.hyper.noise_variance = j.at("noise_variance").get<double>();
    m.fit.log_marginal_likelihood = j.at("log_marginal_likelihood").get<double>();
    m.people = j.at("people").get<std::vector<std::string>>();
    m.train_virtual_m = j.at("train").at("virtual_m").get<std::vector<double>>();
    m.train_physical_m = j.at("train").at("physical_m").get<std::vector<double>>();
    m.gp.emplace(m.train_virtual_m, m.train_physical_m, m.fit.hyper);
    return m;
  } catch (const nlohmann::json::exception& e) {
    throw MappingError(std::string("mapping file: ") + e.what());
  }
}

MappingEvaluation evaluate_leave_one_person_out(const std::vector<PersonStops>& people,
                                                const MappingOptions& o) {
  // Which people can be tested at all is decided with a fixed bandwidth-free criterion: enough
  // stops in both conditions in some bin (estimate_stops' rule, independent of h).
  std::vector<std::size_t> testable;
  for (std::size_t i = 0; i < people.size(); ++i) {
    require_finite_stops(people[i]);
    const auto phys = by_bin(people[i].physical, o.bin_width_rad);
    const auto virt = by_bin(people[i].virtual_, o.bin_width_rad);
    const auto need = static_cast<std::size_t>(std::max(o.min_stops_per_bin, 1));
    bool ok = false;
    for (const auto& [bin, stops] : phys) {
      const auto v = virt.find(bin);
      ok = ok || (v != virt.end() && stops.size() >= need && v->second.size() >= need);
    }
    if (ok) testable.push_back(i);
  }
  // Each fold fits on the others, and a mapping across people needs two of them.
  if (testable.size() < 3)
    throw MappingError("evaluate_leave_one_person_out: " + std::to_string(testable.size()) +
                       " people with stops in both conditions; leave-one-person-out needs at "
                       "least 3 (2 to fit on, 1 to test)");
  MappingEvaluation ev;
  ev.people_skipped = static_cast<int>(people.size() - testable.size());
  std::vector<double> reductions, without, with;
  for (std::size_t test : testable) {
    std::vector<PersonStops> train;
    for (std::size_t i : testable)
      if (i != test) train.push_back(people[i]);
    const VpMapping m = fit_mapping(train, o);
    const auto est = estimate_stops({people[test]}, m.bandwidth_m, o).front();
    PersonEvaluation pe;
    pe.person = people[test].person;
    pe.bins = static_cast<int>(est.bins.size());
    pe.bandwidth_m = m.bandwidth_m;
    pe.hyper = m.fit.hyper;
    for (const auto& b : est.bins) {
      pe.mae_without_cm += 100.0 * std::abs(b.virtual_m - b.physical_m);
      pe.mae_with_cm += 100.0 * std::abs(m.predict_physical_m(b.virtual_m) - b.physical_m);
    }
    pe.mae_without_cm /= pe.bins;
    pe.mae_with_cm /= pe.bins;
    pe.reduction = pe.mae_without_cm > 0 ? 1.0 - pe.mae_with_cm / pe.mae_without_cm : 0.0;
    reductions.push_back(pe.reduction);
    without.push_back(pe.mae_without_cm);
    with.push_back(pe.mae_with_cm);
    ev.people.push_back(pe);
  }
  const auto mean_of = [](const std::vector<double>& v) {
    double s = 0;
    for (double x : v) s += x;
    return s / static_cast<double>(v.size());
  };
  ev.mean_without_cm = mean_of(without);
  ev.mean_with_cm = mean_of(with);
  ev.min_reduction = *std::min_element(reductions.begin(), reductions.end());
  ev.max_reduction = *std::max_element(reductions.begin(), reductions.end());
  ev.median_reduction = median_of(reductions);
  return ev;
}

}  // namespace proxbase::mapping

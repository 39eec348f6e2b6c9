// proxbase mapping fit|eval: the virtual -> physical stop-distance mapping on a preference store
// (proxbase/mapping/vp_mapping.hpp). `fit` writes mapping.json from every person with stops in
// both conditions; `eval` runs leave-one-person-out and prints, per test person, the error of
// predicting their physical stops from their virtual ones without and with the mapping. A store
// that fails SQLite's integrity check is refused (exit 2); too little data is a clear error
// (exit 1).
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>

#include "command_registry.hpp"
#include "proxbase/mapping/vp_mapping.hpp"
#include "proxbase/personalize/preference_store.hpp"

namespace proxbase::app {
namespace {

namespace pm = mapping;
namespace pp = personalize;

struct MappingFlags {
  std::string store = "proxbase_preferences.db";
  std::string out = "mapping.json";
  bool no_outlier_removal = false;
  int min_stops_per_bin = pm::MappingOptions{}.min_stops_per_bin;
  double bin_width_deg = 30.0;
};

pm::MappingOptions options_of(const MappingFlags& f) {
  pm::MappingOptions o;
  o.remove_outliers = !f.no_outlier_removal;
  o.min_stops_per_bin = f.min_stops_per_bin;
  o.bin_width_rad = f.bin_width_deg * 3.14159265358979323846 / 180.0;
  return o;
}

// Reads the store's stops; exit code 2 for a missing or damaged store.
int read_stops(const MappingFlags& f, const pm::MappingOptions& o,
               std::vector<pm::PersonStops>& people) {
  if (!std::filesystem::exists(f.store)) {
    std::fprintf(stderr, "mapping: no store %s\n", f.store.c_str());
    return 2;
  }
  try {
    const pp::PreferenceStore store(f.store);
    people = pm::read_person_stops(store, o);
  } catch (const pp::StoreError& e) {
    std::fprintf(stderr, "mapping: %s\n", e.what());
    return 2;
  }
  return 0;
}

void print_stop_counts(const std::vector<pm::PersonStops>& people) {
  int phys = 0, virt = 0, out_p = 0, out_v = 0;
  for (const auto& p : people) {
    phys += static_cast<int>(p.physical.stops_m.size());
    virt += static_cast<int>(p.virtual_.stops_m.size());
    out_p += p.physical.outliers_removed;
    out_v += p.virtual_.outliers_removed;
  }
  std::printf("%zu people; person stops kept: %d physical, %d virtual (outliers removed: %d / %d)\n",
              people.size(), phys, virt, out_p, out_v);
}

int run_fit(const MappingFlags& f) {
  const auto o = options_of(f);
  std::vector<pm::PersonStops> people;
  if (const int rc = read_stops(f, o, people); rc != 0) return rc;
  print_stop_counts(people);
  try {
    const auto m = pm::fit_mapping(people, o);
    const auto& h = m.fit.hyper;
    std::printf("KDE bandwidth %.3f m (leave-one-out likelihood); %zu (virtual, physical) estimates "
                "from %zu people\n",
                m.bandwidth_m, m.train_virtual_m.size(), m.people.size());
    std::printf("GP, rational quadratic (marginal likelihood over %d candidates): length scale "
                "%.2f m, alpha %.2f, signal sd %.3f m, noise sd %.3f m, prior mean %.3f m\n",
                m.fit.candidates, h.kernel.length_scale, h.kernel.alpha,
                std::sqrt(h.kernel.signal_variance), std::sqrt(h.noise_variance),
                m.gp->prior_mean());
    std::ofstream(f.out) << pm::mapping_to_json(m) << '\n';
    std::printf("mapping: %s\n", f.out.c_str());
  } catch (const pm::MappingError& e) {
    std::fprintf(stderr, "mapping fit: %s\n", e.what());
    return 1;
  }
  return 0;
}

int run_eval(const MappingFlags& f) {
  const auto o = options_of(f);
  std::vector<pm::PersonStops> people;
  if (const int rc = read_stops(f, o, people); rc != 0) return rc;
  print_stop_counts(people);
  try {
    const auto ev = pm::evaluate_leave_one_person_out(people, o);
    std::printf("leave-one-person-out: MAE of the physical stop estimate (KDE mode per %.0f deg "
                "bin) predicted from the virtual one\n",
                f.bin_width_deg);
    std::printf("%-12s %5s %14s %14s %10s %10s %8s %7s %9s\n", "person", "bins", "without (cm)",
                "with (cm)", "reduction", "KDE h (m)", "GP l (m)", "alpha", "noise sd");
    for (const auto& p : ev.people)
      std::printf("%-12s %5d %14.1f %14.1f %9.0f%% %10.3f %8.2f %7.2f %9.3f\n", p.person.c_str(),
                  p.bins, p.mae_without_cm, p.mae_with_cm, 100 * p.reduction, p.bandwidth_m,
                  p.hyper.kernel.length_scale, p.hyper.kernel.alpha, std::sqrt(p.hyper.noise_variance));
    std::printf("mean MAE %.1f cm without, %.1f cm with the mapping; reduction per person %.0f%% .. "
                "%.0f%% (median %.0f%%)%s\n",
                ev.mean_without_cm, ev.mean_with_cm, 100 * ev.min_reduction, 100 * ev.max_reduction,
                100 * ev.median_reduction,
                ev.people_skipped > 0
                    ? (" ; " + std::to_string(ev.people_skipped) +
                       " people without stops in both conditions skipped").c_str()
                    : "");
  } catch (const pm::MappingError& e) {
    std::fprintf(stderr, "mapping eval: %s\n", e.what());
    return 1;
  }
  return 0;
}

const CommandRegistrar kRegistrar([](CLI::App& root) {
  auto f = std::make_shared<MappingFlags>();
  auto* cmd = root.add_subcommand(
      "mapping", "virtual -> physical stop-distance mapping (KDE modes, Gaussian process)");
  cmd->require_subcommand(1);
  const auto common = [f](CLI::App* c) {
    c->add_option("--store", f->store, "preference store (SQLite)")->capture_default_str();
    c->add_flag("--no-outlier-removal", f->no_outlier_removal,
                "keep the stops the Isolation Forest would remove");
    c->add_option("--min-stops", f->min_stops_per_bin,
                  "stops per bearing bin and condition for an estimate")->capture_default_str();
    c->add_option("--bin-width", f->bin_width_deg, "bearing bin width, deg")->capture_default_str();
  };
  auto* fit = cmd->add_subcommand("fit", "fit the mapping on every person with both conditions");
  common(fit);
  fit->add_option("--out", f->out, "mapping file (JSON)")->capture_default_str();
  fit->callback([f] { exit_code() = run_fit(*f); });
  auto* eval = cmd->add_subcommand("eval", "leave-one-person-out: error without and with the mapping");
  common(eval);
  eval->callback([f] { exit_code() = run_eval(*f); });
});

}  // namespace
}  // namespace proxbase::app

// Experiment program (not a test): measures the comfort-distance error of fine-tuning choices
// that are not `proxbase study` flags. Two modes, options as key=value:
//
//   personalize_comfort_experiment dev   [key=value ...]   development population (default seed
//       101, not the reported study's): per person 18 RS training and 6 RS validation trials;
//       fine-tune (epoch / learning rate chosen on the validation trials); report the comfort-
//       distance error on 9 further RS trials of that population (signed and absolute, vs the
//       stops and vs the person's expected stop). Settings are chosen here, never on the study.
//   personalize_comfort_experiment outliers [key=value ...]   Isolation Forest settings on
//       simulated sessions: clean stops kept, planted gross outliers caught.
//   personalize_comfort_experiment study [key=value ...]   run_study (the reported figures) with
//       the same options; prints the summary JSON and the oracle floor (the person's expected
//       stop used as the prediction, scored against the test stops).
//
// Keys: people seed trials model socnav1 softness step min max near_weight near_width epochs
// lrs (comma list: the study's grid, chosen by validation MAE) inner_lrs (comma list:
// FineTuneOptions::learning_rates, chosen by select_by) select (mae|crossing) sord_width momentum batch weight_decay smooth tau
// contamination threshold no_outliers=1 out (report dir, study mode).
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "proxbase/hil_sim/simulated_person.hpp"
#include "proxbase/personalize/fine_tune.hpp"
#include "proxbase/personalize/isolation_forest.hpp"
#include "proxbase/personalize/labels.hpp"
#include "proxbase/personalize/offline_model.hpp"
#include "proxbase/personalize/samplers.hpp"
#include "proxbase/personalize/scenario.hpp"
#include "proxbase/personalize/stats.hpp"
#include "proxbase/hil_sim/study.hpp"
#include "proxbase/hil_sim/study_chart.hpp"
#include "proxbase/learn/socnav1.hpp"
#include "proxbase/proxemics/model_file.hpp"

namespace pp = proxbase::personalize;
namespace pr = proxbase::proxemics;
namespace pl = proxbase::learn;
namespace hs = proxbase::hil_sim;

namespace {

std::map<std::string, std::string> parse(int argc, char** argv) {
  std::map<std::string, std::string> kv;
  for (int i = 2; i < argc; ++i) {
    const std::string a = argv[i];
    const auto eq = a.find('=');
    if (eq == std::string::npos) {
      std::fprintf(stderr, "bad argument %s (want key=value)\n", a.c_str());
      std::exit(2);
    }
    kv[a.substr(0, eq)] = a.substr(eq + 1);
  }
  return kv;
}

std::vector<double> list(const std::string& s) {
  std::vector<double> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ',')) out.push_back(std::stod(item));
  return out;
}

proxbase::hil_sim::StudyOptions options_from(const std::map<std::string, std::string>& kv, std::uint64_t seed) {
  proxbase::hil_sim::StudyOptions o;
  o.seed = seed;
  auto num = [&](const char* k, auto& field) {
    if (kv.count(k)) field = static_cast<std::remove_reference_t<decltype(field)>>(std::stod(kv.at(k)));
  };
  num("people", o.people);
  num("seed", o.seed);
  num("trials", o.training_trials);
  num("softness", o.labels.softness_m);
  num("step", o.labels.step_m);
  num("min", o.labels.min_distance_m);
  num("max", o.labels.max_distance_m);
  num("near_weight", o.labels.near_weight);
  num("near_width", o.labels.near_width_m);
  num("epochs", o.fine_tune.epochs);
  num("sord_width", o.fine_tune.sord_width);
  num("momentum", o.fine_tune.momentum);
  num("batch", o.fine_tune.batch_size);
  num("weight_decay", o.fine_tune.weight_decay);
  num("trained_layers", o.fine_tune.trained_layers);
  num("smooth", o.comfort.smooth_half_window);
  num("tau", o.comfort.tau);
  if (kv.count("lrs")) o.learning_rates = list(kv.at("lrs"));
  if (kv.count("inner_lrs")) {  // the grid inside fine_tune_model (select_by decides)
    o.fine_tune.learning_rates = list(kv.at("inner_lrs"));
    o.learning_rates.clear();
  }
  if (kv.count("select"))
    o.fine_tune.select_by = kv.at("select") == "mae" ? pp::ValidationMetric::kScoreMae
                                                     : pp::ValidationMetric::kCrossing;
  if (kv.count("contamination")) o.outliers.forest.contamination = std::stod(kv.at("contamination"));
  if (kv.count("threshold")) o.outliers.forest.score_threshold = std::stod(kv.at("threshold"));
  if (kv.count("no_outliers")) o.remove_outliers = false;
  return o;
}

struct Trial {
  double bearing, stop, expected;
  bool outlier = false;
};

std::vector<Trial> run_trials(hs::VirtualUser& user, const hs::PersonProfile& p,
                              const std::vector<double>& bearings, const proxbase::hil_sim::StudyOptions& o) {
  std::vector<Trial> out;
  for (double b : bearings) {
    const auto r = hs::simulate_approach(user, b, o.approach);
    if (r.stopped_by_person)
      out.push_back({b, r.stop_distance_m, proxbase::hil_sim::expected_stop_distance_m(p, b, o.approach)});
  }
  return out;
}

std::vector<pp::LabelledExample> labels_of(const std::vector<Trial>& trials,
                                           const proxbase::hil_sim::StudyOptions& o) {
  std::vector<pp::LabelledExample> out;
  std::int64_t id = 0;
  for (const auto& t : trials) {
    ++id;
    if (t.outlier) continue;
    auto e = pp::labels_from_stop(o.room, t.bearing, t.stop, o.labels, id);
    out.insert(out.end(), e.begin(), e.end());
  }
  return out;
}

void flag(std::vector<Trial>& a, std::vector<Trial>& b, const proxbase::hil_sim::StudyOptions& o, int id) {
  if (!o.remove_outliers) return;
  std::vector<double> bearings, d;
  for (auto* set : {&a, &b})
    for (auto& t : *set) {
      bearings.push_back(t.bearing);
      d.push_back(t.stop);
    }
  auto opts = o.outliers;
  opts.forest.seed ^= static_cast<std::uint64_t>(id) * 7919u;
  const auto flags = pp::flag_outlier_stops(bearings, d, opts);
  std::size_t i = 0;
  for (auto* set : {&a, &b})
    for (auto& t : *set) t.outlier = flags[i++];
}

int dev(const pr::ModelData& general, const proxbase::hil_sim::StudyOptions& o) {
  const auto population = hs::draw_population(o.people, o.seed, o.population);
  std::vector<double> abs_expected, abs_stop, signed_expected, val_mae, lr_won, seconds;
  std::vector<double> abs_expected_general, train_cross, general_train_cross, near_signed,
      near_abs;
  for (const auto& profile : population) {
    const std::uint64_t s = o.seed * 1000003u + static_cast<std::uint64_t>(profile.id) * 101u;
    hs::VirtualUser user(profile, s);
    pp::RandomSampler train_sampler(o.range, s + 3), val_sampler(o.range, s + 1);
    auto val = run_trials(user, profile, val_sampler.next_batch(o.validation_trials), o);
    auto train = run_trials(user, profile, train_sampler.next_batch(o.training_trials), o);
    pp::RandomSampler held_sampler(o.range, s + 2);
    const auto held = run_trials(user, profile, held_sampler.next_batch(o.test_trials), o);
    flag(train, val, o, profile.id);
    const auto ft = pp::fine_tune_selecting_learning_rate(general, labels_of(train, o),
                                                          labels_of(val, o), o.fine_tune,
                                                          o.learning_rates);
    const pp::OfflineModel m(ft.model), g(general);
    {
      const auto tl = labels_of(train, o);
      std::vector<pr::FeatureVector> f;
      for (const auto& e : tl) f.push_back(e.features);
      train_cross.push_back(pp::mean_crossing_error_cm(m.scores(f), tl));
      general_train_cross.push_back(pp::mean_crossing_error_cm(g.scores(f), tl));
    }
    double ae = 0, as = 0, se = 0, ag = 0, near_se = 0, near_ae = 0;
    for (const auto& t : held) {
      const double c = pp::comfort_distance(m, o.room, t.bearing, o.comfort);
      {  // diagnostic: walking OUT from the near end instead (blind to dips farther out)
        std::vector<pr::FeatureVector> f;
        std::vector<double> ds;
        for (double d = o.comfort.near_m; d <= o.comfort.far_m + 1e-9; d += o.comfort.step_m) {
          pr::FeatureVector x{};
          if (pr::compute_features(pp::scene_on_ray(o.room, t.bearing, d), x) !=
              pr::FeatureStatus::kOk)
            continue;
          f.push_back(x);
          ds.push_back(d);
        }
        const auto sc = m.scores(f);
        double cn = ds.back();
        for (std::size_t i = 0; i < sc.size(); ++i)
          if (sc[i] >= o.comfort.tau) {
            cn = ds[i];
            break;
          }
        near_se += cn - t.expected;
        near_ae += std::abs(cn - t.expected);
      }
      ae += std::abs(c - t.expected);
      as += std::abs(c - t.stop);
      se += c - t.expected;
      ag += std::abs(pp::comfort_distance(g, o.room, t.bearing, o.comfort) - t.expected);
    }
    const double n = static_cast<double>(held.size());
    abs_expected.push_back(100 * ae / n);
    abs_stop.push_back(100 * as / n);
    signed_expected.push_back(100 * se / n);
    near_signed.push_back(100 * near_se / n);
    near_abs.push_back(100 * near_ae / n);
    abs_expected_general.push_back(100 * ag / n);
    val_mae.push_back(ft.report.validation_mae_after);
    lr_won.push_back(ft.report.learning_rate);
    seconds.push_back(ft.report.seconds);
  }
  std::printf("{\"mode\":\"dev\",\"people\":%d,\"seed\":%llu,"
              "\"held_cm_vs_expected_median\":%.2f,\"held_cm_vs_expected_mean\":%.2f,"
              "\"held_cm_vs_stops_median\":%.2f,\"held_signed_cm_mean\":%.2f,"
              "\"general_held_cm_vs_expected_median\":%.2f,\"val_mae_mean\":%.2f,"
              "\"lr_median\":%.3g,\"seconds_max\":%.2f,\"train_crossing_cm_median\":%.2f,"
              "\"general_train_crossing_cm_median\":%.2f,\"walk_out_signed_cm_mean\":%.2f,"
              "\"walk_out_cm_vs_expected_median\":%.2f}\n",
              o.people, static_cast<unsigned long long>(o.seed), pp::median(abs_expected),
              pp::mean(abs_expected), pp::median(abs_stop), pp::mean(signed_expected),
              pp::median(abs_expected_general), pp::mean(val_mae), pp::median(lr_won),
              *std::max_element(seconds.begin(), seconds.end()), pp::median(train_cross),
              pp::median(general_train_cross), pp::mean(near_signed), pp::median(near_abs));
  return 0;
}

// Outlier removal on simulated sessions (51 stops per person at RS bearings, as the study's
// total): clean stops kept, planted gross outliers (|stop - expected stop| > 25 cm) caught.
int outliers(const proxbase::hil_sim::StudyOptions& o) {
  const auto population = hs::draw_population(o.people, o.seed, o.population);
  int clean = 0, clean_kept = 0, gross = 0, gross_caught = 0, flagged = 0, flagged_gross = 0;
  for (const auto& profile : population) {
    const std::uint64_t s = o.seed * 1000003u + static_cast<std::uint64_t>(profile.id) * 101u;
    hs::VirtualUser user(profile, s);
    pp::RandomSampler sampler(o.range, s + 7);
    std::vector<double> b, d;
    std::vector<int> kind;  // 0 clean, 1 planted but harmless, 2 planted gross
    for (double bearing : sampler.next_batch(51)) {
      const auto r = hs::simulate_approach(user, bearing, o.approach);
      if (!r.stopped_by_person) continue;
      b.push_back(bearing);
      d.push_back(r.stop_distance_m);
      const double off =
          std::abs(r.stop_distance_m - proxbase::hil_sim::expected_stop_distance_m(profile, bearing, o.approach));
      kind.push_back(user.outlier_trial() ? (off > 0.25 ? 2 : 1) : 0);
    }
    auto opts = o.outliers;
    opts.forest.seed ^= static_cast<std::uint64_t>(profile.id) * 7919u;
    const auto flags = pp::flag_outlier_stops(b, d, opts);
    for (std::size_t i = 0; i < flags.size(); ++i) {
      clean += kind[i] == 0;
      clean_kept += kind[i] == 0 && !flags[i];
      gross += kind[i] == 2;
      gross_caught += kind[i] == 2 && flags[i];
      flagged += flags[i];
      flagged_gross += flags[i] && kind[i] == 2;
    }
  }
  std::printf("{\"mode\":\"outliers\",\"clean_kept\":%.3f,\"gross_recall\":%.3f,"
              "\"precision_gross\":%.3f,\"clean\":%d,\"gross\":%d,\"flagged\":%d}\n",
              static_cast<double>(clean_kept) / clean, static_cast<double>(gross_caught) / gross,
              flagged ? static_cast<double>(flagged_gross) / flagged : 0.0, clean, gross, flagged);
  return 0;
}

int study(const pr::ModelData& general, const std::vector<pr::FeatureVector>& domain,
          const proxbase::hil_sim::StudyOptions& o, const std::string& out) {
  const auto r = proxbase::hil_sim::run_study(general, domain, o);
  std::vector<double> floor_cm;
  for (const auto& p : r.people) {
    double sum = 0;
    for (const auto& t : p.test)
      sum += 100 * std::abs(proxbase::hil_sim::expected_stop_distance_m(p.profile, t.bearing_rad, o.approach) -
                            t.stop_distance_m);
    floor_cm.push_back(sum / static_cast<double>(std::max<std::size_t>(p.test.size(), 1)));
  }
  int removed = 0, planted = 0;
  for (const auto& p : r.people) {
    removed += p.outliers_removed;
    planted += p.planted_outliers;
  }
  std::printf("%s\n{\"oracle_floor_cm_vs_test_stops_median\":%.2f,\"outliers_removed\":%d,"
              "\"planted_outliers\":%d}\n",
              proxbase::hil_sim::summary_json(r).c_str(), pp::median(floor_cm), removed, planted);
  if (!out.empty()) {
    proxbase::hil_sim::write_study_report(r, out);
    proxbase::hil_sim::write_study_chart(r, out);
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2 || (std::string(argv[1]) != "dev" && std::string(argv[1]) != "study" &&
                    std::string(argv[1]) != "outliers")) {
    std::fprintf(stderr, "usage: %s dev|study|outliers [key=value ...]\n", argv[0]);
    return 2;
  }
  const std::string mode = argv[1];
  const auto kv = parse(argc, argv);
  const auto o = options_from(kv, mode == "study" ? 1 : 101);
  if (mode == "outliers") return outliers(o);
  const std::string model_path = kv.count("model") ? kv.at("model")
                                                   : std::string(PROXBASE_SOURCE_DIR) +
                                                         "/models/default.pxbm";
  const auto general = pr::load_model_file(model_path);
  if (mode == "dev") return dev(general, o);
  const auto dataset =
      pl::load_socnav1(pl::resolve_socnav1_dir(kv.count("socnav1") ? kv.at("socnav1") : ""));
  std::vector<pr::FeatureVector> domain;
  for (const auto& item : dataset.dev) domain.push_back(pl::item_features(item));
  return study(general, domain, o, kv.count("out") ? kv.at("out") : "");
}

// proxbase person list | export ID | forget ID: a person's data under their control.
//   list    everyone in the store: trials, sessions, SUS answers, models, whether an own model is
//           installed for the daemon (<people>/<id>/model.pxbm).
//   export  everything recorded about one person: <out>/<id>.json (person, sessions, trials with
//           answers and conditions, SUS, model versions) and <out>/<id>_trials.csv (one row per
//           trial, for a spreadsheet).
//   forget  removes all of it: the store's rows (secure delete, WAL truncated), the model files
//           its versions name and the person's model folder; prints what was removed.
//   check   opens the store (migrating it to this version's schema: the package's postinst runs
//           this on upgrade) and runs SQLite's integrity check; exit 0, or 2 naming the problems.
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "command_registry.hpp"
#include "proxbase/common/install_paths.hpp"
#include "proxbase/personalize/preference_store.hpp"

namespace proxbase::app {
namespace {

namespace fs = std::filesystem;
namespace pp = personalize;

struct PersonFlags {
  std::string store = install::paths().store().string();
  std::string people = install::paths().people_dir().string();
  std::string id;
  std::string out = ".";
};

nlohmann::json trial_json(const pp::TrialRecord& t) {
  nlohmann::json j = {{"id", t.id},
                      {"session_id", t.session_id},
                      {"trial_index", t.trial_index},
                      {"condition", pp::to_string(t.condition)},
                      {"bearing_rad", t.bearing_rad},
                      {"start_distance_m", t.start_distance_m},
                      {"speed_mps", t.speed_mps},
                      {"stop_source", pp::to_string(t.stop_source)},
                      {"answer", t.answer},
                      {"started_at_ns", t.started_at_ns},
                      {"stopped_at_ns", t.stopped_at_ns},
                      {"recorded_at_ns", t.recorded_at_ns}};
  j["stop_distance_m"] = t.stop_distance_m ? nlohmann::json(*t.stop_distance_m) : nlohmann::json();
  j["predicted_comfort_m"] =
      t.predicted_comfort_m ? nlohmann::json(*t.predicted_comfort_m) : nlohmann::json();
  j["model_version"] = t.model_version ? nlohmann::json(*t.model_version) : nlohmann::json();
  auto optional_number = [](const std::optional<double>& v) {
    return v ? nlohmann::json(*v) : nlohmann::json();
  };
  j["press_distance_m"] = optional_number(t.press_distance_m);
  j["trigger_distance_m"] = optional_number(t.trigger_distance_m);
  j["press_speed_mps"] = optional_number(t.press_speed_mps);
  j["link_latency_s"] = optional_number(t.link_latency_s);
  j["stop_sender"] = t.stop_sender;
  j["censoring"] = pp::to_string(t.censoring);
  j["features"] = t.features;
  j["scenario"] = nlohmann::json::parse(t.scenario_json, nullptr, false);
  return j;
}

std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

template <class T>
std::string opt(const std::optional<T>& v) {
  return v ? std::to_string(*v) : std::string();
}

int run_list(const PersonFlags& f) {
  pp::PreferenceStore store(f.store);
  std::printf("%-20s %-20s %8s %6s %4s %6s  %s\n", "id", "name", "sessions", "trials", "SUS",
              "models", "own model");
  for (const auto& p : store.persons()) {
    const auto own = install::person_model(f.people, p.external_id);
    std::error_code ec;
    std::printf("%-20s %-20s %8zu %6zu %4zu %6zu  %s\n", p.external_id.c_str(),
                p.display_name.c_str(), store.sessions_for_person(p.id).size(),
                store.trials_for_person(p.id).size(), store.sus_for_person(p.id).size(),
                store.model_versions_for_person(p.id).size(),
                own && fs::is_regular_file(*own, ec) ? own->c_str() : "-");
  }
  return 0;
}

// The person the command names, or nothing after saying so.
std::optional<pp::PersonRecord> named_person(const pp::PreferenceStore& store, const PersonFlags& f,
                                             const char* verb) {
  auto person = store.find_person(f.id);
  if (!person) std::fprintf(stderr, "person %s: no person '%s' in %s\n", verb, f.id.c_str(), f.store.c_str());
  return person;
}

int run_export(const PersonFlags& f) {
  pp::PreferenceStore store(f.store);
  const auto person = named_person(store, f, "export");
  if (!person) return 2;
  nlohmann::json j;
  j["person"] = {{"id", person->external_id},
                 {"name", person->display_name},
                 {"created_at_ns", person->created_at_ns}};
  j["sessions"] = nlohmann::json::array();
  for (const auto& s : store.sessions_for_person(person->id)) {
    j["sessions"].push_back({{"id", s.id},
                             {"sampler", s.sampler},
                             {"planned_trials", s.planned_trials},
                             {"room", nlohmann::json::parse(s.room_json, nullptr, false)},
                             {"started_at_ns", s.started_at_ns},
                             {"ended_at_ns", s.ended_at_ns ? nlohmann::json(*s.ended_at_ns) : nlohmann::json()},
                             {"end_reason", s.end_reason}});
  }
  const auto trials = store.trials_for_person(person->id);
  j["trials"] = nlohmann::json::array();
  for (const auto& t : trials) j["trials"].push_back(trial_json(t));
  j["sus"] = nlohmann::json::array();
  for (const auto& s : store.sus_for_person(person->id)) {
    j["sus"].push_back({{"id", s.id}, {"answers", s.answers}, {"score", s.score},
                        {"recorded_at_ns", s.recorded_at_ns}});
  }
  j["reaction_tests"] = nlohmann::json::array();
  for (const auto& r : store.reaction_tests_for_person(person->id)) {
    j["reaction_tests"].push_back({{"id", r.id}, {"taps_s", r.taps_s}, {"kept", r.kept},
                                   {"reaction_time_s", r.reaction_time_s},
                                   {"recorded_at_ns", r.recorded_at_ns}});
  }
  j["model_versions"] = nlohmann::json::array();
  for (const auto& m : store.model_versions_for_person(person->id)) {
    j["model_versions"].push_back({{"id", m.id},
                                   {"model_version_id", m.model_version_id},
                                   {"file", m.file_path},
                                   {"sha256", m.file_sha256},
                                   {"metrics", nlohmann::json::parse(m.metrics_json, nullptr, false)},
                                   {"training_trials", m.training_trial_ids},
                                   {"validation_trials", m.validation_trial_ids},
                                   {"outlier_trials", m.outlier_trial_ids},
                                   {"created_at_ns", m.created_at_ns}});
  }
  fs::create_directories(f.out);
  const fs::path json_path = fs::path(f.out) / (f.id + ".json");
  const fs::path csv_path = fs::path(f.out) / (f.id + "_trials.csv");
  {
    std::ofstream out(json_path);
    out << j.dump(2) << "\n";
    if (!out) throw std::runtime_error("cannot write " + json_path.string());
  }
  {
    std::ofstream out(csv_path);
    out << "trial_id,session_id,trial_index,condition,bearing_rad,start_distance_m,speed_mps,"
           "stop_distance_m,stop_source,answer,predicted_comfort_m,model_version,started_at_ns,"
           "stopped_at_ns,press_distance_m,trigger_distance_m,press_speed_mps,link_latency_s,"
           "stop_sender,censoring\n";
    for (const auto& t : trials) {
      out << t.id << ',' << t.session_id << ',' << t.trial_index << ',' << pp::to_string(t.condition)
          << ',' << t.bearing_rad << ',' << t.start_distance_m << ',' << t.speed_mps << ','
          << opt(t.stop_distance_m) << ',' << pp::to_string(t.stop_source) << ','
          << csv_field(t.answer) << ',' << opt(t.predicted_comfort_m) << ','
          << opt(t.model_version) << ',' << t.started_at_ns << ',' << t.stopped_at_ns << ','
          << opt(t.press_distance_m) << ',' << opt(t.trigger_distance_m) << ','
          << opt(t.press_speed_mps) << ',' << opt(t.link_latency_s) << ','
          << csv_field(t.stop_sender) << ',' << pp::to_string(t.censoring) << '\n';
    }
    if (!out) throw std::runtime_error("cannot write " + csv_path.string());
  }
  std::printf("person export %s: %zu trials, %zu sessions -> %s, %s\n", f.id.c_str(), trials.size(),
              j["sessions"].size(), json_path.c_str(), csv_path.c_str());
  return 0;
}

int run_forget(const PersonFlags& f) {
  pp::PreferenceStore store(f.store);
  const auto person = named_person(store, f, "forget");
  if (!person) return 2;
  const auto r = store.forget_person(person->id);
  std::printf("person forget %s: removed from %s: %lld sessions, %lld trials (with their answers), "
              "%lld SUS responses, %lld model versions\n",
              f.id.c_str(), f.store.c_str(), static_cast<long long>(r.sessions),
              static_cast<long long>(r.trials), static_cast<long long>(r.sus_responses),
              static_cast<long long>(r.model_versions));
  std::error_code ec;
  for (const auto& file : r.model_files) {
    if (fs::remove(file, ec)) std::printf("person forget %s: removed %s\n", f.id.c_str(), file.c_str());
  }
  if (const auto own = install::person_model(f.people, f.id)) {
    const fs::path folder = own->parent_path();
    if (fs::exists(folder, ec)) {
      fs::remove_all(folder, ec);
      if (ec) {
        std::fprintf(stderr, "person forget %s: could not remove %s: %s\n", f.id.c_str(),
                     folder.c_str(), ec.message().c_str());
        return 1;
      }
      std::printf("person forget %s: removed their model folder %s (the daemon answers for them "
                  "with the general model)\n", f.id.c_str(), folder.c_str());
    }
  }
  return 0;
}

int run_check(const PersonFlags& f) {
  pp::PreferenceStore store(f.store);
  const int was = store.opened_at_version();
  if (was != 0 && was != store.schema_version()) {
    std::printf("person check: %s: migrated schema v%d -> v%d (each step in its own transaction; "
                "every row kept)\n", f.store.c_str(), was, store.schema_version());
  }
  const auto problems = store.integrity_problems();
  for (const auto& p : problems) std::fprintf(stderr, "person check: %s: %s\n", f.store.c_str(), p.c_str());
  if (!problems.empty()) return 2;
  std::printf("person check: %s: schema v%d, integrity ok, %zu people\n", f.store.c_str(),
              store.schema_version(), store.persons().size());
  return 0;
}

const CommandRegistrar registrar([](CLI::App& root) {
  auto f = std::make_shared<PersonFlags>();
  auto* cmd = root.add_subcommand("person", "a person's data: list, export, forget (and the store's check)");
  cmd->require_subcommand(1);
  cmd->fallthrough();  // `person forget ID --store DB` as well as `person --store DB forget ID`
  cmd->add_option("--store", f->store, "preference store (SQLite)")->capture_default_str();
  cmd->add_option("--people-dir", f->people, "per-person models (model.people_dir)")->capture_default_str();
  auto* list = cmd->add_subcommand("list", "everyone in the store");
  list->callback([f] { exit_code() = run_list(*f); });
  auto* exp = cmd->add_subcommand("export", "write one person's data as JSON and CSV");
  exp->add_option("id", f->id, "person id")->required();
  exp->add_option("--out", f->out, "folder to write <id>.json and <id>_trials.csv into")->capture_default_str();
  exp->callback([f] { exit_code() = run_export(*f); });
  auto* forget = cmd->add_subcommand("forget", "remove everything recorded about one person");
  forget->add_option("id", f->id, "person id")->required();
  forget->callback([f] { exit_code() = run_forget(*f); });
  auto* check = cmd->add_subcommand("check", "migrate the store to this version and check its integrity");
  check->callback([f] { exit_code() = run_check(*f); });
});

}  // namespace
}  // namespace proxbase::app

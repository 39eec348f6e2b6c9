#include "proxbase/hil_sim/hil_study.hpp"

#include <algorithm>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <map>
#include <numbers>
#include <optional>
#include <stdexcept>
#include <thread>

#include <proxbase/personalize/personalize.hpp>
#include <proxbase/personalize/preference_store.hpp>
#include <proxbase/personalize/questions.hpp>
#include <proxbase/personalize/scenario.hpp>
#include <proxbase/session/session.hpp>
#include <proxbase/proxemics/model_file.hpp>

namespace proxbase::hil_sim {

std::vector<WorldPoint> room_in_person_frame(const proxemics::Scene& scene) {
  const double yaw0 = std::numbers::pi / 2 - scene.person_orientation;  // REP-103 yaw of the person
  const double c = std::cos(yaw0), s = std::sin(yaw0);
  std::vector<WorldPoint> out;
  for (int i = 0; i < scene.room.count; ++i) {
    const auto& v = scene.room.vertices[static_cast<std::size_t>(i)];
    const double x = v.x - scene.person.x, y = -(v.y - scene.person.y);  // scene -> REP-103
    out.push_back({c * x + s * y, -s * x + c * y});
  }
  return out;
}

namespace {

namespace pp = personalize;
namespace pr = proxemics;
using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

// The bearings the study chose, one session's worth, in order (the study retrains ATL itself
// after each batch, so observe() has nothing to do).
class FixedBearings final : public pp::BearingSampler {
 public:
  FixedBearings(std::string name, std::vector<double> bearings)
      : name_(std::move(name)), bearings_(std::move(bearings)) {}
  std::string name() const override { return name_; }
  std::vector<double> next_batch(int n) override {
    std::vector<double> out;
    for (int i = 0; i < n && !bearings_.empty(); ++i) {
      out.push_back(bearings_[std::min(next_, bearings_.size() - 1)]);
      ++next_;
    }
    return out;
  }
  void observe(const std::vector<pp::LabelledTrial>&) override {}

 private:
  std::string name_;
  std::vector<double> bearings_;
  std::size_t next_ = 0;
};

class HilStudySource final : public StudyTrialSource {
 public:
  HilStudySource(HilRig& rig, pp::PreferenceStore& store, std::vector<pp::DialogueItem> questions,
                 const StudyOptions& o, const HilStudyOptions& h, std::filesystem::path models,
                 std::filesystem::path daemon_model, std::uint32_t general_version)
      : rig_(rig),
        store_(store),
        questions_(std::move(questions)),
        o_(o),
        h_(h),
        models_(std::move(models)),
        daemon_model_(std::move(daemon_model)),
        general_version_(general_version),
        room_(room_in_person_frame(o.room)) {}

  std::string mode() const override { return "hil"; }

  void begin_person(const PersonProfile& profile, std::uint64_t seed) override {
    user_.emplace(profile, seed);
    person_ = "study-s" + std::to_string(o_.seed) + "-p" + std::to_string(profile.id);
    sessions_.clear();
    stats_ = {};
    begun_ = Clock::now();
    std::printf("study: person %d (%s): front %.2f m, side %.2f m, asymmetry %+.2f m, "
                "reaction %.2f s\n",
                profile.id, person_.c_str(), profile.front_m, profile.side_m, profile.asymmetry_m,
                profile.reaction_delay_mean_s);
    std::fflush(stdout);
  }

  std::vector<SimTrial> run_trials(const std::vector<double>& bearings,
                                       StudySet set) override {
    if (bearings.empty()) return {};
    const bool atl = set == StudySet::kAtlTraining;
    std::vector<bool> planted(bearings.size(), false);
    proxbase::session::SessionOptions so;
    so.person = person_;
    so.trials = static_cast<int>(bearings.size());
    so.start_distance_m = h_.start_distance_m;
    so.speed_mps = h_.speed_mps;
    so.min_distance_m = h_.min_distance_m;
    so.slow_zone_m = o_.slow_zone_m;
    so.slow_speed_mps = o_.slow_speed_mps;
    so.stop_timeout = h_.stop_timeout;
    so.answer_timeout = h_.answer_timeout;
    so.source = "study";
    so.seed = o_.seed;
    so.before_approach = [&](int i, double bearing, double start_m) {
      DaemonLink& link = rig_.link();
      link.discard_events();  // run_session has its own StopEvent reader
      rig_.release_late_stop(true);
      link.drain();
      if (link.state().mode == proxbase_msgs_msg_dds__BaseState_Constants_MODE_FAULT ||
          (link.state().stop_latched &&
           link.state().stop_reason != static_cast<std::uint8_t>(comms::msg::StopReason::kUserStop))) {
        // A fault after the trial had ended (a watchdog in a starved guest): as after a faulted
        // trial, Reset until the base is ready.
        std::printf("study: base fault between trials (%s): Reset\n",
                    stop_reason_text(link.state().stop_reason));
        ++stats_.base_faults;
        if (!recover()) return false;
      }
      user_->begin_trial(bearing);
      planted[offset_ + static_cast<std::size_t>(i)] = user_->outlier_trial();
      // Scene bearings are the IDL's negated (session.hpp).
      if (!rig_.place_person_ahead(-bearing, start_m, room_)) {
        std::fprintf(stderr, "study: no base pose from the simulator\n");
        return false;
      }
      if (!link.wait_person_at(start_m, 0.05, h_.ready_timeout)) {
        std::fprintf(stderr,
                     "study: the base is not ready for the next trial (mode %d, latched %d, "
                     "person distance %.3f m, stop reason %s)\n",
                     link.state().mode, link.state().stop_latched, link.state().person_distance,
                     stop_reason_text(link.state().stop_reason));
        return false;
      }
      return true;
    };
    so.approach_sent = [&](int) { rig_.person().arm(&*user_); };
    const auto progress = [&](const proxbase::session::SessionTrialReport& r) {
      rig_.end_trial(r.source == pp::StopSource::kPerson);
      const auto [gap, query] = rig_.person().take_max_gaps();
      if (!h_.progress) return;
      std::printf("  %-12s %2zu/%zu  bearing %+6.1f deg  %-11s", to_string(set),
                  offset_ + static_cast<std::size_t>(r.index) + 1, bearings.size(), pp::rad_to_deg(r.bearing_rad), pp::to_string(r.source));
      if (r.stop_distance_m) {
        std::printf(" at %.3f m", *r.stop_distance_m);
      }
      std::printf("  travel %.2f s, trial %.2f s%s\n", r.travel_s, r.trial_s,
                  planted[offset_ + static_cast<std::size_t>(r.index)] ? "  (planted outlier)" : "");
      if (r.source == pp::StopSource::kAborted) {
        std::printf("  (person thread: longest pose gap %.3f s, longest simulator query %.3f s)\n",
                    gap, query);
      }
      std::fflush(stdout);
    };
    // A base fault (a watchdog under a starved UML guest: drive heartbeat, pose age) ends a
    // session; as an operator would, the study resets the base and runs the rest of the set in
    // a new session, the faulted trial's bearing again (the faulted trial stays recorded as
    // "aborted"). Bounded: kMaxFaults per set.
    constexpr int kMaxFaults = 5;
    std::vector<proxbase::session::SessionTrialReport> trials;
    std::vector<bool> trial_planted;
    std::size_t done = 0;
    int faults = 0;
    while (done < bearings.size()) {
      FixedBearings sampler(atl ? "atl" : "rs",
                            std::vector<double>(bearings.begin() + static_cast<std::ptrdiff_t>(done),
                                                bearings.end()));
      so.trials = static_cast<int>(bearings.size() - done);
      offset_ = done;
      const auto result = proxbase::session::run_session(rig_.dds(), store_, sampler, questions_, so, progress);
      rig_.person().disarm();
      sessions_[set].push_back(result.session_id);
      for (const auto& r : result.trials) {
        if (r.source == pp::StopSource::kAborted) continue;
        trials.push_back(r);
        trial_planted.push_back(planted[done + static_cast<std::size_t>(r.index)]);
      }
      done += result.trials.size();
      if (result.end_reason == "completed") break;
      if (result.end_reason != "base_fault" || ++faults > kMaxFaults) {
        throw std::runtime_error("study: the " + std::string(to_string(set)) + " session of " +
                                 person_ + " ended " + result.end_reason);
      }
      if (done > 0) --done;  // run the faulted trial's bearing again
      ++stats_.base_faults;
      std::printf("study: base fault (%s): Reset, then the rest of the set in a new session\n",
                  stop_reason_text(result.trials.empty() ? 0 : result.trials.back().stop_reason));
      std::fflush(stdout);
      if (!recover()) throw std::runtime_error("study: the base did not recover from a fault after Reset");
    }
    std::vector<SimTrial> out;
    for (std::size_t k = 0; k < trials.size(); ++k) {
      const auto& r = trials[k];
      ++stats_.approaches;
      if (r.travel_s > 0) {
        stats_.travel_s.push_back(r.travel_s);
        stats_.trial_overhead_s.push_back(r.trial_s - r.travel_s);
      }
      const bool floor_halt = r.censoring == pp::Censoring::kCloserThan;
      if ((r.source != pp::StopSource::kPerson && !floor_halt) || !r.stop_distance_m) continue;
      if (!floor_halt) ++stats_.person_stops;
      SimTrial t;
      t.bearing_rad = r.bearing_rad;
      t.stop_distance_m = *r.stop_distance_m;
      t.start_m = r.start_distance_m;
      t.speed_mps = h_.speed_mps;
      t.press_distance_m = r.press_distance_m;
      t.press_speed_mps = r.press_speed_mps.value_or(h_.speed_mps);
      t.censoring = r.censoring;
      t.preference_m = user_->profile().preferred_distance_m(r.bearing_rad);
      t.planted_outlier = trial_planted[k];
      t.trial_row = r.trial_row;
      t.scene = pp::scene_from_json(r.scenario_json);
      out.push_back(t);
    }
    return out;
  }

  void flag_outliers(PersonResult& r) override {
    const auto record = store_.find_person(person_);
    if (!record) return;
    const auto ids = pp::outlier_stop_ids(pp::person_stops(store_, record->id), options_for(r),
                                          r.reaction_time_s);
    for (auto* set : {&r.atl_train, &r.rs_train, &r.validation, &r.test}) {
      for (auto& t : *set) {
        t.outlier = std::find(ids.begin(), ids.end(), t.trial_row) != ids.end();
        r.outliers_removed += t.outlier ? 1 : 0;
      }
    }
  }

  pp::FineTuneResult fine_tune(const pr::ModelData& general, StudySet training,
                               const PersonResult& r) override {
    const bool atl = training == StudySet::kAtlTraining;
    pp::PersonalizeOptions po = options_for(r);
    po.training_sessions = sessions_[training];
    po.validation_sessions = sessions_[StudySet::kValidation];
    po.fine_tune.new_model_version_id = version_for(r.profile.id, atl);
    const auto file = models_ / (person_ + (atl ? "_ft_atl.pxbm" : "_ft_rs.pxbm"));
    auto p = pp::personalize_person(store_, person_, general, std::nullopt, file, po);
    (atl ? stats_.atl_model_row : stats_.rs_model_row) = p.model_version_row;
    std::printf("study: person %d FT-%s: %zu training / %zu validation stops, %zu outliers, "
                "lr %.0e, %.2f s, model version %u (row %lld)\n",
                r.profile.id, atl ? "ATL" : "RS", p.training_trial_ids.size(),
                p.validation_trial_ids.size(), p.outlier_trial_ids.size(), p.report.learning_rate,
                p.report.seconds, p.model.model_version_id,
                static_cast<long long>(p.model_version_row));
    std::fflush(stdout);
    return {std::move(p.model), p.report};
  }

  void end_person(PersonResult& r, const pp::FineTuneResult* atl,
                  const pp::FineTuneResult* rs) override {
    const pp::FineTuneResult* installed = atl != nullptr ? atl : rs;
    if (installed != nullptr) {
      // The daemon's model watcher hot-swaps the file at its model.path (written atomically).
      const auto t = Clock::now();
      pr::save_model_file(installed->model, daemon_model_);
      stats_.installed_model_version = installed->model.model_version_id;
      const bool seen = rig_.link().wait_model_version(stats_.installed_model_version, h_.swap_timeout);
      stats_.swap_seconds = seconds_since(t);
      stats_.daemon_model_version = rig_.link().model_version().value_or(0);
      std::printf("study: person %d: daemon %s model version %u (ComfortRadius reports %u) "
                  "%.2f s after the file was written\n",
                  r.profile.id, seen ? "hot-swapped to" : "did NOT report",
                  stats_.installed_model_version, stats_.daemon_model_version,
                  stats_.swap_seconds);
      if (!seen) {
        // Say why: the daemon's own words about its models (a refusal names the gate's probe).
        for (const auto& line : rig_.daemon_lines()) {
          if (line.find("model") != std::string::npos) std::printf("  [daemon] %s\n", line.c_str());
        }
      }
    }
    stats_.seconds = seconds_since(begun_);
    std::printf("study: person %d done in %.1f s: MAE general %.2f, FT-ATL %.2f, FT-RS %.2f\n",
                r.profile.id, stats_.seconds, r.general.mae, r.atl.mae, r.rs.mae);
    std::fflush(stdout);
    r.hil = stats_;
  }

 private:
  // A drive fault needs its fault-reset edge before the latch can go: Reset again until the
  // base is ready or ready_timeout has passed.
  bool recover() {
    const auto deadline = Clock::now() + h_.ready_timeout;
    while (Clock::now() < deadline) {
      rig_.person().reset();
      if (rig_.link().wait_ready(std::chrono::seconds(3))) return true;
    }
    return false;
  }

  pp::PersonalizeOptions options_for(const PersonResult& r) const {
    pp::PersonalizeOptions po;
    po.remove_outliers = o_.remove_outliers;
    po.outliers = person_outlier_options(o_, r.profile.id);
    po.labels = o_.labels;
    po.fine_tune = o_.fine_tune;
    po.learning_rates = o_.learning_rates;
    po.label_model.reaction_time_s = r.reaction_time_s;  // the study's task measured it
    po.reaction_time_from_store = false;
    po.correction = o_.correction;
    return po;
  }
  // Distinct per person and condition, never the general model's: the swap is visible.
  std::uint32_t version_for(int person, bool atl) const {
    return general_version_ + 1 + 2 * static_cast<std::uint32_t>(person) + (atl ? 0 : 1);
  }

  HilRig& rig_;
  pp::PreferenceStore& store_;
  std::vector<pp::DialogueItem> questions_;
  const StudyOptions& o_;
  const HilStudyOptions& h_;
  std::filesystem::path models_, daemon_model_;
  std::uint32_t general_version_;
  std::vector<WorldPoint> room_;
  std::optional<VirtualUser> user_;
  std::size_t offset_ = 0;  // index in the set of the current session's first trial
  std::string person_;
  std::map<StudySet, std::vector<std::int64_t>> sessions_;
  HilPersonStats stats_;
  Clock::time_point begun_;
};

namespace fs = std::filesystem;

int run_with_store(const pr::ModelData& general,
                   const std::vector<pr::FeatureVector>& training_domain,
                   const StudyOptions& options, HilStudyOptions& h, const fs::path& db,
                   const fs::path& daemon_model, StudyResult& result);

}  // namespace

int run_hil_study(const pr::ModelData& general,
                  const std::vector<pr::FeatureVector>& training_domain,
                  const StudyOptions& options, HilStudyOptions h,
                  StudyResult& result) {
  fs::create_directories(h.out_dir / "models");
  const fs::path daemon_model = fs::absolute(h.out_dir / "models" / "daemon_model.pxbm");
  pr::save_model_file(general, daemon_model);  // the daemon starts on the general model
  // The default store is a scratch store of simulated people, kept in tmpfs while the rig runs
  // and copied to out_dir/study.db at the end: under User-Mode Linux every SQLite commit's fsync
  // on the host file system stalls the whole guest (daemon loop, drives) for up to a second,
  // which trips the drives' heartbeat watchdog. An explicit --db is used in place.
  const fs::path final_db = h.db.empty() ? h.out_dir / "study.db" : h.db;
  fs::path db = final_db;
  std::error_code ec;
  if (h.db.empty()) {
    if (fs::is_directory("/dev/shm", ec)) {
      db = fs::path("/dev/shm") / ("proxbase_study_" + std::to_string(::getpid()) + ".db");
    }
    for (const auto& p : {db, final_db})
      for (const char* suffix : {"", "-wal", "-shm"}) fs::remove(p.string() + suffix, ec);
  }
  const int rc = run_with_store(general, training_domain, options, h, db, daemon_model, result);
  if (db != final_db) {
    if (fs::exists(db, ec)) fs::copy_file(db, final_db, fs::copy_options::overwrite_existing, ec);
    if (ec) std::fprintf(stderr, "study: cannot copy the store to %s: %s\n", final_db.c_str(),
                         ec.message().c_str());
    for (const char* suffix : {"", "-wal", "-shm"}) fs::remove(db.string() + suffix, ec);
  }
  return rc;
}

namespace {

int run_with_store(const pr::ModelData& general,
                   const std::vector<pr::FeatureVector>& training_domain,
                   const StudyOptions& options, HilStudyOptions& h, const fs::path& db,
                   const fs::path& daemon_model, StudyResult& result) {
  h.rig.model_path = daemon_model.string();
  h.rig.answer_prompts = true;
  h.rig.out_dir = h.out_dir.string();
  h.rig.log_prefix = "study";
  const auto tolerant = starved_guest_overrides();
  h.rig.daemon_overrides.insert(h.rig.daemon_overrides.begin(), tolerant.begin(), tolerant.end());
  h.speed_mps = options.approach.speed_mps;
  h.min_distance_m = options.approach.min_m;  // as in-process: the same trials end the same way

  pp::PreferenceStore store(db);
  auto questions = pp::load_question_set(h.questions);
  HilRig rig(h.rig);
  if (const int rc = rig.start(); rc != 0) return rc;
  if (!rig.warm_up(h.start_distance_m, room_in_person_frame(options.room), h.ready_timeout) ||
      !rig.link().wait_model_version(general.model_version_id, h.swap_timeout)) {
    std::fprintf(stderr, "study: the daemon reports no comfort radius for the placed person\n");
    return 4;
  }
  std::printf("study: HIL rig up (DDS domain %u); store %s (while running); the daemon watches %s\n",
              rig.domain(), db.c_str(), daemon_model.c_str());
  std::fflush(stdout);
  HilStudySource source(rig, store, std::move(questions), options, h, h.out_dir / "models",
                        daemon_model, general.model_version_id);
  try {
    result = run_study(general, training_domain, options, source);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "study: %s\n", e.what());
    const auto lines = rig.daemon_lines();
    for (std::size_t i = lines.size() > 40 ? lines.size() - 40 : 0; i < lines.size(); ++i)
      std::fprintf(stderr, "  [daemon] %s\n", lines[i].c_str());
    return 5;
  }
  rig.stop();
  return 0;
}

}  // namespace
}  // namespace proxbase::hil_sim

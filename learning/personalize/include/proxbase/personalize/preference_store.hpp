// Durable per-person preference store (docs/design.md §6): persons, preference sessions, approach trials
// (the stop events), and the model versions fine-tuned from them. SQLite3 C API, WAL journal,
// foreign keys ON, synchronous=FULL.
//
// Durability contract: when record_trial() returns, the trial is committed and fsync'ed to the
// WAL; a SIGKILL (or a power cut) after that loses nothing. Why FULL and not NORMAL: in WAL mode
// NORMAL already survives a process crash, but a power loss may roll back the last commits, and
// a battery-powered robot does lose power. A session records a few trials per minute, so the
// extra fsync per commit (~ms) is free. Readers (another process, the sqlite3 CLI) never block the
// writer and see every committed trial (WAL snapshot isolation).
//
// Schema versions live in PRAGMA user_version; migrations run in order on open, each in its own
// transaction, so an interrupted migration leaves the previous version intact.
// Not thread-safe: one PreferenceStore per thread (open several on the same file if needed).
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "proxbase/personalize/labels.hpp"
#include "proxbase/proxemics/features.hpp"

struct sqlite3;

namespace proxbase::personalize {

inline constexpr int kSchemaVersion = 6;

class StoreError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// What ended an approach. Only kPerson is a preference label; the rest are recorded as such so
// a comfort-distance halt or a timeout is never mistaken for the person's choice.
enum class StopSource { kPerson, kComfortHalt, kTimeout, kOperator, kAborted };
const char* to_string(StopSource source) noexcept;
StopSource stop_source_from_string(const std::string& text);  // throws StoreError

// The study's two conditions: the base really drives (physical), or it stays still and the
// tablet shows a virtual robot approaching (virtual).
enum class Condition { kPhysical, kVirtual };
const char* to_string(Condition condition) noexcept;
Condition condition_from_string(const std::string& text);  // throws StoreError

// One reaction-time test of a person (the companion's task): every tap's reaction time, which
// of them were kept (reaction_time.hpp drops anticipations, lapses and outliers), and the
// person's reaction time from the kept ones.
struct ReactionTestRecord {
  std::int64_t id = 0;
  std::int64_t person_id = 0;
  std::vector<double> taps_s;
  std::vector<bool> kept;
  double reaction_time_s = 0;
  std::int64_t recorded_at_ns = 0;
};

// The System Usability Scale: ten statements answered 1 (strongly disagree) .. 5 (strongly
// agree), in Brooke's order (odd items positive, even items negative).
using SusAnswers = std::array<int, 10>;
// 0..100; throws StoreError naming the item when an answer is outside 1..5.
double sus_score(const SusAnswers& answers);

struct SusRecord {
  std::int64_t id = 0;
  std::int64_t person_id = 0;
  std::optional<std::int64_t> session_id;
  SusAnswers answers{};
  double score = 0;
  std::int64_t recorded_at_ns = 0;
};

struct PersonRecord {
  std::int64_t id = 0;
  std::string external_id;  // e.g. the --person argument; unique
  std::string display_name;
  std::int64_t created_at_ns = 0;  // wall clock, ns since the Unix epoch
};

struct SessionRecord {
  std::int64_t id = 0;
  std::int64_t person_id = 0;
  std::string sampler;  // "rs", "atl", ...
  int planned_trials = 0;
  std::string room_json;  // room polygon and person pose the session ran in
  std::int64_t started_at_ns = 0;
  std::optional<std::int64_t> ended_at_ns;
  std::string end_reason;  // "completed", "interrupted", ... ; empty while running
};

struct TrialRecord {
  std::int64_t id = 0;
  std::int64_t session_id = 0;
  int trial_index = 0;               // 0-based within the session
  double bearing_rad = 0;            // approach bearing relative to the person's facing
  double start_distance_m = 0;
  double speed_mps = 0;              // commanded approach speed
  std::optional<double> stop_distance_m;  // person-robot distance when halted (odometry)
  StopSource stop_source = StopSource::kPerson;
  std::string scenario_json;         // full scene at the stop (see scenario_json.hpp)
  proxemics::FeatureVector features{};  // the 14 features at the stop
  std::string answer;                // dialogue answer after the stop ("" = none / timeout)
  std::int64_t started_at_ns = 0;
  std::int64_t stopped_at_ns = 0;
  std::int64_t recorded_at_ns = 0;   // set by record_trial
  // The robot's model at the stop (StopEvent): its comfort distance along this bearing, m, and
  // its version; empty when there was no stop event or no prediction.
  std::optional<double> predicted_comfort_m;
  std::optional<std::uint32_t> model_version;
  Condition condition = Condition::kPhysical;
  // What happened at the person's press (v6; empty for older rows and for halts):
  std::optional<double> press_distance_m;    // when the Stop was pressed on the tablet: the
                                             // trigger distance + speed x link latency
  std::optional<double> trigger_distance_m;  // when the daemon took the Stop (StopEvent)
  std::optional<double> press_speed_mps;     // the base's speed then
  std::optional<double> link_latency_s;      // tap stamped by the companion -> daemon trigger
  std::string stop_sender;                   // the Stop message's source ("tablet", ...)
  Censoring censoring = Censoring::kNone;
};

struct ModelVersionRecord {
  std::int64_t id = 0;
  std::optional<std::int64_t> person_id;   // empty = general model
  std::optional<std::int64_t> parent_id;   // the model it was fine-tuned from
  std::uint32_t model_version_id = 0;      // the id inside the model file / ComfortRadius
  std::string file_path;
  std::string file_sha256;                 // hex
  std::string metrics_json;
  std::vector<std::int64_t> training_trial_ids;
  std::vector<std::int64_t> validation_trial_ids;
  std::vector<std::int64_t> outlier_trial_ids;  // removed by the Isolation Forest
  std::int64_t created_at_ns = 0;
};

class PreferenceStore {
 public:
  // Opens (creating if needed) and migrates to kSchemaVersion. Throws StoreError. A store this
  // call creates is readable and writable by its owner only (0600; SQLite gives its -wal and
  // -shm files the same mode): it holds a person's data.
  explicit PreferenceStore(const std::filesystem::path& path);
  ~PreferenceStore();
  PreferenceStore(const PreferenceStore&) = delete;
  PreferenceStore& operator=(const PreferenceStore&) = delete;

  int schema_version() const;
  // user_version as found on open, before the migrations ran (== schema_version(): nothing
  // migrated; 0: a new store).
  int opened_at_version() const noexcept { return opened_at_version_; }
  std::filesystem::path path() const;  // the database file, as SQLite resolved it

  // SQLite's PRAGMA integrity_check on the open file: empty when it answers "ok", else its
  // findings (at most kMaxIntegrityProblems). Reads every page (milliseconds for a study-sized
  // store), so tools that learn from the store (`proxbase personalize`) call it first and refuse
  // a damaged one instead of fine-tuning on whatever rows SQLite can still return. Throws
  // StoreError when the check itself cannot run.
  static constexpr int kMaxIntegrityProblems = 20;
  std::vector<std::string> integrity_problems() const;

  // Returns the existing person with that external id, or creates it.
  PersonRecord ensure_person(const std::string& external_id, const std::string& display_name = "");
  std::optional<PersonRecord> find_person(const std::string& external_id) const;
  std::vector<PersonRecord> persons() const;  // everyone, in the order they were added

  // Commits one SUS questionnaire (score computed by sus_score); returns its id.
  std::int64_t record_sus(std::int64_t person_id, std::optional<std::int64_t> session_id,
                          const SusAnswers& answers);
  std::vector<SusRecord> sus_for_person(std::int64_t person_id) const;

  // Commits one reaction-time test; throws StoreError on a NaN tap or a time outside (0, 5) s.
  std::int64_t record_reaction_test(std::int64_t person_id, const std::vector<double>& taps_s,
                                    const std::vector<bool>& kept, double reaction_time_s);
  std::vector<ReactionTestRecord> reaction_tests_for_person(std::int64_t person_id) const;
  std::optional<ReactionTestRecord> latest_reaction_test(std::int64_t person_id) const;

  std::int64_t begin_session(std::int64_t person_id, const std::string& sampler,
                             int planned_trials, const std::string& room_json = "{}");
  void end_session(std::int64_t session_id, const std::string& end_reason);
  std::vector<SessionRecord> sessions_for_person(std::int64_t person_id) const;

  // Commits the trial durably before returning; returns its id.
  std::int64_t record_trial(const TrialRecord& trial);
  std::vector<TrialRecord> trials_for_session(std::int64_t session_id) const;
  std::vector<TrialRecord> trials_for_person(std::int64_t person_id) const;

  std::int64_t add_model_version(const ModelVersionRecord& model);
  std::optional<ModelVersionRecord> latest_model_version(std::int64_t person_id) const;
  std::optional<ModelVersionRecord> model_version(std::int64_t id) const;
  std::vector<ModelVersionRecord> model_versions_for_person(std::int64_t person_id) const;

  // Removes the person and everything recorded about them (sessions, trials with their answers,
  // SUS responses, model versions and their trial links) in one transaction, with SQLite's
  // secure_delete on and the WAL checkpointed and truncated afterwards, so no page of the file
  // keeps their rows. Model versions of others derived from theirs lose only the parent link.
  // The model files named by the removed versions are the caller's to delete (file_paths).
  struct ForgetReport {
    std::int64_t sessions = 0, trials = 0, sus_responses = 0, model_versions = 0,
                 reaction_tests = 0;
    std::vector<std::string> model_files;
  };
  ForgetReport forget_person(std::int64_t person_id);

  // Escape hatch for tools and tests.
  sqlite3* handle() noexcept { return db_; }

 private:
  void exec(const char* sql);
  void migrate();
  std::vector<TrialRecord> query_trials(const char* where_sql, std::int64_t key) const;
  sqlite3* db_ = nullptr;
  int opened_at_version_ = 0;
};

// SHA-256 of a file's bytes, lower-case hex (the model file hash kept with each version).
std::string sha256_file_hex(const std::filesystem::path& path);
std::string sha256_hex(const std::uint8_t* data, std::size_t size);

std::int64_t wall_clock_ns() noexcept;

}  // namespace proxbase::personalize

namespace proxbase::personalize::schema {
// The ordered migrations: element i takes user_version i to i + 1. Exposed so tests (and tools)
// can build an older database and check the upgrade path.
int migration_count() noexcept;
const char* migration_sql(int from_version) noexcept;
// Applies migrations on an open connection until user_version == target. Throws StoreError.
void migrate_to(sqlite3* db, int target_version);
}  // namespace proxbase::personalize::schema

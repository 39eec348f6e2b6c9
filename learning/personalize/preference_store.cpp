#include "proxbase/personalize/preference_store.hpp"

#include <sqlite3.h>

#include <array>
#include <cmath>
#include <chrono>
#include <cstring>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>

namespace proxbase::personalize {
namespace {

// v1: persons, sessions, trials. v2: model versions and the trials each was trained on.
// v3: the dialogue answer per trial and an index for per-person trial queries.
// v4: what the robot's running model predicted along the trial's bearing, and its version (the
//     StopEvent's): how far off the model in use was from this person's stop.
// v5: the condition of each trial (the physical base, or the virtual robot on the tablet) and
//     the System Usability Scale answers with their score.
// v6: what happened when the person pressed Stop (docs/personalization.md, "The label"): the
//     distance and speed at the press, the daemon's trigger distance, the link latency, the Stop
//     message's sender, whether the trial is censored; and each person's reaction-time tests.
constexpr std::array<const char*, kSchemaVersion> kMigrations = {
    R"sql(
CREATE TABLE persons (
  id            INTEGER PRIMARY KEY,
  external_id   TEXT NOT NULL UNIQUE,
  display_name  TEXT NOT NULL DEFAULT '',
  created_at_ns INTEGER NOT NULL
);
CREATE TABLE sessions (
  id             INTEGER PRIMARY KEY,
  person_id      INTEGER NOT NULL REFERENCES persons(id),
  sampler        TEXT NOT NULL,
  planned_trials INTEGER NOT NULL CHECK (planned_trials >= 0),
  room_json      TEXT NOT NULL DEFAULT '{}',
  started_at_ns  INTEGER NOT NULL,
  ended_at_ns    INTEGER,
  end_reason     TEXT NOT NULL DEFAULT ''
);
CREATE TABLE trials (
  id               INTEGER PRIMARY KEY,
  session_id       INTEGER NOT NULL REFERENCES sessions(id),
  trial_index      INTEGER NOT NULL CHECK (trial_index >= 0),
  bearing_rad      REAL NOT NULL,
  start_distance_m REAL NOT NULL CHECK (start_distance_m > 0),
  speed_mps        REAL NOT NULL CHECK (speed_mps >= 0),
  stop_distance_m  REAL,
  stop_source      TEXT NOT NULL
      CHECK (stop_source IN ('person', 'comfort_halt', 'timeout', 'operator', 'aborted')),
  scenario_json    TEXT NOT NULL,
  features_json    TEXT NOT NULL,
  started_at_ns    INTEGER NOT NULL,
  stopped_at_ns    INTEGER NOT NULL,
  recorded_at_ns   INTEGER NOT NULL,
  UNIQUE (session_id, trial_index)
);
)sql",
    R"sql(
CREATE TABLE model_versions (
  id               INTEGER PRIMARY KEY,
  person_id        INTEGER REFERENCES persons(id),
  parent_id        INTEGER REFERENCES model_versions(id),
  model_version_id INTEGER NOT NULL,
  file_path        TEXT NOT NULL,
  file_sha256      TEXT NOT NULL,
  metrics_json     TEXT NOT NULL DEFAULT '{}',
  created_at_ns    INTEGER NOT NULL
);
CREATE TABLE model_training_trials (
  model_id INTEGER NOT NULL REFERENCES model_versions(id),
  trial_id INTEGER NOT NULL REFERENCES trials(id),
  role     TEXT NOT NULL CHECK (role IN ('train', 'validation', 'outlier')),
  PRIMARY KEY (model_id, trial_id)
);
)sql",
    R"sql(
ALTER TABLE trials ADD COLUMN answer TEXT NOT NULL DEFAULT '';
CREATE INDEX trials_by_session ON trials(session_id, trial_index);
CREATE INDEX sessions_by_person ON sessions(person_id);
)sql",
    R"sql(
ALTER TABLE trials ADD COLUMN predicted_comfort_m REAL;
ALTER TABLE trials ADD COLUMN model_version INTEGER;
)sql",
    R"sql(
ALTER TABLE trials ADD COLUMN condition TEXT NOT NULL DEFAULT 'physical'
    CHECK (condition IN ('physical', 'virtual'));
CREATE TABLE sus_responses (
  id             INTEGER PRIMARY KEY,
  person_id      INTEGER NOT NULL REFERENCES persons(id),
  session_id     INTEGER REFERENCES sessions(id),
  answers_json   TEXT NOT NULL,
  score          REAL NOT NULL CHECK (score >= 0 AND score <= 100),
  recorded_at_ns INTEGER NOT NULL
);
)sql",
    R"sql(
ALTER TABLE trials ADD COLUMN press_distance_m REAL;
ALTER TABLE trials ADD COLUMN trigger_distance_m REAL;
ALTER TABLE trials ADD COLUMN press_speed_mps REAL;
ALTER TABLE trials ADD COLUMN link_latency_s REAL;
ALTER TABLE trials ADD COLUMN stop_sender TEXT NOT NULL DEFAULT '';
ALTER TABLE trials ADD COLUMN censoring TEXT NOT NULL DEFAULT 'none'
    CHECK (censoring IN ('none', 'closer_than', 'farther_than'));
CREATE TABLE reaction_tests (
  id              INTEGER PRIMARY KEY,
  person_id       INTEGER NOT NULL REFERENCES persons(id),
  taps_json       TEXT NOT NULL,
  kept_json       TEXT NOT NULL,
  reaction_time_s REAL NOT NULL CHECK (reaction_time_s > 0 AND reaction_time_s < 5),
  recorded_at_ns  INTEGER NOT NULL
);
CREATE INDEX reaction_tests_by_person ON reaction_tests(person_id);
)sql",
};

[[noreturn]] void fail(sqlite3* db, const std::string& what) {
  throw StoreError(what + ": " + (db ? sqlite3_errmsg(db) : "no database"));
}

void exec_sql(sqlite3* db, const char* sql) {
  char* message = nullptr;
  if (sqlite3_exec(db, sql, nullptr, nullptr, &message) != SQLITE_OK) {
    std::string text = message ? message : "unknown error";
    sqlite3_free(message);
    throw StoreError(std::string("sqlite: ") + text);
  }
}

int read_user_version(sqlite3* db) {
  sqlite3_stmt* stmt = nullptr;
  if (sqlite3_prepare_v2(db, "PRAGMA user_version", -1, &stmt, nullptr) != SQLITE_OK)
    fail(db, "reading user_version");
  int version = 0;
  if (sqlite3_step(stmt) == SQLITE_ROW) version = sqlite3_column_int(stmt, 0);
  sqlite3_finalize(stmt);
  return version;
}

// RAII prepared statement with 1-based binding helpers.
class Statement {
 public:
  Statement(sqlite3* db, const char* sql) : db_(db) {
    if (sqlite3_prepare_v2(db, sql, -1, &stmt_, nullptr) != SQLITE_OK) fail(db, "prepare");
  }
  ~Statement() { sqlite3_finalize(stmt_); }
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;

  Statement& bind(int i, std::int64_t v) { return check(sqlite3_bind_int64(stmt_, i, v)); }
  Statement& bind(int i, int v) { return check(sqlite3_bind_int(stmt_, i, v)); }
  Statement& bind(int i, double v) { return check(sqlite3_bind_double(stmt_, i, v)); }
  Statement& bind(int i, const std::string& v) {
    return check(sqlite3_bind_text(stmt_, i, v.c_str(), static_cast<int>(v.size()),
                                   SQLITE_TRANSIENT));
  }
  Statement& bind_null(int i) { return check(sqlite3_bind_null(stmt_, i)); }
  template <typename T>
  Statement& bind(int i, const std::optional<T>& v) {
    return v ? bind(i, *v) : bind_null(i);
  }

  bool step() {  // true = row available
    const int rc = sqlite3_step(stmt_);
    if (rc == SQLITE_ROW) return true;
    if (rc == SQLITE_DONE) return false;
    fail(db_, "step");
  }
  void run() {
    while (step()) {
    }
  }

  std::int64_t i64(int col) const { return sqlite3_column_int64(stmt_, col); }
  double f64(int col) const { return sqlite3_column_double(stmt_, col); }
  bool is_null(int col) const { return sqlite3_column_type(stmt_, col) == SQLITE_NULL; }
  std::string text(int col) const {
    const auto* p = sqlite3_column_text(stmt_, col);
    return p ? std::string(reinterpret_cast<const char*>(p)) : std::string();
  }

 private:
  Statement& check(int rc) {
    if (rc != SQLITE_OK) fail(db_, "bind");
    return *this;
  }
  sqlite3* db_;
  sqlite3_stmt* stmt_ = nullptr;
};

// Rolls back unless committed: a throwing insert leaves nothing half-written.
class Transaction {
 public:
  explicit Transaction(sqlite3* db) : db_(db) { exec_sql(db_, "BEGIN IMMEDIATE"); }
  ~Transaction() {
    if (!done_) sqlite3_exec(db_, "ROLLBACK", nullptr, nullptr, nullptr);
  }
  Transaction(const Transaction&) = delete;
  Transaction& operator=(const Transaction&) = delete;
  void commit() {
    exec_sql(db_, "COMMIT");
    done_ = true;
  }

 private:
  sqlite3* db_;
  bool done_ = false;
};

std::string features_to_json(const proxemics::FeatureVector& f) {
  nlohmann::json j = nlohmann::json::array();
  for (float v : f) j.push_back(v);
  return j.dump();
}

proxemics::FeatureVector features_from_json(const std::string& text) {
  proxemics::FeatureVector f{};
  const auto j = nlohmann::json::parse(text);
  if (!j.is_array() || j.size() != f.size()) throw StoreError("features_json: expected 14 numbers");
  for (std::size_t i = 0; i < f.size(); ++i) f[i] = j[i].get<float>();
  return f;
}

constexpr const char* kTrialColumns =
    "t.id, t.session_id, t.trial_index, t.bearing_rad, t.start_distance_m, t.speed_mps, "
    "t.stop_distance_m, t.stop_source, t.scenario_json, t.features_json, t.answer, "
    "t.started_at_ns, t.stopped_at_ns, t.recorded_at_ns, t.predicted_comfort_m, t.model_version, "
    "t.condition, t.press_distance_m, t.trigger_distance_m, t.press_speed_mps, t.link_latency_s, "
    "t.stop_sender, t.censoring";

TrialRecord read_trial(const Statement& s) {
  TrialRecord t;
  t.id = s.i64(0);
  t.session_id = s.i64(1);
  t.trial_index = static_cast<int>(s.i64(2));
  t.bearing_rad = s.f64(3);
  t.start_distance_m = s.f64(4);
  t.speed_mps = s.f64(5);
  if (!s.is_null(6)) t.stop_distance_m = s.f64(6);
  t.stop_source = stop_source_from_string(s.text(7));
  t.scenario_json = s.text(8);
  t.features = features_from_json(s.text(9));
  t.answer = s.text(10);
  t.started_at_ns = s.i64(11);
  t.stopped_at_ns = s.i64(12);
  t.recorded_at_ns = s.i64(13);
  if (!s.is_null(14)) t.predicted_comfort_m = s.f64(14);
  if (!s.is_null(15)) t.model_version = static_cast<std::uint32_t>(s.i64(15));
  t.condition = condition_from_string(s.text(16));
  if (!s.is_null(17)) t.press_distance_m = s.f64(17);
  if (!s.is_null(18)) t.trigger_distance_m = s.f64(18);
  if (!s.is_null(19)) t.press_speed_mps = s.f64(19);
  if (!s.is_null(20)) t.link_latency_s = s.f64(20);
  t.stop_sender = s.text(21);
  t.censoring = censoring_from_string(s.text(22));
  return t;
}

}  // namespace

const char* to_string(StopSource source) noexcept {
  switch (source) {
    case StopSource::kPerson: return "person";
    case StopSource::kComfortHalt: return "comfort_halt";
    case StopSource::kTimeout: return "timeout";
    case StopSource::kOperator: return "operator";
    case StopSource::kAborted: return "aborted";
  }
  return "aborted";
}

StopSource stop_source_from_string(const std::string& text) {
  for (auto s : {StopSource::kPerson, StopSource::kComfortHalt, StopSource::kTimeout,
                 StopSource::kOperator, StopSource::kAborted}) {
    if (text == to_string(s)) return s;
  }
  throw StoreError("unknown stop source '" + text + "'");
}

std::int64_t wall_clock_ns() noexcept {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

namespace schema {
int migration_count() noexcept { return kSchemaVersion; }
const char* migration_sql(int from_version) noexcept {
  if (from_version < 0 || from_version >= kSchemaVersion) return nullptr;
  return kMigrations[static_cast<std::size_t>(from_version)];
}
void migrate_to(sqlite3* db, int target_version) {
  int version = read_user_version(db);
  if (version > kSchemaVersion)
    throw StoreError("database schema version " + std::to_string(version) +
                     " is newer than this build (" + std::to_string(kSchemaVersion) + ")");
  while (version < target_version) {
    Transaction tx(db);
    exec_sql(db, migration_sql(version));
    ++version;
    exec_sql(db, ("PRAGMA user_version = " + std::to_string(version)).c_str());
    tx.commit();
  }
}
}  // namespace schema

PreferenceStore::PreferenceStore(const std::filesystem::path& path) {
  std::error_code exists_ec;
  const bool created = !std::filesystem::exists(path, exists_ec);
  if (sqlite3_open_v2(path.c_str(), &db_, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE,
                      nullptr) != SQLITE_OK) {
    std::string message = db_ ? sqlite3_errmsg(db_) : "out of memory";
    sqlite3_close(db_);
    db_ = nullptr;
    throw StoreError("cannot open preference store " + path.string() + ": " + message);
  }
  if (created) {
    // open_v2 made the file with the umask's mode; narrow it before WAL mode makes the -wal and
    // -shm files, which SQLite creates with the database file's mode.
    std::error_code ec;
    std::filesystem::permissions(
        path, std::filesystem::perms::owner_read | std::filesystem::perms::owner_write,
        std::filesystem::perm_options::replace, ec);
  }
  try {
    // A concurrent reader or a second writer holds locks briefly; wait instead of failing.
    sqlite3_busy_timeout(db_, 5000);
    exec("PRAGMA journal_mode = WAL");
    exec("PRAGMA synchronous = FULL");
    exec("PRAGMA foreign_keys = ON");
    migrate();
  } catch (...) {
    sqlite3_close(db_);
    db_ = nullptr;
    throw;
  }
}

PreferenceStore::~PreferenceStore() { sqlite3_close(db_); }

void PreferenceStore::exec(const char* sql) { exec_sql(db_, sql); }

void PreferenceStore::migrate() {
  opened_at_version_ = read_user_version(db_);
  schema::migrate_to(db_, kSchemaVersion);
}

int PreferenceStore::schema_version() const { return read_user_version(db_); }

std::filesystem::path PreferenceStore::path() const {
  const char* name = sqlite3_db_filename(db_, "main");
  return name ? std::filesystem::path(name) : std::filesystem::path();
}

std::vector<std::string> PreferenceStore::integrity_problems() const {
  const std::string sql = "PRAGMA integrity_check(" + std::to_string(kMaxIntegrityProblems) + ")";
  sqlite3_stmt* stmt = nullptr;
  if (sqlite3_prepare_v2(db_, sql.c_str(), -1, &stmt, nullptr) != SQLITE_OK)
    fail(db_, "integrity check");
  std::vector<std::string> problems;
  int rc = SQLITE_ROW;
  while ((rc = sqlite3_step(stmt)) == SQLITE_ROW) {
    const unsigned char* text = sqlite3_column_text(stmt, 0);
    problems.emplace_back(text ? reinterpret_cast<const char*>(text) : "");
  }
  sqlite3_finalize(stmt);
  // A file too damaged to walk makes the pragma itself fail (SQLITE_CORRUPT): that is a finding.
  if (rc != SQLITE_DONE)
    problems.push_back(std::string("integrity check failed: ") + sqlite3_errmsg(db_));
  if (problems.size() == 1 && problems.front() == "ok") problems.clear();
  return problems;
}

std::optional<PersonRecord> PreferenceStore::find_person(const std::string& external_id) const {
  Statement s(db_,
              "SELECT id, external_id, display_name, created_at_ns FROM persons "
              "WHERE external_id = ?");
  s.bind(1, external_id);
  if (!s.step()) return std::nullopt;
  return PersonRecord{s.i64(0), s.text(1), s.text(2), s.i64(3)};
}

std::vector<PersonRecord> PreferenceStore::persons() const {
  Statement s(db_, "SELECT id, external_id, display_name, created_at_ns FROM persons ORDER BY id");
  std::vector<PersonRecord> out;
  while (s.step()) out.push_back(PersonRecord{s.i64(0), s.text(1), s.text(2), s.i64(3)});
  return out;
}

std::int64_t PreferenceStore::record_sus(std::int64_t person_id,
                                         std::optional<std::int64_t> session_id,
                                         const SusAnswers& answers) {
  const double score = sus_score(answers);  // throws on an answer outside 1..5
  std::string json = "[";
  for (std::size_t i = 0; i < answers.size(); ++i) {
    json += (i ? "," : "") + std::to_string(answers[i]);
  }
  json += "]";
  Statement s(db_,
              "INSERT INTO sus_responses (person_id, session_id, answers_json, score, "
              "recorded_at_ns) VALUES (?, ?, ?, ?, ?)");
  s.bind(1, person_id).bind(2, session_id).bind(3, json).bind(4, score).bind(5, wall_clock_ns());
  s.run();
  return sqlite3_last_insert_rowid(db_);
}

std::vector<SusRecord> PreferenceStore::sus_for_person(std::int64_t person_id) const {
  Statement s(db_,
              "SELECT id, person_id, session_id, answers_json, score, recorded_at_ns "
              "FROM sus_responses WHERE person_id = ? ORDER BY id");
  s.bind(1, person_id);
  std::vector<SusRecord> out;
  while (s.step()) {
    SusRecord r;
    r.id = s.i64(0);
    r.person_id = s.i64(1);
    if (!s.is_null(2)) r.session_id = s.i64(2);
    const auto j = nlohmann::json::parse(s.text(3), nullptr, false);
    if (!j.is_array() || j.size() != r.answers.size()) throw StoreError("sus_responses row " + std::to_string(r.id) + ": answers_json is not 10 numbers");
    for (std::size_t i = 0; i < r.answers.size(); ++i) r.answers[i] = j[i].get<int>();
    r.score = s.f64(4);
    r.recorded_at_ns = s.i64(5);
    out.push_back(r);
  }
  return out;
}

double sus_score(const SusAnswers& a) {
  // Brooke's scoring: odd items (positive statements) count answer - 1, even items
  // (negative statements) 5 - answer; the sum (0..40) times 2.5 gives 0..100.
  int sum = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (a[i] < 1 || a[i] > 5) {
      throw StoreError("SUS item " + std::to_string(i + 1) + ": answer " + std::to_string(a[i]) +
                       " is not on the 1..5 scale");
    }
    sum += i % 2 == 0 ? a[i] - 1 : 5 - a[i];
  }
  return sum * 2.5;
}

const char* to_string(Condition c) noexcept {
  return c == Condition::kVirtual ? "virtual" : "physical";
}

Condition condition_from_string(const std::string& text) {
  if (text == "physical") return Condition::kPhysical;
  if (text == "virtual") return Condition::kVirtual;
  throw StoreError("unknown trial condition '" + text + "' (physical | virtual)");
}

const char* to_string(Censoring c) noexcept {
  switch (c) {
    case Censoring::kNone: return "none";
    case Censoring::kCloserThan: return "closer_than";
    case Censoring::kFartherThan: return "farther_than";
  }
  return "none";
}

Censoring censoring_from_string(const std::string& text) {
  if (text == "none") return Censoring::kNone;
  if (text == "closer_than") return Censoring::kCloserThan;
  if (text == "farther_than") return Censoring::kFartherThan;
  throw StoreError("unknown trial censoring '" + text + "' (none | closer_than | farther_than)");
}

std::int64_t PreferenceStore::record_reaction_test(std::int64_t person_id,
                                                   const std::vector<double>& taps_s,
                                                   const std::vector<bool>& kept,
                                                   double reaction_time_s) {
  if (taps_s.size() != kept.size()) throw StoreError("reaction test: one kept flag per tap");
  if (!std::isfinite(reaction_time_s) || reaction_time_s <= 0 || reaction_time_s >= 5) {
    throw StoreError("reaction test: reaction_time_s must be in (0, 5) s");
  }
  nlohmann::json taps = nlohmann::json::array(), flags = nlohmann::json::array();
  for (std::size_t i = 0; i < taps_s.size(); ++i) {
    if (!std::isfinite(taps_s[i])) throw StoreError("reaction test: a tap is not a number");
    taps.push_back(taps_s[i]);
    flags.push_back(static_cast<bool>(kept[i]));
  }
  Statement s(db_,
              "INSERT INTO reaction_tests (person_id, taps_json, kept_json, reaction_time_s, "
              "recorded_at_ns) VALUES (?, ?, ?, ?, ?)");
  s.bind(1, person_id).bind(2, taps.dump()).bind(3, flags.dump()).bind(4, reaction_time_s);
  s.bind(5, wall_clock_ns()).run();
  return sqlite3_last_insert_rowid(db_);
}

std::vector<ReactionTestRecord> PreferenceStore::reaction_tests_for_person(
    std::int64_t person_id) const {
  Statement s(db_,
              "SELECT id, person_id, taps_json, kept_json, reaction_time_s, recorded_at_ns FROM "
              "reaction_tests WHERE person_id = ? ORDER BY recorded_at_ns, id");
  s.bind(1, person_id);
  std::vector<ReactionTestRecord> out;
  while (s.step()) {
    ReactionTestRecord r;
    r.id = s.i64(0);
    r.person_id = s.i64(1);
    const auto taps = nlohmann::json::parse(s.text(2), nullptr, false);
    const auto kept = nlohmann::json::parse(s.text(3), nullptr, false);
    if (!taps.is_array() || !kept.is_array() || taps.size() != kept.size()) {
      throw StoreError("reaction test " + std::to_string(r.id) + ": taps_json/kept_json damaged");
    }
    for (std::size_t i = 0; i < taps.size(); ++i) {
      if (!taps[i].is_number() || !kept[i].is_boolean()) {
        throw StoreError("reaction test " + std::to_string(r.id) + ": taps_json/kept_json damaged");
      }
      r.taps_s.push_back(taps[i].get<double>());
      r.kept.push_back(kept[i].get<bool>());
    }
    r.reaction_time_s = s.f64(4);
    r.recorded_at_ns = s.i64(5);
    out.push_back(std::move(r));
  }
  return out;
}

std::optional<ReactionTestRecord> PreferenceStore::latest_reaction_test(
    std::int64_t person_id) const {
  auto all = reaction_tests_for_person(person_id);
  if (all.empty()) return std::nullopt;
  return all.back();
}

PersonRecord PreferenceStore::ensure_person(const std::string& external_id,
                                            const std::string& display_name) {
  if (auto found = find_person(external_id)) return *found;
  Statement s(db_,
              "INSERT INTO persons (external_id, display_name, created_at_ns) VALUES (?, ?, ?)");
  const std::int64_t now = wall_clock_ns();
  s.bind(1, external_id).bind(2, display_name).bind(3, now).run();
  return PersonRecord{sqlite3_last_insert_rowid(db_), external_id, display_name, now};
}

std::int64_t PreferenceStore::begin_session(std::int64_t person_id, const std::string& sampler,
                                            int planned_trials, const std::string& room_json) {
  Statement s(db_,
              "INSERT INTO sessions (person_id, sampler, planned_trials, room_json, "
              "started_at_ns) VALUES (?, ?, ?, ?, ?)");
  s.bind(1, person_id).bind(2, sampler).bind(3, planned_trials).bind(4, room_json);
  s.bind(5, wall_clock_ns()).run();
  return sqlite3_last_insert_rowid(db_);
}

void PreferenceStore::end_session(std::int64_t session_id, const std::string& end_reason) {
  Statement s(db_, "UPDATE sessions SET ended_at_ns = ?, end_reason = ? WHERE id = ?");
  s.bind(1, wall_clock_ns()).bind(2, end_reason).bind(3, session_id).run();
  if (sqlite3_changes(db_) != 1)
    throw StoreError("end_session: no session " + std::to_string(session_id));
}

std::vector<SessionRecord> PreferenceStore::sessions_for_person(std::int64_t person_id) const {
  Statement s(db_,
              "SELECT id, person_id, sampler, planned_trials, room_json, started_at_ns, "
              "ended_at_ns, end_reason FROM sessions WHERE person_id = ? ORDER BY id");
  s.bind(1, person_id);
  std::vector<SessionRecord> out;
  while (s.step()) {
    SessionRecord r;
    r.id = s.i64(0);
    r.person_id = s.i64(1);
    r.sampler = s.text(2);
    r.planned_trials = static_cast<int>(s.i64(3));
    r.room_json = s.text(4);
    r.started_at_ns = s.i64(5);
    if (!s.is_null(6)) r.ended_at_ns = s.i64(6);
    r.end_reason = s.text(7);
    out.push_back(std::move(r));
  }
  return out;
}

std::int64_t PreferenceStore::record_trial(const TrialRecord& t) {
  Statement s(db_,
              "INSERT INTO trials (session_id, trial_index, bearing_rad, start_distance_m, "
              "speed_mps, stop_distance_m, stop_source, scenario_json, features_json, answer, "
              "started_at_ns, stopped_at_ns, recorded_at_ns, predicted_comfort_m, model_version, "
              "condition, press_distance_m, trigger_distance_m, press_speed_mps, link_latency_s, "
              "stop_sender, censoring) "
              "VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)");
  s.bind(1, t.session_id).bind(2, t.trial_index).bind(3, t.bearing_rad);
  s.bind(4, t.start_distance_m).bind(5, t.speed_mps).bind(6, t.stop_distance_m);
  s.bind(7, std::string(to_string(t.stop_source))).bind(8, t.scenario_json);
  s.bind(9, features_to_json(t.features)).bind(10, t.answer);
  s.bind(11, t.started_at_ns).bind(12, t.stopped_at_ns).bind(13, wall_clock_ns());
  s.bind(14, t.predicted_comfort_m);
  if (t.model_version) {
    s.bind(15, static_cast<std::int64_t>(*t.model_version));
  } else {
    s.bind_null(15);
  }
  s.bind(16, std::string(to_string(t.condition)));
  s.bind(17, t.press_distance_m).bind(18, t.trigger_distance_m).bind(19, t.press_speed_mps);
  s.bind(20, t.link_latency_s).bind(21, t.stop_sender);
  s.bind(22, std::string(to_string(t.censoring)));
  s.run();  // autocommit: durable (synchronous=FULL) once sqlite3_step returns DONE
  return sqlite3_last_insert_rowid(db_);
}

std::vector<TrialRecord> PreferenceStore::query_trials(const char* where_sql,
                                                       std::int64_t key) const {
  const std::string sql = std::string("SELECT ") + kTrialColumns +
                          " FROM trials t JOIN sessions s ON s.id = t.session_id WHERE " +
                          where_sql + " ORDER BY t.session_id, t.trial_index";
  Statement s(db_, sql.c_str());
  s.bind(1, key);
  std::vector<TrialRecord> out;
  while (s.step()) out.push_back(read_trial(s));
  return out;
}

std::vector<TrialRecord> PreferenceStore::trials_for_session(std::int64_t session_id) const {
  return query_trials("t.session_id = ?", session_id);
}

std::vector<TrialRecord> PreferenceStore::trials_for_person(std::int64_t person_id) const {
  return query_trials("s.person_id = ?", person_id);
}

std::int64_t PreferenceStore::add_model_version(const ModelVersionRecord& m) {
  Transaction tx(db_);
  Statement s(db_,
              "INSERT INTO model_versions (person_id, parent_id, model_version_id, file_path, "
              "file_sha256, metrics_json, created_at_ns) VALUES (?, ?, ?, ?, ?, ?, ?)");
  s.bind(1, m.person_id).bind(2, m.parent_id);
  s.bind(3, static_cast<std::int64_t>(m.model_version_id)).bind(4, m.file_path);
  s.bind(5, m.file_sha256).bind(6, m.metrics_json.empty() ? std::string("{}") : m.metrics_json);
  s.bind(7, wall_clock_ns()).run();
  const std::int64_t id = sqlite3_last_insert_rowid(db_);
  for (auto [ids, role] : {std::pair{&m.training_trial_ids, "train"},
                           std::pair{&m.validation_trial_ids, "validation"},
                           std::pair{&m.outlier_trial_ids, "outlier"}}) {
    for (auto trial : *ids) {
      Statement one(db_,
                    "INSERT INTO model_training_trials (model_id, trial_id, role) VALUES (?,?,?)");
      one.bind(1, id).bind(2, trial).bind(3, std::string(role)).run();
    }
  }
  tx.commit();
  return id;
}

std::optional<ModelVersionRecord> PreferenceStore::model_version(std::int64_t id) const {
  Statement s(db_,
              "SELECT id, person_id, parent_id, model_version_id, file_path, file_sha256, "
              "metrics_json, created_at_ns FROM model_versions WHERE id = ?");
  s.bind(1, id);
  if (!s.step()) return std::nullopt;
  ModelVersionRecord m;
  m.id = s.i64(0);
  if (!s.is_null(1)) m.person_id = s.i64(1);
  if (!s.is_null(2)) m.parent_id = s.i64(2);
  m.model_version_id = static_cast<std::uint32_t>(s.i64(3));
  m.file_path = s.text(4);
  m.file_sha256 = s.text(5);
  m.metrics_json = s.text(6);
  m.created_at_ns = s.i64(7);
  Statement links(db_,
                  "SELECT trial_id, role FROM model_training_trials WHERE model_id = ? "
                  "ORDER BY trial_id");
  links.bind(1, id);
  while (links.step()) {
    const std::string role = links.text(1);
    auto& ids = role == "train"        ? m.training_trial_ids
                : role == "validation" ? m.validation_trial_ids
                                       : m.outlier_trial_ids;
    ids.push_back(links.i64(0));
  }
  return m;
}

std::optional<ModelVersionRecord> PreferenceStore::latest_model_version(
    std::int64_t person_id) const {
  Statement s(db_, "SELECT max(id) FROM model_versions WHERE person_id = ?");
  s.bind(1, person_id);
  if (!s.step() || s.is_null(0)) return std::nullopt;
  return model_version(s.i64(0));
}

std::vector<ModelVersionRecord> PreferenceStore::model_versions_for_person(
    std::int64_t person_id) const {
  std::vector<std::int64_t> ids;
  {
    Statement s(db_, "SELECT id FROM model_versions WHERE person_id = ? ORDER BY id");
    s.bind(1, person_id);
    while (s.step()) ids.push_back(s.i64(0));
  }
  std::vector<ModelVersionRecord> out;
  for (const auto id : ids) {
    if (auto m = model_version(id)) out.push_back(std::move(*m));
  }
  return out;
}

PreferenceStore::ForgetReport PreferenceStore::forget_person(std::int64_t person_id) {
  ForgetReport r;
  for (const auto& m : model_versions_for_person(person_id)) r.model_files.push_back(m.file_path);
  exec("PRAGMA secure_delete = ON");
  {
    Transaction tx(db_);
    const auto run = [this, person_id](const char* sql) {
      Statement s(db_, sql);
      s.bind(1, person_id);
      s.step();
      return static_cast<std::int64_t>(sqlite3_changes(db_));
    };
    run("DELETE FROM model_training_trials WHERE model_id IN "
        "(SELECT id FROM model_versions WHERE person_id = ?1)");
    run("DELETE FROM model_training_trials WHERE trial_id IN (SELECT t.id FROM trials t JOIN "
        "sessions s ON t.session_id = s.id WHERE s.person_id = ?1)");
    run("UPDATE model_versions SET parent_id = NULL WHERE parent_id IN "
        "(SELECT id FROM model_versions WHERE person_id = ?1) AND "
        "(person_id IS NULL OR person_id <> ?1)");
    // Their own versions may derive from each other: unlink before deleting.
    run("UPDATE model_versions SET parent_id = NULL WHERE person_id = ?1");
    r.model_versions = run("DELETE FROM model_versions WHERE person_id = ?1");
    r.sus_responses = run("DELETE FROM sus_responses WHERE person_id = ?1");
    r.reaction_tests = run("DELETE FROM reaction_tests WHERE person_id = ?1");
    r.trials = run("DELETE FROM trials WHERE session_id IN "
                   "(SELECT id FROM sessions WHERE person_id = ?1)");
    r.sessions = run("DELETE FROM sessions WHERE person_id = ?1");
    if (run("DELETE FROM persons WHERE id = ?1") != 1) {
      throw StoreError("forget: no person with row id " + std::to_string(person_id));
    }
    tx.commit();
  }
  // The deleted rows' pages are zeroed (secure_delete); the WAL still holds their old images
  // until it is checkpointed into the file and truncated.
  exec("PRAGMA wal_checkpoint(TRUNCATE)");
  exec("PRAGMA secure_delete = OFF");
  return r;
}

}  // namespace proxbase::personalize

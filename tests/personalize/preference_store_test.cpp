#include "proxbase/personalize/preference_store.hpp"

#include <gtest/gtest.h>
#include <signal.h>
#include <sqlite3.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <set>
#include <string>
#include <thread>

#include "damaged_store.hpp"
#include "proxbase/personalize/personalize.hpp"

namespace pp = proxbase::personalize;
namespace fs = std::filesystem;

namespace {

fs::path fresh_db(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("proxbase_store_" + std::to_string(getpid()));
  fs::create_directories(dir);
  const fs::path path = dir / name;
  for (const char* suffix : {"", "-wal", "-shm"}) fs::remove(path.string() + suffix);
  return path;
}

pp::TrialRecord make_trial(std::int64_t session, int index) {
  pp::TrialRecord t;
  t.session_id = session;
  t.trial_index = index;
  t.bearing_rad = 0.1 * index - 1.0;
  t.start_distance_m = 2.0;
  t.speed_mps = 0.3;
  t.stop_distance_m = 0.8 + 0.01 * index;
  t.stop_source = pp::StopSource::kPerson;
  t.scenario_json = R"({"person":{"x":0,"y":0}})";
  t.features[0] = static_cast<float>(*t.stop_distance_m);
  t.started_at_ns = pp::wall_clock_ns();
  t.stopped_at_ns = t.started_at_ns + 1000;
  return t;
}

std::string run_cli(const std::string& command) {
  std::string out;
  FILE* pipe = popen(command.c_str(), "r");
  if (!pipe) return out;
  char buf[256];
  while (fgets(buf, sizeof buf, pipe)) out += buf;
  pclose(pipe);
  return out;
}

}  // namespace

namespace {
// A store as a build of `version` left it: one person, one session, one stop at 0.9 m (v1's
// columns only; later ones take their defaults).
void make_old_store(const fs::path& path, int version) {
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(path.c_str(), &db), SQLITE_OK);
  pp::schema::migrate_to(db, version);
  const char* seed =
      "INSERT INTO persons (external_id, created_at_ns) VALUES ('old', 1);"
      "INSERT INTO sessions (person_id, sampler, planned_trials, started_at_ns) "
      "VALUES (1, 'rs', 1, 1);"
      "INSERT INTO trials (session_id, trial_index, bearing_rad, start_distance_m, speed_mps,"
      " stop_distance_m, stop_source, scenario_json, features_json, started_at_ns,"
      " stopped_at_ns, recorded_at_ns) VALUES (1, 0, 0.5, 2, 0.3, 0.9, 'person', '{}',"
      " '[0,0,0,0,0,0,0,0,0,0,0,0,0,0]', 1, 2, 3);";
  ASSERT_EQ(sqlite3_exec(db, seed, nullptr, nullptr, nullptr), SQLITE_OK);
  sqlite3_close(db);
}
}  // namespace

TEST(PreferenceStore, round_trips_persons_sessions_trials_and_models) {
  const auto path = fresh_db("roundtrip.sqlite");
  pp::PreferenceStore store(path);
  EXPECT_EQ(store.schema_version(), pp::kSchemaVersion);
  const auto person = store.ensure_person("alice", "Alice");
  EXPECT_EQ(store.ensure_person("alice").id, person.id);  // idempotent
  const auto session = store.begin_session(person.id, "rs", 3);
  auto t = make_trial(session, 0);
  t.answer = "Yes";
  t.predicted_comfort_m = 0.84;
  t.model_version = 3;
  const auto trial_id = store.record_trial(t);
  auto no_prediction = make_trial(session, 1);  // a timeout: no StopEvent, no prediction
  store.record_trial(no_prediction);
  store.end_session(session, "completed");

  const auto trials = store.trials_for_person(person.id);
  ASSERT_EQ(trials.size(), 2u);
  EXPECT_EQ(trials[0].id, trial_id);
  EXPECT_DOUBLE_EQ(trials[0].predicted_comfort_m.value_or(0), 0.84);
  EXPECT_EQ(trials[0].model_version.value_or(0), 3u);
  EXPECT_FALSE(trials[1].predicted_comfort_m);
  EXPECT_FALSE(trials[1].model_version);
  EXPECT_DOUBLE_EQ(*trials[0].stop_distance_m, *t.stop_distance_m);
  EXPECT_EQ(trials[0].features, t.features);
  EXPECT_EQ(trials[0].answer, "Yes");
  EXPECT_GT(trials[0].recorded_at_ns, 0);
  EXPECT_EQ(store.sessions_for_person(person.id).at(0).end_reason, "completed");

  pp::ModelVersionRecord m;
  m.person_id = person.id;
  m.model_version_id = 7;
  m.file_path = "x.pxbm";
  m.file_sha256 = pp::sha256_hex(reinterpret_cast<const std::uint8_t*>("abc"), 3);
  m.metrics_json = R"({"val_mae":3.5})";
  m.training_trial_ids = {trial_id};
  const auto model_id = store.add_model_version(m);
  const auto latest = store.latest_model_version(person.id);
  ASSERT_TRUE(latest);
  EXPECT_EQ(latest->id, model_id);
  EXPECT_EQ(latest->training_trial_ids, std::vector<std::int64_t>{trial_id});
  EXPECT_EQ(latest->file_sha256,
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");  // FIPS example
}

TEST(PreferenceStore, enforces_foreign_keys) {
  const auto path = fresh_db("fk.sqlite");
  pp::PreferenceStore store(path);
  EXPECT_THROW(store.begin_session(/*person_id=*/999, "rs", 1), pp::StoreError);
  EXPECT_THROW(store.record_trial(make_trial(/*session=*/12345, 0)), pp::StoreError);
  pp::ModelVersionRecord m;
  m.file_path = "a";
  m.file_sha256 = "b";
  m.training_trial_ids = {424242};  // no such trial: the whole version is rolled back
  EXPECT_THROW(store.add_model_version(m), pp::StoreError);
  sqlite3_stmt* stmt = nullptr;
  sqlite3_prepare_v2(store.handle(), "SELECT count(*) FROM model_versions", -1, &stmt, nullptr);
  ASSERT_EQ(sqlite3_step(stmt), SQLITE_ROW);
  EXPECT_EQ(sqlite3_column_int(stmt, 0), 0);
  sqlite3_finalize(stmt);
}

TEST(PreferenceStore, rejects_a_stop_source_outside_the_schema) {
  const auto path = fresh_db("check.sqlite");
  pp::PreferenceStore store(path);
  const auto person = store.ensure_person("p");
  const auto session = store.begin_session(person.id, "rs", 1);
  char* err = nullptr;
  const std::string sql =
      "INSERT INTO trials (session_id, trial_index, bearing_rad, start_distance_m, speed_mps, "
      "stop_source, scenario_json, features_json, started_at_ns, stopped_at_ns, recorded_at_ns) "
      "VALUES (" + std::to_string(session) + ", 0, 0, 2, 0.3, 'guess', '{}', '[]', 0, 0, 0)";
  EXPECT_NE(sqlite3_exec(store.handle(), sql.c_str(), nullptr, nullptr, &err), SQLITE_OK);
  sqlite3_free(err);
}

TEST(PreferenceStore, migrates_a_version_1_database_keeping_its_trials) {
  const auto path = fresh_db("migrate.sqlite");
  make_old_store(path, 1);
  pp::PreferenceStore store(path);
  EXPECT_EQ(store.schema_version(), pp::kSchemaVersion);
  const auto person = store.find_person("old");
  ASSERT_TRUE(person);
  const auto trials = store.trials_for_person(person->id);
  ASSERT_EQ(trials.size(), 1u);
  EXPECT_DOUBLE_EQ(*trials[0].stop_distance_m, 0.9);
  EXPECT_EQ(trials[0].answer, "");  // column added by migration 3, default applied
  EXPECT_FALSE(trials[0].predicted_comfort_m);  // columns added by migration 4: NULL
  EXPECT_EQ(trials[0].condition, pp::Condition::kPhysical);  // migration 5: the default
  EXPECT_FALSE(trials[0].model_version);
  EXPECT_FALSE(store.latest_model_version(person->id));  // table added by migration 2
}


TEST(PreferenceStore, migrates_a_version_5_store_keeping_its_stops_and_learns_them_by_the_legacy_label) {
  const auto path = fresh_db("v5.sqlite");
  make_old_store(path, 5);
  pp::PreferenceStore store(path);
  EXPECT_EQ(store.opened_at_version(), 5);
  EXPECT_EQ(store.schema_version(), 6);
  const auto person = store.find_person("old");
  ASSERT_TRUE(person);
  const auto trials = store.trials_for_person(person->id);
  ASSERT_EQ(trials.size(), 1u);
  const auto& t = trials[0];
  EXPECT_DOUBLE_EQ(*t.stop_distance_m, 0.9);
  EXPECT_FALSE(t.press_distance_m || t.trigger_distance_m || t.press_speed_mps || t.link_latency_s);
  EXPECT_EQ(t.stop_sender, "");
  EXPECT_EQ(t.censoring, pp::Censoring::kNone);
  // A v5 row has only the distance at rest: the press is rebuilt from the quick stop's braking.
  pp::LabelModel m;
  m.reaction_time_s = 0.6;
  const auto obs = pp::trial_observation(t, m);
  ASSERT_TRUE(obs);
  EXPECT_NEAR(obs->distance_m, 0.9 + 0.3 * 0.3 / (2 * 1.5) + 0.3 * 0.6, 1e-9);
  EXPECT_TRUE(store.reaction_tests_for_person(person->id).empty());
  EXPECT_DOUBLE_EQ(pp::person_reaction_time_s(store, person->id), pp::kReactionTimePriorS);
}

TEST(PreferenceStore, person_check_migrates_a_version_5_store_and_says_so) {
  const auto path = fresh_db("v5_cli.sqlite");
  make_old_store(path, 5);
  const std::string command = std::string(PROXBASE_CLI) + " person check --store " + path.string() + " 2>&1";
  FILE* p = ::popen(command.c_str(), "r");
  ASSERT_NE(p, nullptr);
  std::string out;
  char buf[512];
  while (std::fgets(buf, sizeof buf, p) != nullptr) out += buf;
  EXPECT_EQ(::pclose(p), 0) << out;
  EXPECT_NE(out.find("migrated schema v5 -> v6"), std::string::npos) << out;
  EXPECT_NE(out.find("schema v6, integrity ok, 1 people"), std::string::npos) << out;
  // Once migrated, the check says nothing more about it.
  FILE* again = ::popen(command.c_str(), "r");
  ASSERT_NE(again, nullptr);
  std::string second;
  while (std::fgets(buf, sizeof buf, again) != nullptr) second += buf;
  EXPECT_EQ(::pclose(again), 0) << second;
  EXPECT_EQ(second.find("migrated"), std::string::npos) << second;
}

TEST(PreferenceStore, keeps_each_reaction_test_refuses_a_bad_one_and_forgets_them_with_the_person) {
  const auto path = fresh_db("reaction.sqlite");
  pp::PreferenceStore store(path);
  const auto person = store.ensure_person("rt");
  store.record_reaction_test(person.id, {0.45, 0.05, 0.52, 0.48}, {true, false, true, true}, 0.48);
  store.record_reaction_test(person.id, {0.61, 0.66, 0.58}, {true, true, true}, 0.61);
  const auto tests = store.reaction_tests_for_person(person.id);
  ASSERT_EQ(tests.size(), 2u);
  EXPECT_EQ(tests[0].taps_s, (std::vector<double>{0.45, 0.05, 0.52, 0.48}));
  EXPECT_EQ(tests[0].kept, (std::vector<bool>{true, false, true, true}));
  EXPECT_DOUBLE_EQ(pp::person_reaction_time_s(store, person.id), 0.61);  // the latest counts
  EXPECT_THROW(store.record_reaction_test(person.id, {0.5}, {true, true}, 0.5), pp::StoreError);
  EXPECT_THROW(store.record_reaction_test(person.id, {0.5}, {true}, 0.0), pp::StoreError);
  EXPECT_THROW(store.record_reaction_test(person.id, {std::nan("")}, {true}, 0.5), pp::StoreError);
  EXPECT_EQ(store.reaction_tests_for_person(person.id).size(), 2u);
  const auto report = store.forget_person(person.id);
  EXPECT_EQ(report.reaction_tests, 2);
  EXPECT_TRUE(store.reaction_tests_for_person(person.id).empty());
}

TEST(PreferenceStore, keeps_what_happened_at_the_press_and_the_censoring) {
  const auto path = fresh_db("press.sqlite");
  pp::PreferenceStore store(path);
  const auto person = store.ensure_person("p");
  const auto session = store.begin_session(person.id, "rs", 1);
  pp::TrialRecord t;
  t.session_id = session;
  t.start_distance_m = 2.8;
  t.speed_mps = 0.3;
  t.stop_distance_m = 0.95;
  t.press_distance_m = 1.051;
  t.trigger_distance_m = 1.04;
  t.press_speed_mps = 0.29;
  t.link_latency_s = 0.038;
  t.stop_sender = "tablet";
  t.censoring = pp::Censoring::kFartherThan;
  t.scenario_json = "{}";
  store.record_trial(t);
  const auto back = store.trials_for_session(session).at(0);
  EXPECT_DOUBLE_EQ(*back.press_distance_m, 1.051);
  EXPECT_DOUBLE_EQ(*back.trigger_distance_m, 1.04);
  EXPECT_DOUBLE_EQ(*back.press_speed_mps, 0.29);
  EXPECT_DOUBLE_EQ(*back.link_latency_s, 0.038);
  EXPECT_EQ(back.stop_sender, "tablet");
  EXPECT_EQ(back.censoring, pp::Censoring::kFartherThan);
  // The censoring CHECK holds against a direct write too.
  char* err = nullptr;
  EXPECT_NE(sqlite3_exec(store.handle(), "UPDATE trials SET censoring = 'maybe'", nullptr, nullptr, &err),
            SQLITE_OK);
  sqlite3_free(err);
}

TEST(PreferenceStore, refuses_a_database_from_a_newer_build) {
  const auto path = fresh_db("newer.sqlite");
  {
    sqlite3* db = nullptr;
    ASSERT_EQ(sqlite3_open(path.c_str(), &db), SQLITE_OK);
    sqlite3_exec(db, "PRAGMA user_version = 99", nullptr, nullptr, nullptr);
    sqlite3_close(db);
  }
  EXPECT_THROW(pp::PreferenceStore store(path), pp::StoreError);
}

TEST(PreferenceStore, integrity_problems_is_empty_for_a_sound_store) {
  const auto path = fresh_db("sound.sqlite");
  pp::PreferenceStore store(path);
  const auto person = store.ensure_person("alice");
  const auto session = store.begin_session(person.id, "rs", 3);
  store.record_trial(make_trial(session, 0));
  EXPECT_TRUE(store.integrity_problems().empty());
  EXPECT_EQ(store.path(), path);
}

TEST(PreferenceStore, integrity_problems_reports_a_damaged_file_that_still_reads) {
  const auto path = fresh_db("damaged.sqlite");
  {
    pp::PreferenceStore store(path);
    store.ensure_person("alice");
  }
  ASSERT_EQ(proxbase::personalize::testing::orphan_pages_in(path), "");
  pp::PreferenceStore store(path);
  ASSERT_TRUE(store.find_person("alice"));  // the damage is invisible to ordinary queries
  const auto problems = store.integrity_problems();
  ASSERT_FALSE(problems.empty());
  EXPECT_NE(problems.front().find("never used"), std::string::npos) << problems.front();
}

// The child records trials and reports each one on a pipe after record_trial returns; the
// parent SIGKILLs it mid-session. Every trial reported as recorded must be in the database.
TEST(PreferenceStore, sigkill_mid_session_loses_no_reported_trial) {
  const auto path = fresh_db("kill.sqlite");
  std::int64_t session = 0;
  {
    pp::PreferenceStore store(path);
    session = store.begin_session(store.ensure_person("victim").id, "atl", 100000);
  }
  int fds[2];
  ASSERT_EQ(pipe(fds), 0);
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    close(fds[0]);
    try {  // never return into gtest from the child
      pp::PreferenceStore store(path);
      for (int i = 0;; ++i) {
        store.record_trial(make_trial(session, i));
        const std::string line = "recorded " + std::to_string(i) + "\n";
        if (write(fds[1], line.data(), line.size()) < 0) _exit(2);
      }
    } catch (...) {
      _exit(3);
    }
  }
  close(fds[1]);
  FILE* in = fdopen(fds[0], "r");
  std::set<int> reported;
  char line[64];
  while (reported.size() < 40 && fgets(line, sizeof line, in)) {
    int n = -1;
    if (std::sscanf(line, "recorded %d", &n) == 1) reported.insert(n);
  }
  kill(child, SIGKILL);
  // Drain what the child managed to report before it died: those count too.
  while (fgets(line, sizeof line, in)) {
    int n = -1;
    if (std::sscanf(line, "recorded %d", &n) == 1) reported.insert(n);
  }
  fclose(in);
  int status = 0;
  waitpid(child, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status));
  ASSERT_GE(reported.size(), 40u);

  pp::PreferenceStore store(path);
  std::set<int> stored;
  for (const auto& t : store.trials_for_session(session)) stored.insert(t.trial_index);
  for (int n : reported) EXPECT_TRUE(stored.count(n)) << "trial " << n << " reported, not stored";
}

// A second process (the sqlite3 CLI) reads while this process writes: WAL readers never block
// the writer and always see a consistent, growing set of trials.
TEST(PreferenceStore, sqlite3_cli_reads_while_a_session_writes) {
  const auto path = fresh_db("concurrent.sqlite");
  pp::PreferenceStore store(path);
  const auto session = store.begin_session(store.ensure_person("reader").id, "rs", 1000);
  std::atomic<bool> stop{false};
  std::atomic<int> written{0};
  std::thread writer([&] {
    pp::PreferenceStore w(path);
    for (int i = 0; !stop && i < 1000; ++i) {
      w.record_trial(make_trial(session, i));
      written = i + 1;
    }
  });
  long previous = -1;
  int reads = 0;
  for (int k = 0; k < 20; ++k) {
    const std::string out = run_cli("sqlite3 -bail " + path.string() +
                                    " 'SELECT count(*) FROM trials;' 2>&1");
    char* end = nullptr;
    const long count = std::strtol(out.c_str(), &end, 10);
    ASSERT_NE(end, out.c_str()) << "sqlite3 CLI failed: " << out;
    EXPECT_GE(count, previous);  // monotone: never a torn or rolled-back view
    previous = count;
    ++reads;
  }
  stop = true;
  writer.join();
  EXPECT_EQ(reads, 20);
  EXPECT_GT(written.load(), 0);
  EXPECT_EQ(static_cast<int>(store.trials_for_session(session).size()), written.load());
}

TEST(SusScore, follows_brookes_scoring_from_0_to_100) {
  EXPECT_DOUBLE_EQ(pp::sus_score({3, 3, 3, 3, 3, 3, 3, 3, 3, 3}), 50.0);
  EXPECT_DOUBLE_EQ(pp::sus_score({5, 1, 5, 1, 5, 1, 5, 1, 5, 1}), 100.0);
  EXPECT_DOUBLE_EQ(pp::sus_score({1, 5, 1, 5, 1, 5, 1, 5, 1, 5}), 0.0);
  EXPECT_DOUBLE_EQ(pp::sus_score({4, 2, 4, 2, 4, 2, 4, 2, 4, 1}), 77.5);
}

TEST(SusScore, an_answer_off_the_scale_is_refused_naming_the_item) {
  try {
    (void)pp::sus_score({3, 3, 3, 3, 3, 3, 0, 3, 3, 3});
    FAIL() << "accepted an answer of 0";
  } catch (const pp::StoreError& e) {
    EXPECT_NE(std::string(e.what()).find("SUS item 7"), std::string::npos) << e.what();
  }
}

TEST(PreferenceStore, records_the_condition_of_each_trial_and_the_sus_with_its_score) {
  pp::PreferenceStore store(fresh_db("conditions.db"));
  const auto ann = store.ensure_person("ann", "Ann");
  store.ensure_person("bob", "Bob");
  const auto session = store.begin_session(ann.id, "rs", 2);
  auto physical = make_trial(session, 0);
  auto virtual_trial = make_trial(session, 1);
  virtual_trial.condition = pp::Condition::kVirtual;
  store.record_trial(physical);
  store.record_trial(virtual_trial);
  const auto trials = store.trials_for_session(session);
  ASSERT_EQ(trials.size(), 2u);
  EXPECT_EQ(trials[0].condition, pp::Condition::kPhysical);
  EXPECT_EQ(trials[1].condition, pp::Condition::kVirtual);

  store.record_sus(ann.id, session, {4, 2, 4, 2, 4, 2, 4, 2, 4, 1});
  const auto sus = store.sus_for_person(ann.id);
  ASSERT_EQ(sus.size(), 1u);
  EXPECT_DOUBLE_EQ(sus[0].score, 77.5);
  EXPECT_EQ(sus[0].session_id, session);
  EXPECT_EQ(sus[0].answers[9], 1);
  EXPECT_THROW(store.record_sus(ann.id, session, {6, 2, 4, 2, 4, 2, 4, 2, 4, 1}), pp::StoreError);
  EXPECT_EQ(store.sus_for_person(ann.id).size(), 1u) << "a refused questionnaire stored nothing";

  const auto people = store.persons();
  ASSERT_EQ(people.size(), 2u);
  EXPECT_EQ(people[0].external_id, "ann");
  EXPECT_EQ(people[1].display_name, "Bob");
}

TEST(PreferenceStore, a_new_store_and_its_wal_are_readable_by_their_owner_only) {
  const auto path = fresh_db("private.sqlite");
  const mode_t old_umask = ::umask(0022);  // a permissive umask: the store must not rely on it
  {
    pp::PreferenceStore store(path);
    store.ensure_person("alice");
    for (const char* suffix : {"", "-wal"}) {
      const auto perms = fs::status(path.string() + suffix).permissions();
      EXPECT_EQ(perms & (fs::perms::group_all | fs::perms::others_all), fs::perms::none)
          << path << suffix << " is open to other users";
    }
  }
  ::umask(old_umask);
}

TEST(PreferenceStore, forget_person_removes_everything_about_them_and_nothing_else) {
  const auto path = fresh_db("forget.sqlite");
  pp::PreferenceStore store(path);
  std::int64_t kept_trial = 0;
  for (const char* who : {"alice", "bob"}) {
    const auto p = store.ensure_person(who);
    const auto s = store.begin_session(p.id, "rs", 2);
    const auto t0 = store.record_trial(make_trial(s, 0));
    const auto t1 = store.record_trial(make_trial(s, 1));
    if (std::string(who) == "bob") kept_trial = t0;
    store.record_sus(p.id, s, {5, 1, 5, 1, 5, 1, 5, 1, 5, 1});
    pp::ModelVersionRecord m;
    m.person_id = p.id;
    m.model_version_id = 7;
    m.file_path = std::string("/people/") + who + "/model.pxbm";
    m.file_sha256 = "00";
    m.training_trial_ids = {t0};
    m.validation_trial_ids = {t1};
    const auto first = store.add_model_version(m);
    m.parent_id = first;  // a second version derived from the first
    store.add_model_version(m);
  }
  const auto alice = *store.find_person("alice");
  const auto r = store.forget_person(alice.id);
  EXPECT_EQ(r.sessions, 1);
  EXPECT_EQ(r.trials, 2);
  EXPECT_EQ(r.sus_responses, 1);
  EXPECT_EQ(r.model_versions, 2);
  ASSERT_EQ(r.model_files.size(), 2u);
  EXPECT_EQ(r.model_files[0], "/people/alice/model.pxbm");

  EXPECT_FALSE(store.find_person("alice"));
  const auto count = [&](const char* sql) {
    sqlite3_stmt* stmt = nullptr;
    sqlite3_prepare_v2(store.handle(), sql, -1, &stmt, nullptr);
    sqlite3_step(stmt);
    const auto n = sqlite3_column_int64(stmt, 0);
    sqlite3_finalize(stmt);
    return n;
  };
  // Only bob's rows are left in every table.
  EXPECT_EQ(count("SELECT count(*) FROM persons"), 1);
  EXPECT_EQ(count("SELECT count(*) FROM sessions"), 1);
  EXPECT_EQ(count("SELECT count(*) FROM trials"), 2);
  EXPECT_EQ(count("SELECT count(*) FROM sus_responses"), 1);
  EXPECT_EQ(count("SELECT count(*) FROM model_versions"), 2);
  EXPECT_EQ(count("SELECT count(*) FROM model_training_trials"), 4);
  const auto bob = *store.find_person("bob");
  EXPECT_EQ(store.trials_for_person(bob.id).front().id, kept_trial);
  EXPECT_EQ(store.model_versions_for_person(bob.id).size(), 2u);
  EXPECT_TRUE(store.integrity_problems().empty());
  // Nothing of alice's is left in the file's bytes either (secure_delete, WAL truncated).
  store.ensure_person("carol");  // any later write
  std::ifstream in(path, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_EQ(bytes.find("/people/alice/"), std::string::npos);
  EXPECT_EQ(fs::file_size(path.string() + "-wal") < 64 * 1024, true);
}

TEST(PreferenceStore, forgetting_an_unknown_row_changes_nothing) {
  const auto path = fresh_db("forget_unknown.sqlite");
  pp::PreferenceStore store(path);
  store.ensure_person("bob");
  EXPECT_THROW(store.forget_person(9999), pp::StoreError);
  EXPECT_TRUE(store.find_person("bob"));
}

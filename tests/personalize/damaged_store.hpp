// Test helper: damages a preference store the way PRAGMA integrity_check detects while the file
// still opens and reads (so only the integrity check can tell): an index is created and filled,
// then its schema row is deleted, which leaves its pages allocated but referenced by nothing
// ("Page N: never used").
#pragma once

#include <sqlite3.h>

#include <filesystem>
#include <string>

namespace proxbase::personalize::testing {

// Returns "" or what went wrong. The store must not be open meanwhile.
inline std::string orphan_pages_in(const std::filesystem::path& db_path) {
  sqlite3* db = nullptr;
  if (sqlite3_open(db_path.c_str(), &db) != SQLITE_OK) return "cannot open " + db_path.string();
  const char* sql =
      "CREATE TABLE junk (x TEXT);"
      "CREATE INDEX junk_x ON junk (x);"
      "WITH RECURSIVE c(i) AS (SELECT 1 UNION ALL SELECT i + 1 FROM c WHERE i < 300)"
      "  INSERT INTO junk SELECT printf('%0200d', i) FROM c;"
      "PRAGMA writable_schema = ON;"
      "DELETE FROM sqlite_master WHERE name = 'junk_x';"
      "PRAGMA writable_schema = OFF;";
  char* message = nullptr;
  std::string error;
  if (sqlite3_exec(db, sql, nullptr, nullptr, &message) != SQLITE_OK) {
    error = message ? message : "sqlite3_exec failed";
  }
  sqlite3_free(message);
  sqlite3_close(db);
  return error;
}

}  // namespace proxbase::personalize::testing

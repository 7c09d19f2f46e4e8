// One value read from a database file, as a test checks what a daemon left behind: the first
// column of the first row of `sql`, as text ("" on any failure, which no check expects).
#pragma once

#include <sqlite3.h>

#include <filesystem>
#include <string>

namespace vgm::testing {

inline std::string QueryText(const std::filesystem::path& database, const std::string& sql) {
  sqlite3* db = nullptr;
  std::string value;
  if (sqlite3_open_v2(database.c_str(), &db, SQLITE_OPEN_READONLY, nullptr) == SQLITE_OK) {
    sqlite3_stmt* s = nullptr;
    if (sqlite3_prepare_v2(db, sql.c_str(), -1, &s, nullptr) == SQLITE_OK &&
        sqlite3_step(s) == SQLITE_ROW && sqlite3_column_text(s, 0) != nullptr) {
      value = reinterpret_cast<const char*>(sqlite3_column_text(s, 0));
    }
    sqlite3_finalize(s);
  }
  sqlite3_close(db);
  return value;
}

}  // namespace vgm::testing

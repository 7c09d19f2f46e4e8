// A thin RAII layer over SQLite for the stores; SQLite types never leave storage/src.
#pragma once

#include <sqlite3.h>

#include <functional>
#include <map>
#include <string>
#include <vector>

#include "vgm/common/status.h"

namespace vgm::sqlite {

class Statement {
 public:
  Statement(sqlite3* db, sqlite3_stmt* stmt, std::string sql)
      : db_(db), stmt_(stmt), sql_(std::move(sql)) {}
  Statement(Statement&& other) noexcept
      : db_(other.db_), stmt_(std::exchange(other.stmt_, nullptr)), sql_(std::move(other.sql_)) {}
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;
  Statement& operator=(Statement&&) = delete;
  ~Statement() { sqlite3_finalize(stmt_); }

  // Binding can only fail on a programming error (index, type), so it is checked, not returned.
  void Bind(int index, int64_t value) {
    VGM_CHECK(sqlite3_bind_int64(stmt_, index, value) == SQLITE_OK);
  }
  void Bind(int index, const std::string& value) {
    VGM_CHECK(sqlite3_bind_text(stmt_, index, value.data(), static_cast<int>(value.size()),
                                SQLITE_TRANSIENT) == SQLITE_OK);
  }
  void BindDouble(int index, double value) {
    VGM_CHECK(sqlite3_bind_double(stmt_, index, value) == SQLITE_OK);
  }
  void BindBlob(int index, const std::string& value) {
    VGM_CHECK(sqlite3_bind_blob64(stmt_, index, value.data(), value.size(), SQLITE_TRANSIENT) ==
              SQLITE_OK);
  }

  // true: a row is ready; false: done.
  StatusOr<bool> Step() {
    const int rc = sqlite3_step(stmt_);
    if (rc == SQLITE_ROW) return true;
    if (rc == SQLITE_DONE) return false;
    return Internal("sqlite: " + std::string(sqlite3_errmsg(db_)) + " in: " + sql_);
  }
  Status Run() {
    VGM_ASSIGN_OR_RETURN(bool row, Step());
    (void)row;
    return Status::Ok();
  }

  int64_t Int(int column) { return sqlite3_column_int64(stmt_, column); }
  bool IsNull(int column) { return sqlite3_column_type(stmt_, column) == SQLITE_NULL; }
  double Double(int column) { return sqlite3_column_double(stmt_, column); }
  std::string Text(int column) {
    const auto* text = sqlite3_column_text(stmt_, column);
    return text == nullptr ? std::string()
                           : std::string(reinterpret_cast<const char*>(text),
                                         static_cast<size_t>(sqlite3_column_bytes(stmt_, column)));
  }
  std::string Blob(int column) {
    const void* data = sqlite3_column_blob(stmt_, column);
    return data == nullptr ? std::string()
                           : std::string(static_cast<const char*>(data),
                                         static_cast<size_t>(sqlite3_column_bytes(stmt_, column)));
  }

 private:
  sqlite3* db_;
  sqlite3_stmt* stmt_;
  std::string sql_;
};

template <typename R>
struct RowValue {
  using type = R;
  static constexpr bool kFallible = false;
};
template <typename T>
struct RowValue<StatusOr<T>> {
  using type = T;
  static constexpr bool kFallible = true;
};

// Every remaining row of s, each turned into a value by read(s); a reader that can fail (a
// damaged row) returns StatusOr, and the first failure is the result.
template <typename Read>
auto Rows(Statement& s, Read read)
    -> StatusOr<std::vector<typename RowValue<decltype(read(s))>::type>> {
  std::vector<typename RowValue<decltype(read(s))>::type> rows;
  while (true) {
    VGM_ASSIGN_OR_RETURN(bool row, s.Step());
    if (!row) break;
    if constexpr (RowValue<decltype(read(s))>::kFallible) {
      VGM_ASSIGN_OR_RETURN(auto value, read(s));
      rows.push_back(std::move(value));
    } else {
      rows.push_back(read(s));
    }
  }
  return rows;
}

class Database {
 public:
  // WAL with synchronous=FULL: a committed transaction survives a killed process and a power
  // cut; a busy timeout covers a second process (a reader) briefly holding the lock.
  static StatusOr<Database> Open(const std::string& path) {
    sqlite3* db = nullptr;
    const int rc =
        sqlite3_open_v2(path.c_str(), &db, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE, nullptr);
    Database database(db, path);
    if (rc != SQLITE_OK) {
      return InvalidInput(
          path + ": cannot open the database: " + (db ? sqlite3_errmsg(db) : sqlite3_errstr(rc)));
    }
    sqlite3_busy_timeout(db, 5000);
    VGM_RETURN_IF_ERROR(database
                            .Exec("PRAGMA journal_mode=WAL; PRAGMA synchronous=FULL; "
                                  "PRAGMA foreign_keys=ON;")
                            .WithContext(path));
    // A damaged file is refused at start, not at the first call that reads the damaged page.
    auto checked = database.IntegrityProblems("PRAGMA quick_check(5)");
    if (!checked.ok())
      return InvalidInput(path + ": integrity check failed: " + checked.status().message());
    const std::string& problems = *checked;
    if (!problems.empty()) {
      return InvalidInput(path +
                          ": integrity check failed (restore it from a backup): " + problems);
    }
    return database;
  }

  Database(Database&& other) noexcept
      : db_(std::exchange(other.db_, nullptr)), path_(std::move(other.path_)) {}
  Database(const Database&) = delete;
  Database& operator=(const Database&) = delete;
  Database& operator=(Database&&) = delete;
  ~Database() { sqlite3_close(db_); }

  const std::string& path() const { return path_; }

  Status Exec(const std::string& sql) {
    char* error = nullptr;
    if (sqlite3_exec(db_, sql.c_str(), nullptr, nullptr, &error) != SQLITE_OK) {
      const std::string message = error ? error : sqlite3_errmsg(db_);
      sqlite3_free(error);
      // Not a database at all (a stray file) is the caller's input, not an internal error.
      return InvalidInput(path_ + ": " + message);
    }
    return Status::Ok();
  }

  StatusOr<Statement> Prepare(const std::string& sql) {
    sqlite3_stmt* stmt = nullptr;
    if (sqlite3_prepare_v2(db_, sql.c_str(), -1, &stmt, nullptr) != SQLITE_OK) {
      return Internal("sqlite: " + std::string(sqlite3_errmsg(db_)) + " in: " + sql);
    }
    return Statement(db_, stmt, sql);
  }

  int Changes() { return sqlite3_changes(db_); }

  // Runs body in one IMMEDIATE transaction: committed if it returns Ok, rolled back otherwise.
  Status Transaction(const std::function<Status()>& body) {
    VGM_RETURN_IF_ERROR(Exec("BEGIN IMMEDIATE"));
    Status status = body();
    if (status.ok()) status = Exec("COMMIT");
    if (!status.ok()) (void)Exec("ROLLBACK");
    return status;
  }

  // What an integrity pragma (quick_check, integrity_check) reports other than "ok", joined with
  // "; "; empty for a sound file.
  StatusOr<std::string> IntegrityProblems(const std::string& pragma) {
    VGM_ASSIGN_OR_RETURN(auto check, Prepare(pragma));
    std::string problems;
    while (true) {
      VGM_ASSIGN_OR_RETURN(bool row, check.Step());
      if (!row) break;
      const std::string line = check.Text(0);
      if (line != "ok") problems += (problems.empty() ? "" : "; ") + line;
    }
    return problems;
  }

  // The schema's objects (tables, indexes, triggers, views), "type name" -> their SQL text.
  StatusOr<std::map<std::string, std::string>> SchemaObjects() {
    VGM_ASSIGN_OR_RETURN(auto s, Prepare("SELECT type || ' ' || name, COALESCE(sql, '') FROM "
                                         "sqlite_master WHERE name NOT LIKE 'sqlite_%'"));
    std::map<std::string, std::string> objects;
    while (true) {
      VGM_ASSIGN_OR_RETURN(bool row, s.Step());
      if (!row) break;
      objects[s.Text(0)] = s.Text(1);
    }
    return objects;
  }

  // Whether this database's schema is exactly the one `build` makes in an empty database (the
  // migrations of its version): a table that is missing, added or altered by hand is refused
  // by name, before any call would trip over it.
  Status CheckSchema(const std::function<Status(Database&)>& build) {
    VGM_ASSIGN_OR_RETURN(Database reference, Open(":memory:"));
    VGM_RETURN_IF_ERROR(build(reference));
    VGM_ASSIGN_OR_RETURN(const auto expected, reference.SchemaObjects());
    VGM_ASSIGN_OR_RETURN(const auto found, SchemaObjects());
    for (const auto& [name, sql] : expected) {
      const auto it = found.find(name);
      if (it == found.end()) return InvalidInput(path_ + ": schema check: " + name + " is missing");
      if (it->second != sql) {
        return InvalidInput(path_ + ": schema check: " + name + " differs from this version's (" +
                            sql + "), found (" + it->second + ")");
      }
    }
    for (const auto& [name, sql] : found) {
      if (!expected.count(name)) {
        return InvalidInput(path_ + ": schema check: " + name + " is not part of this schema");
      }
    }
    return Status::Ok();
  }

  // Copies the whole database to a new file at `path` with SQLite's online backup, in one step:
  // one read transaction of the source, so the copy is a consistent snapshot while other
  // connections go on writing (WAL readers do not block writers). The copy then passes
  // PRAGMA integrity_check or is reported. Returns the pages copied.
  StatusOr<int> BackupTo(const std::string& path) {
    sqlite3* raw = nullptr;
    const int rc =
        sqlite3_open_v2(path.c_str(), &raw, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE, nullptr);
    Database copy(raw, path);
    if (rc != SQLITE_OK) {
      return InvalidInput(
          path + ": cannot create the backup: " + (raw ? sqlite3_errmsg(raw) : sqlite3_errstr(rc)));
    }
    sqlite3_backup* backup = sqlite3_backup_init(raw, "main", db_, "main");
    if (backup == nullptr) return InvalidInput(path + ": backup: " + sqlite3_errmsg(raw));
    const int step = sqlite3_backup_step(backup, -1);
    const int pages = sqlite3_backup_pagecount(backup);
    sqlite3_backup_finish(backup);
    if (step != SQLITE_DONE) {
      return InvalidInput(path + ": backup of " + path_ + " failed: " + sqlite3_errstr(step));
    }
    VGM_ASSIGN_OR_RETURN(const std::string problems,
                         copy.IntegrityProblems("PRAGMA integrity_check"));
    if (!problems.empty()) {
      return Internal(path + ": the backup fails its integrity check: " + problems);
    }
    return pages;
  }

  // Both databases keep small integers in a `meta (key, value)` table: sets one.
  Status SetMeta(const std::string& key, int64_t value) {
    VGM_ASSIGN_OR_RETURN(auto s, Prepare("INSERT INTO meta (key, value) VALUES (?, ?) ON "
                                         "CONFLICT (key) DO UPDATE SET value = excluded.value"));
    s.Bind(1, key);
    s.Bind(2, value);
    return s.Run();
  }

 private:
  Database(sqlite3* db, std::string path) : db_(db), path_(std::move(path)) {}
  sqlite3* db_;
  std::string path_;
};

}  // namespace vgm::sqlite

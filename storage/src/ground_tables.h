// What every repository of ground.db shares: the one connection, its lock, and what more than
// one of them does (an audit row, a plan's state, a proposal's row, the id just inserted). Each
// public method of a repository takes the lock once and runs one transaction; the *Locked helpers
// expect it held.
#pragma once

#include <algorithm>
#include <mutex>
#include <string>

#include "ground_rows.h"
#include "sqlite_util.h"
#include "vgm/common/clock.h"

namespace vgm {

struct GroundDatabase {
  explicit GroundDatabase(sqlite::Database database) : db(std::move(database)) {}
  std::mutex mutex;
  sqlite::Database db;
};

class GroundTables {
 protected:
  explicit GroundTables(GroundDatabase* database) : mutex_(database->mutex), db_(database->db) {}

  int64_t LastId() {
    auto s = db_.Prepare("SELECT last_insert_rowid()");
    VGM_CHECK(s.ok());
    const auto row = s->Step();
    VGM_CHECK(row.ok() && *row);
    return s->Int(0);
  }

  StatusOr<std::optional<StoredProposal>> FindProposalLocked(int64_t id) {
    VGM_ASSIGN_OR_RETURN(auto s,
                         db_.Prepare(std::string("SELECT ") + ground_rows::kProposalColumns +
                                     " FROM proposals WHERE id = ?"));
    s.Bind(1, id);
    VGM_ASSIGN_OR_RETURN(bool row, s.Step());
    if (!row) return std::optional<StoredProposal>();
    VGM_ASSIGN_OR_RETURN(StoredProposal proposal, ground_rows::ReadProposal(s));
    return std::optional<StoredProposal>(std::move(proposal));
  }

  Status UpdatePlanStateLocked(uint64_t sequence, PlanState state,
                               const std::string& rover_reason) {
    VGM_ASSIGN_OR_RETURN(auto s, db_.Prepare("UPDATE plans SET state = ?, rover_reason = ? "
                                             "WHERE sequence = ? AND state != ?"));
    const std::string name = ToString(state);
    s.Bind(1, name);
    s.Bind(2, rover_reason);
    s.Bind(3, static_cast<int64_t>(sequence));
    s.Bind(4, name);
    VGM_RETURN_IF_ERROR(s.Run());
    if (db_.Changes() == 0) return Status::Ok();
    return AuditLocked(
        "rover", "plan " + name,
        "sequence " + std::to_string(sequence) + (rover_reason.empty() ? "" : ": " + rover_reason));
  }

  Status AuditLocked(const std::string& user, const std::string& action,
                     const std::string& detail) {
    VGM_ASSIGN_OR_RETURN(auto s, db_.Prepare("INSERT INTO audit (unix_ms, user, action, detail) "
                                             "VALUES (?,?,?,?)"));
    s.Bind(1, UnixMs());
    s.Bind(2, user);
    s.Bind(3, action);
    s.Bind(4, detail);
    return s.Run();
  }

  StatusOr<int> CountLocked(const std::string& sql) {
    VGM_ASSIGN_OR_RETURN(auto s, db_.Prepare(sql));
    VGM_ASSIGN_OR_RETURN(bool row, s.Step());
    VGM_CHECK(row);
    return static_cast<int>(s.Int(0));
  }

  // `select` (ending in a WHERE clause's condition, its own parameters bound by `bind`, the
  // page's numbered from `first_parameter`) restricted to `page` by `key`: a `newest` page is
  // read newest first and put back in key order.
  template <typename Read, typename Bind>
  auto PageLocked(const std::string& select, const std::string& key, const PageRequest& page,
                  int first_parameter, Read read, Bind bind)
      -> decltype(sqlite::Rows(std::declval<sqlite::Statement&>(), read)) {
    const std::string sql =
        select + (page.newest ? " ORDER BY " + key + " DESC LIMIT ?"
                              : " AND " + key + " > ? ORDER BY " + key + " LIMIT ?");
    VGM_ASSIGN_OR_RETURN(auto s, db_.Prepare(sql));
    bind(s);
    int at = first_parameter;
    if (!page.newest) s.Bind(at++, page.after);
    s.Bind(at, int64_t{page.limit});
    auto rows = sqlite::Rows(s, read);
    if (rows.ok() && page.newest) std::reverse(rows->begin(), rows->end());
    return rows;
  }

  std::mutex& mutex_;
  sqlite::Database& db_;
};

}  // namespace vgm

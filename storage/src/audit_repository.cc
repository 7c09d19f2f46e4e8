#include "ground_repositories_sqlite.h"

namespace vgm {
namespace {

class SqliteAuditRepository final : public AuditRepository, GroundTables {
 public:
  explicit SqliteAuditRepository(GroundDatabase* database) : GroundTables(database) {}

  static AuditRecord ReadAudit(sqlite::Statement& r) {
    return AuditRecord{r.Int(0), r.Int(1), r.Text(2), r.Text(3), r.Text(4)};
  }

  Status Audit(const std::string& user, const std::string& action,
               const std::string& detail) override {
    std::lock_guard lock(mutex_);
    return db_.Transaction([&] { return AuditLocked(user, action, detail); });
  }

  StatusOr<std::vector<AuditRecord>> AuditAfter(int64_t after_id, int limit) override {
    std::lock_guard lock(mutex_);
    VGM_ASSIGN_OR_RETURN(auto s, db_.Prepare("SELECT id, unix_ms, user, action, detail FROM "
                                             "audit WHERE id > ? ORDER BY id LIMIT ?"));
    s.Bind(1, after_id);
    s.Bind(2, int64_t{limit});
    return sqlite::Rows(s, ReadAudit);
  }

  StatusOr<std::vector<AuditRecord>> AuditNewest(int limit) override {
    std::lock_guard lock(mutex_);
    VGM_ASSIGN_OR_RETURN(auto s, db_.Prepare("SELECT id, unix_ms, user, action, detail FROM "
                                             "(SELECT * FROM audit ORDER BY id DESC LIMIT ?) "
                                             "ORDER BY id"));
    s.Bind(1, int64_t{limit});
    return sqlite::Rows(s, ReadAudit);
  }
};

}  // namespace

std::unique_ptr<AuditRepository> MakeSqliteAuditRepository(GroundDatabase* database) {
  return std::make_unique<SqliteAuditRepository>(database);
}

}  // namespace vgm

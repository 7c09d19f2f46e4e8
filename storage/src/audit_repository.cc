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

  StatusOr<std::vector<AuditRecord>> AuditPage(const PageRequest& page) override {
    std::lock_guard lock(mutex_);
    return PageLocked("SELECT id, unix_ms, user, action, detail FROM audit WHERE 1", "id", page, 1,
                      ReadAudit, [](sqlite::Statement&) {});
  }
};

}  // namespace

std::unique_ptr<AuditRepository> MakeSqliteAuditRepository(GroundDatabase* database) {
  return std::make_unique<SqliteAuditRepository>(database);
}

}  // namespace vgm

#include "vgm/storage/ground_store.h"

#include <filesystem>
#include <mutex>

#include "ground_repositories_sqlite.h"

namespace vgm {
namespace {

Status Migrate(sqlite::Database& db) {
  VGM_ASSIGN_OR_RETURN(auto s, db.Prepare("PRAGMA user_version"));
  VGM_ASSIGN_OR_RETURN(bool row, s.Step());
  VGM_CHECK(row);
  const int64_t version = s.Int(0);
  const auto& migrations = ground_rows::Migrations();
  if (version > static_cast<int64_t>(migrations.size())) {
    return InvalidInput(db.path() + ": ground database schema version " + std::to_string(version) +
                        " is newer than this server's (" + std::to_string(migrations.size()) + ")");
  }
  for (size_t v = static_cast<size_t>(version); v < migrations.size(); ++v) {
    const Status committed = db.Transaction([&]() -> Status {
      VGM_RETURN_IF_ERROR(db.Exec(migrations[v]).WithContext("migration " + std::to_string(v + 1)));
      return db.Exec("PRAGMA user_version = " + std::to_string(v + 1));
    });
    if (!committed.ok()) return committed;
  }
  return Status::Ok();
}

}  // namespace

std::vector<Sample> SamplesOf(const std::vector<StoredSample>& stored) {
  std::vector<Sample> samples;
  samples.reserve(stored.size());
  for (const StoredSample& s : stored) samples.push_back(s.sample);
  return samples;
}

int GroundStore::SchemaVersion() { return static_cast<int>(ground_rows::Migrations().size()); }

StatusOr<std::unique_ptr<GroundStore>> GroundStore::Open(const std::string& path) {
  VGM_ASSIGN_OR_RETURN(sqlite::Database db, sqlite::Database::Open(path));
  VGM_RETURN_IF_ERROR(Migrate(db));
  VGM_RETURN_IF_ERROR(db.CheckSchema(Migrate));
  return std::unique_ptr<GroundStore>(
      new GroundStore(std::make_unique<GroundDatabase>(std::move(db))));
}

GroundStore::GroundStore(std::unique_ptr<GroundDatabase> database)
    : database_(std::move(database)),
      downlink_(MakeSqliteDownlinkRepository(database_.get())),
      observations_(MakeSqliteObservationRepository(database_.get())),
      models_(MakeSqliteModelRepository(database_.get())),
      targets_(MakeSqliteTargetRepository(database_.get())),
      plans_(MakeSqlitePlanRepository(database_.get())),
      audit_(MakeSqliteAuditRepository(database_.get())) {}

GroundStore::~GroundStore() = default;

StatusOr<int> GroundStore::Backup(const std::string& path) {
  if (std::filesystem::exists(path)) {
    return InvalidInput(path + ": exists; a backup is written to a new file, never over one");
  }
  std::lock_guard lock(database_->mutex);
  return database_->db.BackupTo(path);
}

Status GroundStore::ProbeWritable() {
  std::lock_guard lock(database_->mutex);
  return database_->db.SetMeta("health_probe_unix_ms", UnixMs());
}

}  // namespace vgm

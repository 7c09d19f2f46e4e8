#include "ground_repositories_sqlite.h"

namespace vgm {
namespace {

using ground_rows::FormatVector;
using ground_rows::kReadingColumns;
using ground_rows::ReadReading;

class SqliteDownlinkRepository final : public DownlinkRepository, GroundTables {
 public:
  explicit SqliteDownlinkRepository(GroundDatabase* database) : GroundTables(database) {}

  Status StoreDownlink(const DownlinkBatch& batch) override {
    std::lock_guard lock(mutex_);
    return db_.Transaction([&]() -> Status {
      for (const GroundImage& image : batch.images) {
        VGM_ASSIGN_OR_RETURN(
            auto s, db_.Prepare("INSERT OR IGNORE INTO images (plan_sequence, pose_index, camera, "
                                "cursor, sha256, png, ok, reason, received_unix_ms) VALUES "
                                "(?,?,?,?,?,?,?,?,?)"));
        s.Bind(1, static_cast<int64_t>(image.plan_sequence));
        s.Bind(2, int64_t{image.pose_index});
        s.Bind(3, image.camera);
        s.Bind(4, static_cast<int64_t>(image.cursor));
        s.Bind(5, image.sha256);
        s.BindBlob(6, image.png);
        s.Bind(7, int64_t{image.ok ? 1 : 0});
        s.Bind(8, image.reason);
        s.Bind(9, image.received_unix_ms);
        VGM_RETURN_IF_ERROR(s.Run());
        if (!image.ok && db_.Changes() == 1) {
          VGM_RETURN_IF_ERROR(AuditLocked("groundd", "image refused",
                                          "plan " + std::to_string(image.plan_sequence) + " pose " +
                                              std::to_string(image.pose_index) + " " +
                                              image.camera + ": " + image.reason));
        }
      }
      for (const GroundReading& r : batch.readings) {
        VGM_ASSIGN_OR_RETURN(
            auto s,
            db_.Prepare("INSERT OR IGNORE INTO readings (plan_sequence, pose_index, "
                        "q_commanded, q_measured, unix_ms, approach) VALUES (?,?,?,?,?,?)"));
        s.Bind(1, static_cast<int64_t>(r.plan_sequence));
        s.Bind(2, int64_t{r.pose_index});
        s.Bind(3, FormatVector(r.q_commanded));
        s.Bind(4, FormatVector(r.q_measured));
        s.Bind(5, r.unix_ms);
        s.Bind(6, FormatVector(r.approach));
        VGM_RETURN_IF_ERROR(s.Run());
      }
      for (const GroundOutcome& o : batch.outcomes) {
        VGM_ASSIGN_OR_RETURN(
            auto s,
            db_.Prepare("INSERT OR IGNORE INTO outcomes (cursor, plan_sequence, state, "
                        "reason, poses_done, poses_total, unix_ms) VALUES (?,?,?,?,?,?,?)"));
        s.Bind(1, static_cast<int64_t>(o.cursor));
        s.Bind(2, static_cast<int64_t>(o.plan_sequence));
        s.Bind(3, ToString(o.state));
        s.Bind(4, o.reason);
        s.Bind(5, int64_t{o.poses_done});
        s.Bind(6, int64_t{o.poses_total});
        s.Bind(7, o.unix_ms);
        VGM_RETURN_IF_ERROR(s.Run());
        if (db_.Changes() == 0) continue;
        VGM_RETURN_IF_ERROR(UpdatePlanStateLocked(o.plan_sequence, o.state, o.reason));
      }
      VGM_ASSIGN_OR_RETURN(
          auto s, db_.Prepare("INSERT INTO meta (key, value) VALUES ('downlink_cursor', ?) ON "
                              "CONFLICT (key) DO UPDATE SET value = MAX(value, excluded.value)"));
      s.Bind(1, static_cast<int64_t>(batch.cursor));
      return s.Run();
    });
  }

  StatusOr<uint64_t> DownlinkCursor() override {
    std::lock_guard lock(mutex_);
    VGM_ASSIGN_OR_RETURN(auto s,
                         db_.Prepare("SELECT value FROM meta WHERE key = 'downlink_cursor'"));
    VGM_ASSIGN_OR_RETURN(bool row, s.Step());
    return row ? static_cast<uint64_t>(s.Int(0)) : uint64_t{0};
  }

  Status NoteRoverSol(int64_t sol) override {
    std::lock_guard lock(mutex_);
    return db_.SetMeta("rover_sol", sol);
  }

  StatusOr<std::optional<int64_t>> LastRoverSol() override {
    std::lock_guard lock(mutex_);
    VGM_ASSIGN_OR_RETURN(auto s, db_.Prepare("SELECT value FROM meta WHERE key = 'rover_sol'"));
    VGM_ASSIGN_OR_RETURN(bool row, s.Step());
    return row ? std::optional<int64_t>(s.Int(0)) : std::nullopt;
  }

  StatusOr<std::optional<GroundReading>> LastReading() override {
    std::lock_guard lock(mutex_);
    VGM_ASSIGN_OR_RETURN(auto s, db_.Prepare(std::string("SELECT ") + kReadingColumns +
                                             " FROM readings ORDER BY plan_sequence DESC, "
                                             "pose_index DESC LIMIT 1"));
    VGM_ASSIGN_OR_RETURN(bool row, s.Step());
    if (!row) return std::optional<GroundReading>();
    VGM_ASSIGN_OR_RETURN(GroundReading r, ReadReading(s));
    return std::optional<GroundReading>(std::move(r));
  }
};

}  // namespace

std::unique_ptr<DownlinkRepository> MakeSqliteDownlinkRepository(GroundDatabase* database) {
  return std::make_unique<SqliteDownlinkRepository>(database);
}

}  // namespace vgm

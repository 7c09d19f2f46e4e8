#include "vgm/storage/rover_store.h"

#include <sqlite3.h>

#include <limits>
#include <mutex>

#include "sqlite_util.h"
#include "vgm/common/clock.h"

namespace vgm {

namespace {

// 2: sequences stored order-preserving (StoredSequence); 1 stored them as signed integers.
constexpr int kSchemaVersion = 2;

// Plan sequences are unsigned 64-bit; SQLite's integers are signed. Flipping the top bit maps
// [0, 2^64) onto [-2^63, 2^63) in the same order, so MAX, ORDER BY and comparisons in SQL stay
// right for every sequence (a plain cast would put 2^63 + 7 below 3).
int64_t StoredSequence(uint64_t sequence) {
  return static_cast<int64_t>(sequence ^ (uint64_t{1} << 63));
}
uint64_t SequenceFromStored(int64_t stored) {
  return static_cast<uint64_t>(stored) ^ (uint64_t{1} << 63);
}

// Version 1 -> 2: every sequence in its new form (a v1 sequence was below 2^63 or misordered
// already; adding -2^63 is the bit flip for those, with no overflow).
constexpr char kMigrateToVersion2[] = R"sql(
UPDATE plans SET sequence = sequence + (-9223372036854775807 - 1);
UPDATE outbox SET plan_sequence = plan_sequence + (-9223372036854775807 - 1);
)sql";

constexpr char kSchema[] = R"sql(
CREATE TABLE IF NOT EXISTS plans (
  sequence INTEGER PRIMARY KEY,
  sol INTEGER NOT NULL,
  plan_id TEXT NOT NULL,
  state INTEGER NOT NULL CHECK (state BETWEEN 1 AND 5),
  reason TEXT NOT NULL,
  poses_done INTEGER NOT NULL,
  poses_total INTEGER NOT NULL,
  received_unix_ms INTEGER NOT NULL,
  started_unix_ms INTEGER NOT NULL,
  finished_unix_ms INTEGER NOT NULL,
  signed_plan BLOB NOT NULL
);
CREATE INDEX IF NOT EXISTS plans_by_state ON plans (state, sol);
CREATE TABLE IF NOT EXISTS outbox (
  cursor INTEGER PRIMARY KEY AUTOINCREMENT,
  kind TEXT NOT NULL CHECK (kind IN ('outcome', 'reading', 'image')),
  plan_sequence INTEGER NOT NULL,
  pose_index INTEGER NOT NULL,
  camera TEXT NOT NULL,
  payload BLOB NOT NULL
);
CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value INTEGER NOT NULL);
)sql";

constexpr char kPlanColumns[] =
    "sequence, sol, plan_id, state, reason, poses_done, poses_total, received_unix_ms, "
    "started_unix_ms, finished_unix_ms, signed_plan";
// The same row without the signed bytes, for listings (status is asked for often).
constexpr char kListColumns[] =
    "sequence, sol, plan_id, state, reason, poses_done, poses_total, received_unix_ms, "
    "started_unix_ms, finished_unix_ms, X''";

StatusOr<StoredPlan> ReadPlan(sqlite::Statement& s) {
  StoredPlan p;
  p.sequence = SequenceFromStored(s.Int(0));
  p.sol = s.Int(1);
  p.plan_id = s.Text(2);
  const std::optional<PlanState> state = RoverPlanState(static_cast<int>(s.Int(3)));
  if (!state) {
    return Internal("rover.db: table plans, row " + std::to_string(p.sequence) +
                    ": column 'state': " + std::to_string(s.Int(3)) + " is not a plan state");
  }
  p.state = *state;
  p.reason = s.Text(4);
  p.poses_done = static_cast<int>(s.Int(5));
  p.poses_total = static_cast<int>(s.Int(6));
  p.received_unix_ms = s.Int(7);
  p.started_unix_ms = s.Int(8);
  p.finished_unix_ms = s.Int(9);
  p.signed_plan = s.Blob(10);
  return p;
}

class SqliteRoverStore final : public RoverStore {
 public:
  explicit SqliteRoverStore(sqlite::Database db) : db_(std::move(db)) {}

  Status Migrate() {
    VGM_RETURN_IF_ERROR(db_.Exec(kSchema));
    VGM_ASSIGN_OR_RETURN(auto version, GetValue("schema_version"));
    if (!version) return SetValue("schema_version", kSchemaVersion);
    if (*version == 1) {
      const Status migrated = db_.Transaction([&]() -> Status {
        VGM_RETURN_IF_ERROR(db_.Exec(kMigrateToVersion2));
        return SetValue("schema_version", 2);
      });
      if (!migrated.ok()) return migrated.WithContext(db_.path() + ": migrating to version 2");
      version = 2;
    }
    if (*version != kSchemaVersion) {
      return InvalidInput(db_.path() + ": rover database schema version " +
                          std::to_string(*version) + ", this daemon knows " +
                          std::to_string(kSchemaVersion));
    }
    return Status::Ok();
  }

  Status CheckSchema() {
    return db_.CheckSchema([](sqlite::Database& reference) { return reference.Exec(kSchema); });
  }

  Status InsertPlan(const StoredPlan& plan, const std::vector<OutboxRecord>& records) override {
    std::lock_guard lock(mutex_);
    return db_.Transaction([&]() -> Status {
      VGM_ASSIGN_OR_RETURN(auto s, db_.Prepare(std::string("INSERT INTO plans (") + kPlanColumns +
                                               ") VALUES (?,?,?,?,?,?,?,?,?,?,?)"));
      BindPlan(s, plan);
      VGM_RETURN_IF_ERROR(s.Run());
      return AppendLocked(records);
    });
  }

  Status UpdatePlan(const StoredPlan& plan, const std::vector<OutboxRecord>& records) override {
    std::lock_guard lock(mutex_);
    return db_.Transaction([&]() -> Status {
      VGM_ASSIGN_OR_RETURN(auto s,
                           db_.Prepare("UPDATE plans SET state=?, reason=?, poses_done=?, "
                                       "started_unix_ms=?, finished_unix_ms=? WHERE sequence=?"));
      s.Bind(1, static_cast<int64_t>(plan.state));
      s.Bind(2, plan.reason);
      s.Bind(3, int64_t{plan.poses_done});
      s.Bind(4, plan.started_unix_ms);
      s.Bind(5, plan.finished_unix_ms);
      s.Bind(6, StoredSequence(plan.sequence));
      VGM_RETURN_IF_ERROR(s.Run());
      if (db_.Changes() != 1) {
        return Internal("plan " + std::to_string(plan.sequence) + " is not in the rover database");
      }
      return AppendLocked(records);
    });
  }

  Status Append(const std::vector<OutboxRecord>& records) override {
    std::lock_guard lock(mutex_);
    return db_.Transaction([&] { return AppendLocked(records); });
  }

  StatusOr<std::optional<StoredPlan>> FindPlan(uint64_t sequence) override {
    std::lock_guard lock(mutex_);
    VGM_ASSIGN_OR_RETURN(auto s, db_.Prepare(std::string("SELECT ") + kPlanColumns +
                                             " FROM plans WHERE sequence=?"));
    s.Bind(1, StoredSequence(sequence));
    VGM_ASSIGN_OR_RETURN(bool row, s.Step());
    if (!row) return std::optional<StoredPlan>();
    VGM_ASSIGN_OR_RETURN(StoredPlan plan, ReadPlan(s));
    return std::optional<StoredPlan>(std::move(plan));
  }

  StatusOr<std::vector<StoredPlan>> Plans(std::optional<PlanState> state) override {
    std::lock_guard lock(mutex_);
    VGM_ASSIGN_OR_RETURN(auto s,
                         db_.Prepare(std::string("SELECT ") + kListColumns + " FROM plans" +
                                     (state ? " WHERE state=?" : "") + " ORDER BY sequence"));
    if (state) s.Bind(1, static_cast<int64_t>(*state));
    return sqlite::Rows(s, ReadPlan);
  }

  StatusOr<uint64_t> HighestSequence() override {
    std::lock_guard lock(mutex_);
    VGM_ASSIGN_OR_RETURN(auto s, db_.Prepare("SELECT COALESCE(MAX(sequence), ?) FROM plans"));
    s.Bind(1, StoredSequence(0));
    VGM_ASSIGN_OR_RETURN(bool row, s.Step());
    VGM_CHECK(row);
    return SequenceFromStored(s.Int(0));
  }

  StatusOr<std::vector<OutboxRecord>> OutboxAfter(uint64_t cursor, uint32_t limit) override {
    std::lock_guard lock(mutex_);
    VGM_ASSIGN_OR_RETURN(
        auto s, db_.Prepare("SELECT cursor, kind, plan_sequence, pose_index, camera, "
                            "payload FROM outbox WHERE cursor > ? ORDER BY cursor LIMIT ?"));
    // Cursors come from SQLite's rowids: none is beyond 2^63 - 1.
    if (cursor > static_cast<uint64_t>(std::numeric_limits<int64_t>::max())) {
      return std::vector<OutboxRecord>();
    }
    s.Bind(1, static_cast<int64_t>(cursor));
    s.Bind(2, limit == 0 ? int64_t{-1} : int64_t{limit});
    std::vector<OutboxRecord> records;
    while (true) {
      VGM_ASSIGN_OR_RETURN(bool row, s.Step());
      if (!row) break;
      OutboxRecord r;
      r.cursor = static_cast<uint64_t>(s.Int(0));
      r.kind = s.Text(1);
      r.plan_sequence = SequenceFromStored(s.Int(2));
      r.pose_index = static_cast<int>(s.Int(3));
      r.camera = s.Text(4);
      r.payload = s.Blob(5);
      records.push_back(std::move(r));
    }
    return records;
  }

  StatusOr<uint64_t> LastCursor() override {
    std::lock_guard lock(mutex_);
    VGM_ASSIGN_OR_RETURN(auto s, db_.Prepare("SELECT COALESCE(MAX(cursor), 0) FROM outbox"));
    VGM_ASSIGN_OR_RETURN(bool row, s.Step());
    VGM_CHECK(row);
    return static_cast<uint64_t>(s.Int(0));
  }

  Status ProbeWritable() override { return SetValue("health_probe_unix_ms", UnixMs()); }

  StatusOr<std::optional<int64_t>> GetValue(const std::string& key) override {
    std::lock_guard lock(mutex_);
    VGM_ASSIGN_OR_RETURN(auto s, db_.Prepare("SELECT value FROM meta WHERE key=?"));
    s.Bind(1, key);
    VGM_ASSIGN_OR_RETURN(bool row, s.Step());
    if (!row) return std::optional<int64_t>();
    return std::optional<int64_t>(s.Int(0));
  }

  Status SetValue(const std::string& key, int64_t value) override {
    std::lock_guard lock(mutex_);
    return db_.SetMeta(key, value);
  }

 private:
  static void BindPlan(sqlite::Statement& s, const StoredPlan& p) {
    s.Bind(1, StoredSequence(p.sequence));
    s.Bind(2, p.sol);
    s.Bind(3, p.plan_id);
    s.Bind(4, static_cast<int64_t>(p.state));
    s.Bind(5, p.reason);
    s.Bind(6, int64_t{p.poses_done});
    s.Bind(7, int64_t{p.poses_total});
    s.Bind(8, p.received_unix_ms);
    s.Bind(9, p.started_unix_ms);
    s.Bind(10, p.finished_unix_ms);
    s.BindBlob(11, p.signed_plan);
  }

  Status AppendLocked(const std::vector<OutboxRecord>& records) {
    for (const OutboxRecord& r : records) {
      VGM_ASSIGN_OR_RETURN(auto s, db_.Prepare("INSERT INTO outbox (kind, plan_sequence, "
                                               "pose_index, camera, payload) VALUES (?,?,?,?,?)"));
      s.Bind(1, r.kind);
      s.Bind(2, StoredSequence(r.plan_sequence));
      s.Bind(3, int64_t{r.pose_index});
      s.Bind(4, r.camera);
      s.BindBlob(5, r.payload);
      VGM_RETURN_IF_ERROR(s.Run());
    }
    return Status::Ok();
  }

  std::mutex mutex_;  // one connection, shared by the gRPC threads and the executor
  sqlite::Database db_;
};

}  // namespace

StatusOr<std::unique_ptr<RoverStore>> RoverStore::Open(const std::string& path) {
  VGM_ASSIGN_OR_RETURN(sqlite::Database db, sqlite::Database::Open(path));
  auto store = std::make_unique<SqliteRoverStore>(std::move(db));
  VGM_RETURN_IF_ERROR(store->Migrate());
  VGM_RETURN_IF_ERROR(store->CheckSchema());
  return std::unique_ptr<RoverStore>(std::move(store));
}

}  // namespace vgm

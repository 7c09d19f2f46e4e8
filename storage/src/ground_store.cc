#include "vgm/storage/ground_store.h"

#include <sqlite3.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <mutex>
#include <nlohmann/json.hpp>

#include "sqlite_util.h"
#include "vgm/common/clock.h"
#include "vgm/io/text.h"

namespace vgm {
namespace {

// Each migration takes the schema from version i to i + 1; a database records its version in
// PRAGMA user_version. Never edit a released migration: add the next one.
const std::vector<std::string>& Migrations() {
  static const std::vector<std::string> migrations = {
      R"sql(
CREATE TABLE images (
  id INTEGER PRIMARY KEY,
  plan_sequence INTEGER NOT NULL,
  pose_index INTEGER NOT NULL,
  camera TEXT NOT NULL CHECK (camera IN ('left', 'right')),
  cursor INTEGER NOT NULL,
  sha256 TEXT NOT NULL,
  png BLOB NOT NULL,
  ok INTEGER NOT NULL CHECK (ok IN (0, 1)),
  reason TEXT NOT NULL,
  received_unix_ms INTEGER NOT NULL,
  UNIQUE (plan_sequence, pose_index, camera)
);
CREATE TABLE readings (
  plan_sequence INTEGER NOT NULL,
  pose_index INTEGER NOT NULL,
  q_commanded TEXT NOT NULL,
  q_measured TEXT NOT NULL,
  unix_ms INTEGER NOT NULL,
  PRIMARY KEY (plan_sequence, pose_index)
);
CREATE TABLE outcomes (
  cursor INTEGER PRIMARY KEY,
  plan_sequence INTEGER NOT NULL,
  state TEXT NOT NULL,
  reason TEXT NOT NULL,
  poses_done INTEGER NOT NULL,
  poses_total INTEGER NOT NULL,
  unix_ms INTEGER NOT NULL
);
CREATE TABLE detections (
  image_id INTEGER PRIMARY KEY REFERENCES images (id),
  found INTEGER NOT NULL CHECK (found IN (0, 1)),
  u REAL NOT NULL,
  v REAL NOT NULL,
  confidence REAL NOT NULL,
  reason TEXT NOT NULL
);
CREATE TABLE samples (
  id INTEGER PRIMARY KEY,
  plan_sequence INTEGER NOT NULL,
  pose_index INTEGER NOT NULL,
  target_id INTEGER NOT NULL,
  q TEXT NOT NULL,
  ul REAL NOT NULL, vl REAL NOT NULL, ur REAL NOT NULL, vr REAL NOT NULL,
  UNIQUE (plan_sequence, pose_index)
);
CREATE INDEX samples_by_target ON samples (target_id, id);
CREATE TABLE correction_vectors (
  sample_id INTEGER PRIMARY KEY REFERENCES samples (id),
  x REAL NOT NULL, y REAL NOT NULL, z REAL NOT NULL,
  dx REAL NOT NULL, dy REAL NOT NULL, dz REAL NOT NULL
);
CREATE TABLE models (
  id INTEGER PRIMARY KEY,
  algorithm TEXT NOT NULL,
  sample_count INTEGER NOT NULL,
  last_sample_id INTEGER NOT NULL,
  files TEXT NOT NULL,
  report TEXT NOT NULL,
  residual_before REAL NOT NULL,
  residual_after REAL NOT NULL,
  residual_unit TEXT NOT NULL,
  created_unix_ms INTEGER NOT NULL
);
CREATE INDEX models_by_algorithm ON models (algorithm, id);
CREATE TABLE targets (
  id INTEGER PRIMARY KEY,
  name TEXT NOT NULL UNIQUE,
  ul REAL NOT NULL, vl REAL NOT NULL, ur REAL NOT NULL, vr REAL NOT NULL,
  correlation_score REAL NOT NULL,
  designated_by TEXT NOT NULL,
  image_plan INTEGER NOT NULL,
  image_pose INTEGER NOT NULL,
  x REAL NOT NULL, y REAL NOT NULL, z REAL NOT NULL,
  created_unix_ms INTEGER NOT NULL
);
CREATE TABLE proposals (
  id INTEGER PRIMARY KEY,
  target_id INTEGER NOT NULL REFERENCES targets (id),
  algorithm TEXT NOT NULL,
  model_id INTEGER NOT NULL REFERENCES models (id),
  online_samples INTEGER NOT NULL,
  q TEXT NOT NULL,
  predicted_residual_mm REAL NOT NULL,
  status TEXT NOT NULL CHECK (status IN ('open', 'approved', 'rejected')),
  note TEXT NOT NULL,
  created_unix_ms INTEGER NOT NULL
);
CREATE INDEX proposals_by_target ON proposals (target_id, id);
CREATE TABLE decisions (
  id INTEGER PRIMARY KEY,
  proposal_id INTEGER NOT NULL,
  target_id INTEGER NOT NULL,
  user TEXT NOT NULL,
  approve INTEGER NOT NULL CHECK (approve IN (0, 1)),
  reason TEXT NOT NULL,
  unix_ms INTEGER NOT NULL
);
CREATE TABLE plans (
  sequence INTEGER PRIMARY KEY,
  sol INTEGER NOT NULL,
  plan_id TEXT NOT NULL UNIQUE,
  kind TEXT NOT NULL CHECK (kind IN ('calibration', 'move')),
  proposal_id INTEGER NOT NULL,
  target_id INTEGER NOT NULL,
  approved_by TEXT NOT NULL,
  reason TEXT NOT NULL,
  signed_plan BLOB NOT NULL,
  state TEXT NOT NULL,
  rover_reason TEXT NOT NULL,
  poses INTEGER NOT NULL,
  created_unix_ms INTEGER NOT NULL
);
-- At most one live plan per sol: the database, not the server's threads, decides a race.
CREATE UNIQUE INDEX plans_one_per_sol ON plans (sol) WHERE state != 'rejected';
CREATE TABLE audit (
  id INTEGER PRIMARY KEY AUTOINCREMENT,
  unix_ms INTEGER NOT NULL,
  user TEXT NOT NULL,
  action TEXT NOT NULL,
  detail TEXT NOT NULL
);
CREATE TRIGGER audit_append_only_update BEFORE UPDATE ON audit
  BEGIN SELECT RAISE(ABORT, 'the audit log is append-only'); END;
CREATE TRIGGER audit_append_only_delete BEFORE DELETE ON audit
  BEGIN SELECT RAISE(ABORT, 'the audit log is append-only'); END;
CREATE TABLE meta (key TEXT PRIMARY KEY, value INTEGER NOT NULL);
)sql",
      // 2: where each proposal expects the fiducial, for the review client's overlay.
      R"sql(
ALTER TABLE proposals ADD COLUMN predicted TEXT NOT NULL DEFAULT '';
-- A plan's progress is read per plan on every timeline.
CREATE INDEX outcomes_by_plan ON outcomes (plan_sequence, cursor);
)sql",
  };
  return migrations;
}

std::string FormatVector(const Eigen::VectorXd& q) {
  std::string out;
  char number[32];
  for (int i = 0; i < q.size(); ++i) {
    std::snprintf(number, sizeof(number), "%.17g", q[i]);
    if (i > 0) out += ',';
    out += number;
  }
  return out;
}

// A damaged row is an error naming the table, the row and the column, never an exception.
// `row` names the row by its key ("7", "plan 3 pose 2").
Status Damaged(const std::string& table, const std::string& row, const std::string& column,
               const std::string& what) {
  return Internal("ground.db: table " + table + ", row " + row + ": column '" + column +
                  "': " + what);
}

StatusOr<Eigen::VectorXd> ParseVector(const std::string& text, const std::string& table,
                                      const std::string& row, const std::string& column) {
  std::vector<double> values;
  if (!text.empty()) {
    for (std::string_view cell : Split(text, ',')) {
      const std::optional<double> value = ParseDouble(cell);
      if (!value || !std::isfinite(*value)) {
        return Damaged(table, row, column, "'" + std::string(cell) + "' is not a finite number");
      }
      values.push_back(*value);
    }
  }
  return Eigen::VectorXd(
      Eigen::Map<Eigen::VectorXd>(values.data(), static_cast<Eigen::Index>(values.size())));
}

bool IsUniqueViolation(const Status& status) {
  return status.message().find("UNIQUE constraint failed") != std::string::npos;
}

constexpr char kImageColumns[] =
    "id, plan_sequence, pose_index, camera, cursor, sha256, png, ok, reason, received_unix_ms";
constexpr char kPlanColumns[] =
    "sequence, sol, plan_id, kind, proposal_id, target_id, approved_by, reason, signed_plan, "
    "state, rover_reason, poses, created_unix_ms";
constexpr char kProposalColumns[] =
    "id, target_id, algorithm, model_id, online_samples, q, predicted_residual_mm, status, note, "
    "created_unix_ms, predicted";

// A proposal's prediction as 22 numbers: p (3), its covariance (9, row-major), then per camera
// the pixel (2) and its covariance (uu, uv, vv); empty when there is none.
constexpr int kPredictedNumbers = 22;

std::string FormatPredicted(const std::optional<PredictedFiducial>& predicted) {
  if (!predicted) return "";
  Eigen::VectorXd x(kPredictedNumbers);
  x.segment<3>(0) = predicted->p_Rover;
  for (int r = 0; r < 3; ++r) x.segment<3>(3 + 3 * r) = predicted->covariance_m2.row(r);
  int i = 12;
  for (const ImagePrediction* image : {&predicted->left, &predicted->right}) {
    x.segment<2>(i) = image->uv;
    x[i + 2] = image->covariance_px2(0, 0);
    x[i + 3] = image->covariance_px2(0, 1);
    x[i + 4] = image->covariance_px2(1, 1);
    i += 5;
  }
  return FormatVector(x);
}

StatusOr<std::optional<PredictedFiducial>> ParsePredicted(const std::string& text,
                                                          const std::string& row) {
  VGM_ASSIGN_OR_RETURN(const Eigen::VectorXd x, ParseVector(text, "proposals", row, "predicted"));
  if (x.size() == 0) return std::optional<PredictedFiducial>();
  if (x.size() != kPredictedNumbers) {
    return Damaged("proposals", row, "predicted",
                   std::to_string(x.size()) + " numbers, not " + std::to_string(kPredictedNumbers));
  }
  PredictedFiducial p;
  p.p_Rover = x.segment<3>(0);
  for (int r = 0; r < 3; ++r) p.covariance_m2.row(r) = x.segment<3>(3 + 3 * r);
  int i = 12;
  for (ImagePrediction* image : {&p.left, &p.right}) {
    image->uv = x.segment<2>(i);
    image->covariance_px2 << x[i + 2], x[i + 3], x[i + 3], x[i + 4];
    i += 5;
  }
  return std::optional<PredictedFiducial>(p);
}
constexpr char kTargetColumns[] =
    "id, name, ul, vl, ur, vr, correlation_score, designated_by, image_plan, image_pose, x, y, z, "
    "created_unix_ms";
constexpr char kModelColumns[] =
    "id, algorithm, sample_count, last_sample_id, files, report, residual_before, residual_after, "
    "residual_unit, created_unix_ms";

GroundImage ReadImage(sqlite::Statement& s, int c = 0) {
  GroundImage i;
  i.id = s.Int(c);
  i.plan_sequence = static_cast<uint64_t>(s.Int(c + 1));
  i.pose_index = static_cast<int>(s.Int(c + 2));
  i.camera = s.Text(c + 3);
  i.cursor = static_cast<uint64_t>(s.Int(c + 4));
  i.sha256 = s.Text(c + 5);
  i.png = s.Blob(c + 6);
  i.ok = s.Int(c + 7) != 0;
  i.reason = s.Text(c + 8);
  i.received_unix_ms = s.Int(c + 9);
  return i;
}

StatusOr<GroundPlan> ReadPlan(sqlite::Statement& s) {
  GroundPlan p;
  p.sequence = static_cast<uint64_t>(s.Int(0));
  p.sol = s.Int(1);
  p.plan_id = s.Text(2);
  p.kind = s.Text(3);
  p.proposal_id = s.Int(4);
  p.target_id = s.Int(5);
  p.approved_by = s.Text(6);
  p.reason = s.Text(7);
  p.signed_plan = s.Blob(8);
  const std::string state = s.Text(9);
  const std::optional<PlanState> parsed = ParsePlanState(state);
  if (!parsed) {
    return Damaged("plans", std::to_string(p.sequence), "state",
                   "'" + state + "' is not a plan state");
  }
  p.state = *parsed;
  p.rover_reason = s.Text(10);
  p.poses = static_cast<int>(s.Int(11));
  p.created_unix_ms = s.Int(12);
  return p;
}

StatusOr<StoredProposal> ReadProposal(sqlite::Statement& s) {
  StoredProposal p;
  p.id = s.Int(0);
  p.target_id = s.Int(1);
  p.algorithm = s.Text(2);
  p.model_id = s.Int(3);
  p.online_samples = static_cast<int>(s.Int(4));
  VGM_ASSIGN_OR_RETURN(p.q, ParseVector(s.Text(5), "proposals", std::to_string(p.id), "q"));
  p.predicted_residual_mm = s.Double(6);
  p.status = s.Text(7);
  p.note = s.Text(8);
  p.created_unix_ms = s.Int(9);
  VGM_ASSIGN_OR_RETURN(p.predicted, ParsePredicted(s.Text(10), std::to_string(p.id)));
  return p;
}

GroundTarget ReadTarget(sqlite::Statement& s) {
  GroundTarget t;
  t.id = s.Int(0);
  t.name = s.Text(1);
  t.uv_left = {s.Double(2), s.Double(3)};
  t.uv_right = {s.Double(4), s.Double(5)};
  t.correlation_score = s.Double(6);
  t.designated_by = s.Text(7);
  t.image_plan = static_cast<uint64_t>(s.Int(8));
  t.image_pose = static_cast<int>(s.Int(9));
  t.p_Rover = {s.Double(10), s.Double(11), s.Double(12)};
  t.created_unix_ms = s.Int(13);
  return t;
}

StatusOr<StoredModel> ReadModel(sqlite::Statement& s) {
  StoredModel m;
  m.id = s.Int(0);
  m.algorithm = s.Text(1);
  m.sample_count = static_cast<int>(s.Int(2));
  m.last_sample_id = s.Int(3);
  const nlohmann::json files =
      nlohmann::json::parse(s.Text(4), nullptr, /*allow_exceptions=*/false);
  if (!files.is_object())
    return Damaged("models", std::to_string(m.id), "files", "not a JSON object");
  for (const auto& [name, content] : files.items()) {
    if (!content.is_string()) {
      return Damaged("models", std::to_string(m.id), "files",
                     "entry '" + name + "' is not a string");
    }
    m.files[name] = content.get<std::string>();
  }
  m.report_json = s.Text(5);
  m.residual_before = s.Double(6);
  m.residual_after = s.Double(7);
  m.residual_unit = s.Text(8);
  m.created_unix_ms = s.Int(9);
  return m;
}

StatusOr<StoredSample> ReadSample(sqlite::Statement& s) {
  StoredSample out;
  out.id = s.Int(0);
  out.plan_sequence = static_cast<uint64_t>(s.Int(1));
  out.pose_index = static_cast<int>(s.Int(2));
  out.target_id = s.Int(3);
  VGM_ASSIGN_OR_RETURN(out.sample.q,
                       ParseVector(s.Text(4), "samples", std::to_string(out.id), "q"));
  out.sample.uv_left = {s.Double(5), s.Double(6)};
  out.sample.uv_right = {s.Double(7), s.Double(8)};
  return out;
}

constexpr char kSampleColumns[] = "id, plan_sequence, pose_index, target_id, q, ul, vl, ur, vr";

}  // namespace

std::vector<Sample> SamplesOf(const std::vector<StoredSample>& stored) {
  std::vector<Sample> samples;
  samples.reserve(stored.size());
  for (const StoredSample& s : stored) samples.push_back(s.sample);
  return samples;
}

namespace {

class SqliteGroundStore final : public GroundStore {
 public:
  explicit SqliteGroundStore(sqlite::Database db) : db_(std::move(db)) {}

  Status Migrate() {
    VGM_ASSIGN_OR_RETURN(auto s, db_.Prepare("PRAGMA user_version"));
    VGM_ASSIGN_OR_RETURN(bool row, s.Step());
    VGM_CHECK(row);
    const int64_t version = s.Int(0);
    const auto& migrations = Migrations();
    if (version > static_cast<int64_t>(migrations.size())) {
      return InvalidInput(db_.path() + ": ground database schema version " +
                          std::to_string(version) + " is newer than this server's (" +
                          std::to_string(migrations.size()) + ")");
    }
    for (size_t v = static_cast<size_t>(version); v < migrations.size(); ++v) {
      const Status committed = db_.Transaction([&]() -> Status {
        VGM_RETURN_IF_ERROR(
            db_.Exec(migrations[v]).WithContext("migration " + std::to_string(v + 1)));
        return db_.Exec("PRAGMA user_version = " + std::to_string(v + 1));
      });
      if (!committed.ok()) return committed;
    }
    return Status::Ok();
  }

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
            auto s, db_.Prepare("INSERT OR IGNORE INTO readings (plan_sequence, pose_index, "
                                "q_commanded, q_measured, unix_ms) VALUES (?,?,?,?,?)"));
        s.Bind(1, static_cast<int64_t>(r.plan_sequence));
        s.Bind(2, int64_t{r.pose_index});
        s.Bind(3, FormatVector(r.q_commanded));
        s.Bind(4, FormatVector(r.q_measured));
        s.Bind(5, r.unix_ms);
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

  Status ProbeWritable() override {
    std::lock_guard lock(mutex_);
    return db_.SetMeta("health_probe_unix_ms", UnixMs());
  }

  StatusOr<std::optional<int64_t>> LastRoverSol() override {
    std::lock_guard lock(mutex_);
    VGM_ASSIGN_OR_RETURN(auto s, db_.Prepare("SELECT value FROM meta WHERE key = 'rover_sol'"));
    VGM_ASSIGN_OR_RETURN(bool row, s.Step());
    return row ? std::optional<int64_t>(s.Int(0)) : std::nullopt;
  }

  StatusOr<std::vector<PoseToObserve>> PosesToObserve(int limit) override {
    std::lock_guard lock(mutex_);
    VGM_ASSIGN_OR_RETURN(
        auto s, db_.Prepare("SELECT r.plan_sequence, r.pose_index, r.q_commanded, r.q_measured, "
                            "r.unix_ms, COALESCE(p.target_id, 0), COALESCE(p.kind, ''), "
                            "l.id, r2.id FROM readings r "
                            "JOIN images l ON l.plan_sequence = r.plan_sequence AND "
                            "l.pose_index = r.pose_index AND l.camera = 'left' "
                            "JOIN images r2 ON r2.plan_sequence = r.plan_sequence AND "
                            "r2.pose_index = r.pose_index AND r2.camera = 'right' "
                            "LEFT JOIN plans p ON p.sequence = r.plan_sequence "
                            "WHERE NOT EXISTS (SELECT 1 FROM detections d WHERE d.image_id = l.id) "
                            "ORDER BY r.plan_sequence, r.pose_index LIMIT ?"));
    s.Bind(1, int64_t{limit});
    std::vector<PoseToObserve> poses;
    std::vector<std::pair<int64_t, int64_t>> ids;
    while (true) {
      VGM_ASSIGN_OR_RETURN(bool row, s.Step());
      if (!row) break;
      PoseToObserve p;
      p.plan_sequence = static_cast<uint64_t>(s.Int(0));
      p.pose_index = static_cast<int>(s.Int(1));
      p.reading.plan_sequence = p.plan_sequence;
      p.reading.pose_index = p.pose_index;
      const std::string row_key =
          "plan " + std::to_string(p.plan_sequence) + " pose " + std::to_string(p.pose_index);
      VGM_ASSIGN_OR_RETURN(p.reading.q_commanded,
                           ParseVector(s.Text(2), "readings", row_key, "q_commanded"));
      VGM_ASSIGN_OR_RETURN(p.reading.q_measured,
                           ParseVector(s.Text(3), "readings", row_key, "q_measured"));
      p.reading.unix_ms = s.Int(4);
      p.target_id = s.Int(5);
      p.plan_kind = s.Text(6);
      ids.emplace_back(s.Int(7), s.Int(8));
      poses.push_back(std::move(p));
    }
    for (size_t i = 0; i < poses.size(); ++i) {
      VGM_ASSIGN_OR_RETURN(poses[i].left, ImageById(ids[i].first));
      VGM_ASSIGN_OR_RETURN(poses[i].right, ImageById(ids[i].second));
    }
    return poses;
  }

  Status StoreObservation(const Observation& o) override {
    std::lock_guard lock(mutex_);
    return db_.Transaction([&]() -> Status {
      for (const DetectionRecord* d : {&o.left, &o.right}) {
        VGM_ASSIGN_OR_RETURN(auto s,
                             db_.Prepare("INSERT OR IGNORE INTO detections (image_id, found, u, v, "
                                         "confidence, reason) VALUES (?,?,?,?,?,?)"));
        s.Bind(1, d->image_id);
        s.Bind(2, int64_t{d->found ? 1 : 0});
        s.BindDouble(3, d->uv.x());
        s.BindDouble(4, d->uv.y());
        s.BindDouble(5, d->confidence);
        s.Bind(6, d->reason);
        VGM_RETURN_IF_ERROR(s.Run());
      }
      if (!o.sample) return Status::Ok();
      const StoredSample& sample = *o.sample;
      VGM_ASSIGN_OR_RETURN(auto s,
                           db_.Prepare("INSERT OR IGNORE INTO samples (plan_sequence, pose_index, "
                                       "target_id, q, ul, vl, ur, vr) VALUES (?,?,?,?,?,?,?,?)"));
      s.Bind(1, static_cast<int64_t>(o.plan_sequence));
      s.Bind(2, int64_t{o.pose_index});
      s.Bind(3, sample.target_id);
      s.Bind(4, FormatVector(sample.sample.q));
      s.BindDouble(5, sample.sample.uv_left.x());
      s.BindDouble(6, sample.sample.uv_left.y());
      s.BindDouble(7, sample.sample.uv_right.x());
      s.BindDouble(8, sample.sample.uv_right.y());
      VGM_RETURN_IF_ERROR(s.Run());
      if (db_.Changes() == 0 || !o.correction) return Status::Ok();
      VGM_ASSIGN_OR_RETURN(auto c, db_.Prepare("INSERT INTO correction_vectors (sample_id, x, y, "
                                               "z, dx, dy, dz) VALUES (last_insert_rowid(),?,?,?,"
                                               "?,?,?)"));
      for (int k = 0; k < 3; ++k) {
        c.BindDouble(1 + k, o.correction->p_vis_Rover[k]);
        c.BindDouble(4 + k, o.correction->cv_Rover[k]);
      }
      return c.Run();
    });
  }

  StatusOr<std::optional<GroundImage>> FindImage(uint64_t plan_sequence, int pose_index,
                                                 const std::string& camera) override {
    std::lock_guard lock(mutex_);
    VGM_ASSIGN_OR_RETURN(auto s, db_.Prepare(std::string("SELECT ") + kImageColumns +
                                             " FROM images WHERE plan_sequence = ? AND "
                                             "pose_index = ? AND camera = ?"));
    s.Bind(1, static_cast<int64_t>(plan_sequence));
    s.Bind(2, int64_t{pose_index});
    s.Bind(3, camera);
    VGM_ASSIGN_OR_RETURN(bool row, s.Step());
    if (!row) return std::optional<GroundImage>();
    return std::optional<GroundImage>(ReadImage(s));
  }

  StatusOr<std::vector<GroundImageInfo>> ListImages(int64_t after_id, int limit,
                                                    uint64_t plan_sequence) override {
    std::lock_guard lock(mutex_);
    VGM_ASSIGN_OR_RETURN(
        auto s,
        db_.Prepare("SELECT i.id, i.plan_sequence, i.pose_index, i.camera, i.ok, i.reason, "
                    "length(i.png), substr(i.png, 1, 33), i.received_unix_ms, "
                    "coalesce(p.sol, -1), coalesce(p.kind, ''), coalesce(p.target_id, 0), "
                    "d.found, d.u, d.v, d.confidence, d.reason "
                    "FROM images i LEFT JOIN plans p ON p.sequence = i.plan_sequence "
                    "LEFT JOIN detections d ON d.image_id = i.id "
                    "WHERE i.id > ? AND (? = 0 OR i.plan_sequence = ?) ORDER BY i.id LIMIT ?"));
    s.Bind(1, after_id);
    s.Bind(2, static_cast<int64_t>(plan_sequence));
    s.Bind(3, static_cast<int64_t>(plan_sequence));
    s.Bind(4, int64_t{limit});
    return sqlite::Rows(s, [](sqlite::Statement& r) {
      GroundImageInfo i;
      i.id = r.Int(0);
      i.plan_sequence = static_cast<uint64_t>(r.Int(1));
      i.pose_index = static_cast<int>(r.Int(2));
      i.camera = r.Text(3);
      i.ok = r.Int(4) != 0;
      i.reason = r.Text(5);
      i.bytes = r.Int(6);
      i.png_head = r.Blob(7);
      i.received_unix_ms = r.Int(8);
      i.sol = r.Int(9);
      i.plan_kind = r.Text(10);
      i.target_id = r.Int(11);
      if (!r.IsNull(12)) {
        DetectionRecord d;
        d.image_id = i.id;
        d.found = r.Int(12) != 0;
        d.uv = {r.Double(13), r.Double(14)};
        d.confidence = r.Double(15);
        d.reason = r.Text(16);
        i.detection = d;
      }
      return i;
    });
  }

  StatusOr<std::optional<std::pair<uint64_t, int>>> NewestPair() override {
    std::lock_guard lock(mutex_);
    VGM_ASSIGN_OR_RETURN(
        auto s, db_.Prepare("SELECT l.plan_sequence, l.pose_index FROM images l JOIN images r ON "
                            "r.plan_sequence = l.plan_sequence AND r.pose_index = l.pose_index "
                            "AND r.camera = 'right' WHERE l.camera = 'left' AND l.ok = 1 AND "
                            "r.ok = 1 ORDER BY l.cursor DESC LIMIT 1"));
    VGM_ASSIGN_OR_RETURN(bool row, s.Step());
    if (!row) return std::optional<std::pair<uint64_t, int>>();
    return std::optional<std::pair<uint64_t, int>>(
        std::pair{static_cast<uint64_t>(s.Int(0)), static_cast<int>(s.Int(1))});
  }

  StatusOr<std::vector<StoredSample>> Samples(int64_t target_id) override {
    std::lock_guard lock(mutex_);
    VGM_ASSIGN_OR_RETURN(auto s, db_.Prepare(std::string("SELECT ") + kSampleColumns +
                                             " FROM samples WHERE target_id = ? ORDER BY id"));
    s.Bind(1, target_id);
    return sqlite::Rows(s, ReadSample);
  }

  StatusOr<std::optional<StoredSample>> SampleOf(uint64_t plan_sequence, int pose_index) override {
    std::lock_guard lock(mutex_);
    VGM_ASSIGN_OR_RETURN(auto s, db_.Prepare(std::string("SELECT ") + kSampleColumns +
                                             " FROM samples WHERE plan_sequence = ? AND "
                                             "pose_index = ?"));
    s.Bind(1, static_cast<int64_t>(plan_sequence));
    s.Bind(2, int64_t{pose_index});
    VGM_ASSIGN_OR_RETURN(bool row, s.Step());
    if (!row) return std::optional<StoredSample>();
    VGM_ASSIGN_OR_RETURN(StoredSample sample, ReadSample(s));
    return std::optional<StoredSample>(std::move(sample));
  }

  StatusOr<int> CorrectionVectorCount() override {
    std::lock_guard lock(mutex_);
    return CountLocked("SELECT COUNT(*) FROM correction_vectors");
  }

  StatusOr<int64_t> InsertModel(const StoredModel& m, const std::string& user) override {
    std::lock_guard lock(mutex_);
    int64_t id = 0;
    const Status committed = db_.Transaction([&]() -> Status {
      VGM_ASSIGN_OR_RETURN(
          auto s, db_.Prepare("INSERT INTO models (algorithm, sample_count, last_sample_id, files, "
                              "report, residual_before, residual_after, residual_unit, "
                              "created_unix_ms) VALUES (?,?,?,?,?,?,?,?,?)"));
      nlohmann::json files = nlohmann::json::object();
      for (const auto& [name, content] : m.files) files[name] = content;
      s.Bind(1, m.algorithm);
      s.Bind(2, int64_t{m.sample_count});
      s.Bind(3, m.last_sample_id);
      s.Bind(4, files.dump());
      s.Bind(5, m.report_json);
      s.BindDouble(6, m.residual_before);
      s.BindDouble(7, m.residual_after);
      s.Bind(8, m.residual_unit);
      s.Bind(9, m.created_unix_ms != 0 ? m.created_unix_ms : UnixMs());
      VGM_RETURN_IF_ERROR(s.Run());
      id = LastId();
      char detail[160];
      std::snprintf(detail, sizeof(detail), "%s model %lld on %d samples, %.3f -> %.3f %s",
                    m.algorithm.c_str(), static_cast<long long>(id), m.sample_count,
                    m.residual_before, m.residual_after, m.residual_unit.c_str());
      return AuditLocked(user, "fit", detail);
    });
    if (!committed.ok()) return committed;
    return id;
  }

  StatusOr<std::map<std::string, StoredModel>> CurrentModels() override {
    std::lock_guard lock(mutex_);
    VGM_ASSIGN_OR_RETURN(auto s, db_.Prepare(std::string("SELECT ") + kModelColumns +
                                             " FROM models WHERE id IN (SELECT MAX(id) FROM "
                                             "models GROUP BY algorithm)"));
    std::map<std::string, StoredModel> models;
    while (true) {
      VGM_ASSIGN_OR_RETURN(bool row, s.Step());
      if (!row) break;
      VGM_ASSIGN_OR_RETURN(StoredModel m, ReadModel(s));
      models[m.algorithm] = std::move(m);
    }
    return models;
  }

  StatusOr<int64_t> InsertTarget(const GroundTarget& t) override {
    std::lock_guard lock(mutex_);
    int64_t id = 0;
    const Status status = db_.Transaction([&]() -> Status {
      VGM_ASSIGN_OR_RETURN(
          auto s, db_.Prepare("INSERT INTO targets (name, ul, vl, ur, vr, correlation_score, "
                              "designated_by, image_plan, image_pose, x, y, z, created_unix_ms) "
                              "VALUES (?,?,?,?,?,?,?,?,?,?,?,?,?)"));
      s.Bind(1, t.name);
      s.BindDouble(2, t.uv_left.x());
      s.BindDouble(3, t.uv_left.y());
      s.BindDouble(4, t.uv_right.x());
      s.BindDouble(5, t.uv_right.y());
      s.BindDouble(6, t.correlation_score);
      s.Bind(7, t.designated_by);
      s.Bind(8, static_cast<int64_t>(t.image_plan));
      s.Bind(9, int64_t{t.image_pose});
      for (int k = 0; k < 3; ++k) s.BindDouble(10 + k, t.p_Rover[k]);
      s.Bind(13, UnixMs());
      VGM_RETURN_IF_ERROR(s.Run());
      id = LastId();
      char detail[200];
      std::snprintf(detail, sizeof(detail), "target %lld '%s' at (%.2f, %.2f) / (%.2f, %.2f)",
                    static_cast<long long>(id), t.name.c_str(), t.uv_left.x(), t.uv_left.y(),
                    t.uv_right.x(), t.uv_right.y());
      return AuditLocked(t.designated_by, "designate", detail);
    });
    if (IsUniqueViolation(status)) return Conflict("a target named '" + t.name + "' exists");
    VGM_RETURN_IF_ERROR(status);
    return id;
  }

  StatusOr<std::vector<GroundTarget>> Targets() override {
    std::lock_guard lock(mutex_);
    VGM_ASSIGN_OR_RETURN(
        auto s, db_.Prepare(std::string("SELECT ") + kTargetColumns + " FROM targets ORDER BY id"));
    return sqlite::Rows(s, ReadTarget);
  }

  StatusOr<std::optional<GroundTarget>> FindTarget(int64_t id) override {
    std::lock_guard lock(mutex_);
    VGM_ASSIGN_OR_RETURN(auto s, db_.Prepare(std::string("SELECT ") + kTargetColumns +
                                             " FROM targets WHERE id = ?"));
    s.Bind(1, id);
    VGM_ASSIGN_OR_RETURN(bool row, s.Step());
    if (!row) return std::optional<GroundTarget>();
    return std::optional<GroundTarget>(ReadTarget(s));
  }

  StatusOr<std::vector<int64_t>> InsertProposals(const std::vector<StoredProposal>& proposals,
                                                 const std::string& user) override {
    std::lock_guard lock(mutex_);
    std::vector<int64_t> ids;
    const Status committed = db_.Transaction([&]() -> Status {
      for (const StoredProposal& p : proposals) {
        VGM_ASSIGN_OR_RETURN(auto s,
                             db_.Prepare("INSERT INTO proposals (target_id, algorithm, model_id, "
                                         "online_samples, q, predicted_residual_mm, status, note, "
                                         "created_unix_ms, predicted) "
                                         "VALUES (?,?,?,?,?,?,'open',?,?,?)"));
        s.Bind(1, p.target_id);
        s.Bind(2, p.algorithm);
        s.Bind(3, p.model_id);
        s.Bind(4, int64_t{p.online_samples});
        s.Bind(5, FormatVector(p.q));
        s.BindDouble(6, p.predicted_residual_mm);
        s.Bind(7, p.note);
        s.Bind(8, UnixMs());
        s.Bind(9, FormatPredicted(p.predicted));
        VGM_RETURN_IF_ERROR(s.Run());
        ids.push_back(LastId());
        char detail[200];
        std::snprintf(
            detail, sizeof(detail), "proposal %lld for target %lld: %s (model %lld, %d online), %s",
            static_cast<long long>(ids.back()), static_cast<long long>(p.target_id),
            p.algorithm.c_str(), static_cast<long long>(p.model_id), p.online_samples,
            p.q.size() == 0 ? p.note.c_str()
                            : ("predicted " + Fixed(p.predicted_residual_mm) + " mm").c_str());
        VGM_RETURN_IF_ERROR(AuditLocked(user, "propose", detail));
      }
      return Status::Ok();
    });
    if (!committed.ok()) return committed;
    return ids;
  }

  StatusOr<std::vector<StoredProposal>> Proposals(int64_t target_id) override {
    std::lock_guard lock(mutex_);
    VGM_ASSIGN_OR_RETURN(auto s, db_.Prepare(std::string("SELECT ") + kProposalColumns +
                                             " FROM proposals WHERE ? = 0 OR target_id = ? "
                                             "ORDER BY id"));
    s.Bind(1, target_id);
    s.Bind(2, target_id);
    return sqlite::Rows(s, ReadProposal);
  }

  StatusOr<std::optional<StoredProposal>> FindProposal(int64_t id) override {
    std::lock_guard lock(mutex_);
    return FindProposalLocked(id);
  }

  StatusOr<std::vector<StoredDecision>> Decisions(int64_t target_id) override {
    std::lock_guard lock(mutex_);
    VGM_ASSIGN_OR_RETURN(auto s, db_.Prepare("SELECT proposal_id, user, approve, reason, unix_ms "
                                             "FROM decisions WHERE target_id = ? ORDER BY id"));
    s.Bind(1, target_id);
    return sqlite::Rows(s, [](sqlite::Statement& r) {
      return StoredDecision{r.Int(0), r.Text(1), r.Int(2) != 0, r.Text(3), r.Int(4)};
    });
  }

  Status Reject(int64_t proposal_id, const std::string& user, const std::string& reason) override {
    std::lock_guard lock(mutex_);
    return db_.Transaction([&]() -> Status {
      VGM_ASSIGN_OR_RETURN(std::optional<StoredProposal> p, FindProposalLocked(proposal_id));
      if (!p) return NotFound("no proposal " + std::to_string(proposal_id));
      if (p->status != "open") {
        return Conflict("proposal " + std::to_string(proposal_id) + " is already " + p->status);
      }
      VGM_RETURN_IF_ERROR(SetProposalStatus(proposal_id, "rejected"));
      VGM_RETURN_IF_ERROR(InsertDecision(proposal_id, p->target_id, user, false, reason));
      return AuditLocked(
          user, "reject",
          "proposal " + std::to_string(proposal_id) + " (" + p->algorithm + "): " + reason);
    });
  }

  StatusOr<GroundPlan> Approve(int64_t proposal_id, int64_t sol,
                               const ApprovalDecision& decide) override {
    std::lock_guard lock(mutex_);
    GroundPlan plan;
    const Status committed = db_.Transaction([&]() -> Status {
      ApprovalFacts facts;
      facts.proposal_id = proposal_id;
      if (proposal_id != 0) {
        VGM_ASSIGN_OR_RETURN(facts.proposal, FindProposalLocked(proposal_id));
      }
      if (facts.proposal) {
        VGM_ASSIGN_OR_RETURN(auto m, db_.Prepare("SELECT COALESCE(MAX(id), 0) FROM models "
                                                 "WHERE algorithm = ?"));
        m.Bind(1, facts.proposal->algorithm);
        VGM_ASSIGN_OR_RETURN(bool row, m.Step());
        VGM_CHECK(row);
        facts.current_model_id = m.Int(0);
        VGM_ASSIGN_OR_RETURN(auto c, db_.Prepare("SELECT COUNT(*) FROM samples WHERE "
                                                 "target_id = ?"));
        c.Bind(1, facts.proposal->target_id);
        VGM_ASSIGN_OR_RETURN(row, c.Step());
        VGM_CHECK(row);
        facts.observed_poses = static_cast<int>(c.Int(0));
      }
      VGM_ASSIGN_OR_RETURN(auto taken, db_.Prepare(std::string("SELECT ") + kPlanColumns +
                                                   " FROM plans WHERE sol = ? AND state != "
                                                   "'rejected'"));
      taken.Bind(1, sol);
      VGM_ASSIGN_OR_RETURN(bool is_taken, taken.Step());
      if (is_taken) {
        VGM_ASSIGN_OR_RETURN(facts.sol_holder, ReadPlan(taken));
      }
      VGM_ASSIGN_OR_RETURN(auto max, db_.Prepare("SELECT COALESCE(MAX(sequence), 0) FROM plans"));
      VGM_ASSIGN_OR_RETURN(bool row, max.Step());
      VGM_CHECK(row);
      facts.highest_sequence = static_cast<uint64_t>(max.Int(0));
      VGM_ASSIGN_OR_RETURN(plan, decide(facts));
      VGM_CHECK(plan.sol == sol && plan.proposal_id == proposal_id);
      plan.created_unix_ms = UnixMs();
      VGM_ASSIGN_OR_RETURN(auto s, db_.Prepare(std::string("INSERT INTO plans (") + kPlanColumns +
                                               ") VALUES (?,?,?,?,?,?,?,?,?,?,?,?,?)"));
      s.Bind(1, static_cast<int64_t>(plan.sequence));
      s.Bind(2, plan.sol);
      s.Bind(3, plan.plan_id);
      s.Bind(4, plan.kind);
      s.Bind(5, plan.proposal_id);
      s.Bind(6, plan.target_id);
      s.Bind(7, plan.approved_by);
      s.Bind(8, plan.reason);
      s.BindBlob(9, plan.signed_plan);
      s.Bind(10, ToString(plan.state));
      s.Bind(11, plan.rover_reason);
      s.Bind(12, int64_t{plan.poses});
      s.Bind(13, plan.created_unix_ms);
      VGM_RETURN_IF_ERROR(s.Run());
      if (facts.proposal) {
        VGM_RETURN_IF_ERROR(SetProposalStatus(proposal_id, "approved"));
        VGM_RETURN_IF_ERROR(
            InsertDecision(proposal_id, plan.target_id, plan.approved_by, true, plan.reason));
      }
      return AuditLocked(plan.approved_by, "approve",
                         "plan " + plan.plan_id + " (sequence " + std::to_string(plan.sequence) +
                             ", " + std::to_string(plan.poses) + " poses" +
                             (facts.proposal ? ", proposal " + std::to_string(proposal_id) + " " +
                                                   facts.proposal->algorithm
                                             : std::string()) +
                             ") for sol " + std::to_string(plan.sol) + ": " + plan.reason);
    });
    if (!committed.ok()) return committed;
    return plan;
  }

  Status WithdrawPlan(uint64_t sequence, const std::string& user, const std::string& why) override {
    std::lock_guard lock(mutex_);
    return db_.Transaction([&]() -> Status {
      VGM_ASSIGN_OR_RETURN(auto s, db_.Prepare("UPDATE plans SET state = 'rejected', "
                                               "rover_reason = ? WHERE sequence = ? AND "
                                               "state = 'signed'"));
      s.Bind(1, why);
      s.Bind(2, static_cast<int64_t>(sequence));
      VGM_RETURN_IF_ERROR(s.Run());
      if (db_.Changes() == 0) {
        VGM_ASSIGN_OR_RETURN(auto q, db_.Prepare("SELECT state FROM plans WHERE sequence = ?"));
        q.Bind(1, static_cast<int64_t>(sequence));
        VGM_ASSIGN_OR_RETURN(bool row, q.Step());
        if (!row) return NotFound("plan " + std::to_string(sequence) + ": no such plan");
        return Conflict("plan " + std::to_string(sequence) + " is " + q.Text(0) +
                        ": only a plan the rover has not received (signed) can be withdrawn");
      }
      return AuditLocked(user, "withdraw", "plan " + std::to_string(sequence) + ": " + why);
    });
  }

  Status UpdatePlanState(uint64_t sequence, PlanState state,
                         const std::string& rover_reason) override {
    std::lock_guard lock(mutex_);
    return db_.Transaction([&] { return UpdatePlanStateLocked(sequence, state, rover_reason); });
  }

  StatusOr<std::vector<GroundPlan>> Plans() override {
    std::lock_guard lock(mutex_);
    VGM_ASSIGN_OR_RETURN(auto s, db_.Prepare(std::string("SELECT ") + kPlanColumns +
                                             " FROM plans ORDER BY sol, sequence"));
    return sqlite::Rows(s, ReadPlan);
  }

  StatusOr<std::optional<GroundPlan>> FindPlan(uint64_t sequence) override {
    std::lock_guard lock(mutex_);
    VGM_ASSIGN_OR_RETURN(auto s, db_.Prepare(std::string("SELECT ") + kPlanColumns +
                                             " FROM plans WHERE sequence = ?"));
    s.Bind(1, static_cast<int64_t>(sequence));
    VGM_ASSIGN_OR_RETURN(bool row, s.Step());
    if (!row) return std::optional<GroundPlan>();
    VGM_ASSIGN_OR_RETURN(GroundPlan plan, ReadPlan(s));
    return std::optional<GroundPlan>(std::move(plan));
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

  static AuditRecord ReadAudit(sqlite::Statement& r) {
    return AuditRecord{r.Int(0), r.Int(1), r.Text(2), r.Text(3), r.Text(4)};
  }

  StatusOr<PlanProgress> Progress(uint64_t plan_sequence) override {
    std::lock_guard lock(mutex_);
    PlanProgress p;
    const std::string seq = std::to_string(static_cast<int64_t>(plan_sequence));
    VGM_ASSIGN_OR_RETURN(auto s, db_.Prepare("SELECT poses_done, poses_total FROM outcomes WHERE "
                                             "plan_sequence = ? ORDER BY cursor DESC LIMIT 1"));
    s.Bind(1, static_cast<int64_t>(plan_sequence));
    VGM_ASSIGN_OR_RETURN(bool row, s.Step());
    if (row) {
      p.poses_done = static_cast<int>(s.Int(0));
      p.poses_total = static_cast<int>(s.Int(1));
    }
    VGM_ASSIGN_OR_RETURN(p.poses_downlinked,
                         CountLocked("SELECT COUNT(*) FROM (SELECT pose_index FROM images WHERE "
                                     "plan_sequence = " +
                                     seq + " GROUP BY pose_index HAVING COUNT(*) = 2)"));
    VGM_ASSIGN_OR_RETURN(
        p.poses_observed,
        CountLocked("SELECT COUNT(*) FROM (SELECT i.pose_index FROM images i LEFT JOIN "
                    "detections d ON d.image_id = i.id WHERE i.plan_sequence = " +
                    seq +
                    " AND (d.image_id IS NOT NULL OR i.ok = 0) GROUP BY i.pose_index "
                    "HAVING COUNT(*) = 2)"));
    VGM_ASSIGN_OR_RETURN(p.poses_detected,
                         CountLocked("SELECT COUNT(*) FROM samples WHERE plan_sequence = " + seq));
    return p;
  }

  StatusOr<GroundCounts> Counts() override {
    std::lock_guard lock(mutex_);
    GroundCounts c;
    VGM_ASSIGN_OR_RETURN(c.images, CountLocked("SELECT COUNT(*) FROM images"));
    VGM_ASSIGN_OR_RETURN(c.images_refused, CountLocked("SELECT COUNT(*) FROM images WHERE ok = 0"));
    VGM_ASSIGN_OR_RETURN(c.samples,
                         CountLocked("SELECT COUNT(*) FROM samples WHERE target_id = 0"));
    VGM_ASSIGN_OR_RETURN(c.detections_refused,
                         CountLocked("SELECT COUNT(*) FROM detections WHERE found = 0"));
    return c;
  }

 private:
  static std::string Fixed(double x) {
    char text[32];
    std::snprintf(text, sizeof(text), "%.3f", x);
    return text;
  }

  int64_t LastId() {
    auto s = db_.Prepare("SELECT last_insert_rowid()");
    VGM_CHECK(s.ok());
    const auto row = s->Step();
    VGM_CHECK(row.ok() && *row);
    return s->Int(0);
  }

  StatusOr<int> CountLocked(const std::string& sql) {
    VGM_ASSIGN_OR_RETURN(auto s, db_.Prepare(sql));
    VGM_ASSIGN_OR_RETURN(bool row, s.Step());
    VGM_CHECK(row);
    return static_cast<int>(s.Int(0));
  }

  StatusOr<GroundImage> ImageById(int64_t id) {
    VGM_ASSIGN_OR_RETURN(
        auto s, db_.Prepare(std::string("SELECT ") + kImageColumns + " FROM images WHERE id = ?"));
    s.Bind(1, id);
    VGM_ASSIGN_OR_RETURN(bool row, s.Step());
    VGM_CHECK(row);
    return ReadImage(s);
  }

  StatusOr<std::optional<StoredProposal>> FindProposalLocked(int64_t id) {
    VGM_ASSIGN_OR_RETURN(auto s, db_.Prepare(std::string("SELECT ") + kProposalColumns +
                                             " FROM proposals WHERE id = ?"));
    s.Bind(1, id);
    VGM_ASSIGN_OR_RETURN(bool row, s.Step());
    if (!row) return std::optional<StoredProposal>();
    VGM_ASSIGN_OR_RETURN(StoredProposal proposal, ReadProposal(s));
    return std::optional<StoredProposal>(std::move(proposal));
  }

  Status SetProposalStatus(int64_t id, const std::string& status) {
    VGM_ASSIGN_OR_RETURN(auto s, db_.Prepare("UPDATE proposals SET status = ? WHERE id = ?"));
    s.Bind(1, status);
    s.Bind(2, id);
    return s.Run();
  }

  Status InsertDecision(int64_t proposal_id, int64_t target_id, const std::string& user,
                        bool approve, const std::string& reason) {
    VGM_ASSIGN_OR_RETURN(auto s, db_.Prepare("INSERT INTO decisions (proposal_id, target_id, "
                                             "user, approve, reason, unix_ms) VALUES "
                                             "(?,?,?,?,?,?)"));
    s.Bind(1, proposal_id);
    s.Bind(2, target_id);
    s.Bind(3, user);
    s.Bind(4, int64_t{approve ? 1 : 0});
    s.Bind(5, reason);
    s.Bind(6, UnixMs());
    return s.Run();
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

  std::mutex mutex_;
  sqlite::Database db_;
};

}  // namespace

int GroundStore::SchemaVersion() { return static_cast<int>(Migrations().size()); }

StatusOr<std::unique_ptr<GroundStore>> GroundStore::Open(const std::string& path) {
  VGM_ASSIGN_OR_RETURN(sqlite::Database db, sqlite::Database::Open(path));
  auto store = std::make_unique<SqliteGroundStore>(std::move(db));
  VGM_RETURN_IF_ERROR(store->Migrate());
  return std::unique_ptr<GroundStore>(std::move(store));
}

}  // namespace vgm

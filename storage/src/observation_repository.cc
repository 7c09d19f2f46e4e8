#include "ground_repositories_sqlite.h"

namespace vgm {
namespace {

using ground_rows::FormatVector;
using ground_rows::kImageColumns;
using ground_rows::kSampleColumns;
using ground_rows::ReadImage;
using ground_rows::ReadReading;
using ground_rows::ReadSample;

class SqliteObservationRepository final : public ObservationRepository, GroundTables {
 public:
  explicit SqliteObservationRepository(GroundDatabase* database) : GroundTables(database) {}

  StatusOr<std::vector<PoseToObserve>> PosesToObserve(int limit) override {
    std::lock_guard lock(mutex_);
    VGM_ASSIGN_OR_RETURN(
        // The reading's columns first, in kReadingColumns' order.
        auto s, db_.Prepare("SELECT r.plan_sequence, r.pose_index, r.q_commanded, r.q_measured, "
                            "r.unix_ms, r.approach, COALESCE(p.target_id, 0), "
                            "COALESCE(p.kind, ''), l.id, r2.id FROM readings r "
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
      VGM_ASSIGN_OR_RETURN(p.reading, ReadReading(s));
      p.plan_sequence = p.reading.plan_sequence;
      p.pose_index = p.reading.pose_index;
      p.target_id = s.Int(6);
      p.plan_kind = s.Text(7);
      ids.emplace_back(s.Int(8), s.Int(9));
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
                                       "target_id, q, ul, vl, ur, vr, approach) VALUES "
                                       "(?,?,?,?,?,?,?,?,?)"));
      s.Bind(1, static_cast<int64_t>(o.plan_sequence));
      s.Bind(2, int64_t{o.pose_index});
      s.Bind(3, sample.target_id);
      s.Bind(4, FormatVector(sample.sample.q));
      s.BindDouble(5, sample.sample.uv_left.x());
      s.BindDouble(6, sample.sample.uv_left.y());
      s.BindDouble(7, sample.sample.uv_right.x());
      s.BindDouble(8, sample.sample.uv_right.y());
      s.Bind(9, FormatVector(sample.sample.approach));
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

  StatusOr<std::vector<GroundImageInfo>> ListImages(const PageRequest& page,
                                                    uint64_t plan_sequence) override {
    std::lock_guard lock(mutex_);
    const auto bind = [&](sqlite::Statement& s) {
      s.Bind(1, static_cast<int64_t>(plan_sequence));
      s.Bind(2, static_cast<int64_t>(plan_sequence));
    };
    return PageLocked(
        "SELECT i.id, i.plan_sequence, i.pose_index, i.camera, i.ok, i.reason, "
        "length(i.png), substr(i.png, 1, 33), i.received_unix_ms, "
        "coalesce(p.sol, -1), coalesce(p.kind, ''), coalesce(p.target_id, 0), "
        "d.found, d.u, d.v, d.confidence, d.reason "
        "FROM images i LEFT JOIN plans p ON p.sequence = i.plan_sequence "
        "LEFT JOIN detections d ON d.image_id = i.id "
        "WHERE (? = 0 OR i.plan_sequence = ?)",
        "i.id", page, 3,
        [](sqlite::Statement& r) {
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
        },
        bind);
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
  StatusOr<GroundImage> ImageById(int64_t id) {
    VGM_ASSIGN_OR_RETURN(auto s, db_.Prepare(std::string("SELECT ") + ground_rows::kImageColumns +
                                             " FROM images WHERE id = ?"));
    s.Bind(1, id);
    VGM_ASSIGN_OR_RETURN(bool row, s.Step());
    VGM_CHECK(row);
    return ground_rows::ReadImage(s);
  }
};

}  // namespace

std::unique_ptr<ObservationRepository> MakeSqliteObservationRepository(GroundDatabase* database) {
  return std::make_unique<SqliteObservationRepository>(database);
}

}  // namespace vgm

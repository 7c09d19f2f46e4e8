#include <cstdio>

#include "ground_repositories_sqlite.h"

namespace vgm {
namespace {

using ground_rows::FormatPredicted;
using ground_rows::FormatVector;
using ground_rows::IsUniqueViolation;
using ground_rows::kProposalColumns;
using ground_rows::kTargetColumns;
using ground_rows::ReadProposal;
using ground_rows::ReadTarget;

class SqliteTargetRepository final : public TargetRepository, GroundTables {
 public:
  explicit SqliteTargetRepository(GroundDatabase* database) : GroundTables(database) {}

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

  StatusOr<std::vector<GroundTarget>> TargetsPage(const PageRequest& page) override {
    std::lock_guard lock(mutex_);
    return PageLocked(std::string("SELECT ") + kTargetColumns + " FROM targets WHERE 1", "id", page,
                      1, ReadTarget, [](sqlite::Statement&) {});
  }

  StatusOr<int64_t> TargetCount() override {
    std::lock_guard lock(mutex_);
    VGM_ASSIGN_OR_RETURN(const int count, CountLocked("SELECT COUNT(*) FROM targets"));
    return int64_t{count};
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
                                         "created_unix_ms, predicted, approach) "
                                         "VALUES (?,?,?,?,?,?,'open',?,?,?,?)"));
        s.Bind(1, p.target_id);
        s.Bind(2, p.algorithm);
        s.Bind(3, p.model_id);
        s.Bind(4, int64_t{p.online_samples});
        s.Bind(5, FormatVector(p.q));
        s.BindDouble(6, p.predicted_residual_mm);
        s.Bind(7, p.note);
        s.Bind(8, UnixMs());
        s.Bind(9, FormatPredicted(p.predicted));
        s.Bind(10, FormatVector(p.approach));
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

  StatusOr<std::vector<StoredProposal>> ProposalsPage(int64_t target_id,
                                                      const PageRequest& page) override {
    std::lock_guard lock(mutex_);
    return PageLocked(std::string("SELECT ") + kProposalColumns +
                          " FROM proposals WHERE (? = 0 OR target_id = ?)",
                      "id", page, 3, ReadProposal, [&](sqlite::Statement& s) {
                        s.Bind(1, target_id);
                        s.Bind(2, target_id);
                      });
  }

  StatusOr<int64_t> ProposalCount(int64_t target_id) override {
    std::lock_guard lock(mutex_);
    VGM_ASSIGN_OR_RETURN(
        auto s, db_.Prepare("SELECT COUNT(*) FROM proposals WHERE ? = 0 OR target_id = ?"));
    s.Bind(1, target_id);
    s.Bind(2, target_id);
    VGM_ASSIGN_OR_RETURN(const bool row, s.Step());
    VGM_CHECK(row);
    return s.Int(0);
  }

  StatusOr<std::optional<StoredProposal>> FindProposal(int64_t id) override {
    std::lock_guard lock(mutex_);
    return FindProposalLocked(id);
  }

 private:
  static std::string Fixed(double x) {
    char text[32];
    std::snprintf(text, sizeof(text), "%.3f", x);
    return text;
  }
};

}  // namespace

std::unique_ptr<TargetRepository> MakeSqliteTargetRepository(GroundDatabase* database) {
  return std::make_unique<SqliteTargetRepository>(database);
}

}  // namespace vgm

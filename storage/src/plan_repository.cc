#include "ground_repositories_sqlite.h"

namespace vgm {
namespace {

using ground_rows::kPlanColumns;
using ground_rows::ReadPlan;

class SqlitePlanRepository final : public PlanRepository, GroundTables {
 public:
  explicit SqlitePlanRepository(GroundDatabase* database) : GroundTables(database) {}

  StatusOr<std::vector<StoredDecision>> Decisions(int64_t target_id, int64_t first_proposal,
                                                  int64_t last_proposal) override {
    std::lock_guard lock(mutex_);
    VGM_ASSIGN_OR_RETURN(auto s, db_.Prepare("SELECT proposal_id, user, approve, reason, unix_ms "
                                             "FROM decisions WHERE target_id = ? AND proposal_id "
                                             "BETWEEN ? AND ? ORDER BY id"));
    s.Bind(1, target_id);
    s.Bind(2, first_proposal);
    s.Bind(3, last_proposal);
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

  StatusOr<std::vector<GroundPlan>> PlansPage(const PageRequest& page) override {
    std::lock_guard lock(mutex_);
    return PageLocked(std::string("SELECT ") + kPlanColumns + " FROM plans WHERE 1", "sequence",
                      page, 1, ReadPlan, [](sqlite::Statement&) {});
  }

  StatusOr<std::vector<GroundPlan>> TargetPlans(int64_t target_id, int64_t first_proposal,
                                                int64_t last_proposal) override {
    std::lock_guard lock(mutex_);
    VGM_ASSIGN_OR_RETURN(auto s, db_.Prepare(std::string("SELECT ") + kPlanColumns +
                                             " FROM plans WHERE target_id = ? AND proposal_id "
                                             "BETWEEN ? AND ? ORDER BY sol, sequence"));
    s.Bind(1, target_id);
    s.Bind(2, first_proposal);
    s.Bind(3, last_proposal);
    return sqlite::Rows(s, ReadPlan);
  }

  StatusOr<int64_t> PlanCount() override {
    std::lock_guard lock(mutex_);
    VGM_ASSIGN_OR_RETURN(const int count, CountLocked("SELECT COUNT(*) FROM plans"));
    return int64_t{count};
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

 private:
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
};

}  // namespace

std::unique_ptr<PlanRepository> MakeSqlitePlanRepository(GroundDatabase* database) {
  return std::make_unique<SqlitePlanRepository>(database);
}

}  // namespace vgm

// Planner in process: a real ground.db, a scripted rover, the real signing.
#include "vgm/server/planner.h"

#include <gtest/gtest.h>

#include <limits>

#include "ground_parts_fixtures.h"

namespace vgm {
namespace {

class PlannerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    store_ = testing::FreshGroundStore();
    ASSERT_NE(store_, nullptr);
    keys_ = GenerateKeyPair();
    link_.status.set_sol(3);
    link_.status.set_highest_sequence(6);
    bank_ =
        std::make_unique<ModelBank>(&store_->observations(), &store_->models(), &store_->plans(),
                                    NominalSystem{}, std::vector<std::string>{});
    calibration_ = {Eigen::VectorXd::Constant(5, 0.1), Eigen::VectorXd::Constant(5, 0.2)};
    planner_ =
        std::make_unique<Planner>(&store_->downlink(), &store_->observations(), &store_->targets(),
                                  &store_->plans(), bank_.get(), &link_, &watch_, keys_.secret_key,
                                  calibration_, PlanPolicy{3600, 2, "test-rover"});
  }
  PlanState StateOf(uint64_t sequence) { return (*store_->plans().FindPlan(sequence))->state; }
  // An open proposal of `algorithm` for a new target, from a model just stored (the current one).
  StoredProposal NewProposal(const std::string& algorithm) {
    StoredModel model;
    model.algorithm = algorithm;
    model.report_json = "{}";
    GroundTarget target;
    target.name = "rock";
    StoredProposal p;
    p.model_id = *store_->models().InsertModel(model, "test");
    p.target_id = *store_->targets().InsertTarget(target);
    p.algorithm = algorithm;
    p.q = Eigen::VectorXd::Constant(5, 0.25);
    return p;
  }

  testing::FakeRoverLink link_;
  RoverWatch watch_;
  std::unique_ptr<GroundStore> store_;
  std::unique_ptr<ModelBank> bank_;
  std::vector<Eigen::VectorXd> calibration_;
  KeyPair keys_;
  std::unique_ptr<Planner> planner_;
  const GroundUser pat_{"pat", Role::kPlanner, "", ""};
};

TEST_F(PlannerTest, ACalibrationApprovalIsSignedAboveTheRoversSequenceAndUplinked) {
  const auto plan = planner_->ApproveCalibration(pat_, 4, "first sweep");
  ASSERT_TRUE(plan.ok()) << plan.status().message();
  EXPECT_EQ(plan->sequence, 7u);  // above the rover's highest, 6
  EXPECT_EQ(plan->state, PlanState::kPending);
  ASSERT_EQ(link_.uplinked.size(), 1u);
  const auto body = VerifyPlan(link_.uplinked[0], keys_.public_key);
  ASSERT_TRUE(body.ok()) << body.status().message();
  EXPECT_EQ(body->sol(), 4);
  EXPECT_EQ(body->approved_by(), "pat");
  EXPECT_EQ(body->rover_id(), "test-rover");  // bound to the configured rover
  ASSERT_EQ(body->sweep().poses_size(), 2);
  EXPECT_EQ(body->sweep().poses(1).q_rad(0), 0.2);
}

TEST_F(PlannerTest, APassedSolOrAMissingReasonIsRefusedBeforeAnythingIsSigned) {
  EXPECT_EQ(planner_->ApproveCalibration(pat_, 2, "late").status().message(),
            "sol 2 has passed: the rover is in sol 3");
  EXPECT_EQ(planner_->ApproveCalibration(pat_, 4, "").status().code(), StatusCode::kInvalidInput);
  // Beyond the window (two sols ahead of the rover's 3), however large.
  for (int64_t sol : {int64_t{6}, int64_t{1000000}, std::numeric_limits<int64_t>::max()}) {
    EXPECT_EQ(planner_->ApproveCalibration(pat_, sol, "far").status().message(),
              "sol " + std::to_string(sol) +
                  " is beyond the approval window: the rover's last known sol is 3 and approvals "
                  "reach 2 sols ahead (approval_window_sols)");
  }
  // Reasons people read: no control, invisible or direction-changing characters, bounded.
  EXPECT_EQ(planner_->ApproveCalibration(pat_, 4, std::string("ok\0hidden", 9)).status().message(),
            "reason: character 3 (U+0000) is a control character");
  EXPECT_EQ(planner_->ApproveCalibration(pat_, 4, "fine\u200b").status().message(),
            "reason: character 5 (U+200B) is an invisible character");
  EXPECT_EQ(planner_->ApproveCalibration(pat_, 4, "\x1b[2Jcleared").status().message(),
            "reason: character 1 (U+001B) is a control character");
  EXPECT_EQ(planner_->ApproveCalibration(pat_, 4, std::string(kMaxReasonChars + 1, 'x'))
                .status()
                .message(),
            "reason: longer than 500 characters");
  EXPECT_TRUE(link_.uplinked.empty());
  EXPECT_TRUE(store_->plans().Plans()->empty());
}

// The rover's reply is read from its refusal code: a replay (an earlier uplink whose reply was
// lost) means the rover holds the plan.
TEST_F(PlannerTest, AReplayRefusalMeansTheRoverHoldsThePlan) {
  v1::UplinkReply replay;
  replay.set_refusal(v1::UPLINK_REFUSAL_REPLAY);
  replay.mutable_plan()->set_state(v1::PLAN_STATE_REJECTED);
  replay.mutable_plan()->set_reason("replay: sequence 7 was already received (pending)");
  link_.replies.push_back(replay);
  const auto plan = planner_->ApproveCalibration(pat_, 4, "sweep");
  ASSERT_TRUE(plan.ok()) << plan.status().message();
  EXPECT_EQ(plan->state, PlanState::kUplinked);
}

TEST_F(PlannerTest, AnUnreachableRoverLeavesThePlanSignedUntilTheNextSync) {
  // Heard from once (sol 3), then out of contact.
  ASSERT_TRUE(planner_->ApproveCalibration(pat_, 3, "first").ok());
  link_.uplinked.clear();
  link_.reachable = false;
  const auto plan = planner_->ApproveCalibration(pat_, 4, "sweep");
  ASSERT_TRUE(plan.ok()) << plan.status().message();
  EXPECT_EQ(plan->state, PlanState::kSigned);
  EXPECT_NE(watch_.view().last_error.find("uplink of " + plan->plan_id), std::string::npos)
      << watch_.view().last_error;
  link_.reachable = true;
  ASSERT_TRUE(planner_->UplinkPending().ok());
  EXPECT_EQ(StateOf(plan->sequence), PlanState::kPending);
  EXPECT_EQ(link_.uplinked.size(), 2u);
  // Uplinked once acknowledged: a further sync sends nothing.
  ASSERT_TRUE(planner_->UplinkPending().ok());
  EXPECT_EQ(link_.uplinked.size(), 2u);
}

TEST_F(PlannerTest, APlanNotYetUplinkedCanBeWithdrawnAndIsNeverSent) {
  ASSERT_TRUE(planner_->ApproveCalibration(pat_, 3, "heard").ok());
  link_.uplinked.clear();
  link_.reachable = false;
  const auto plan = planner_->ApproveCalibration(pat_, 4, "sweep");
  ASSERT_TRUE(plan.ok()) << plan.status().message();
  ASSERT_EQ(plan->state, PlanState::kSigned);
  const auto withdrawn = planner_->Withdraw(pat_, plan->sequence, "wrong sol");
  ASSERT_TRUE(withdrawn.ok()) << withdrawn.status().message();
  EXPECT_EQ(withdrawn->state, PlanState::kRejected);
  EXPECT_EQ(withdrawn->rover_reason, "withdrawn by pat: wrong sol");
  // Back in contact: nothing is sent, and the sol is free for another approval.
  link_.reachable = true;
  ASSERT_TRUE(planner_->UplinkPending().ok());
  EXPECT_EQ(link_.uplinked.size(), 1u);  // only the failed attempt while out of contact
  const auto again = planner_->ApproveCalibration(pat_, 4, "the right one");
  ASSERT_TRUE(again.ok()) << again.status().message();
  EXPECT_GT(again->sequence, plan->sequence);
  EXPECT_EQ(again->state, PlanState::kPending);
  bool audited = false;
  const std::vector<AuditRecord> audit = *store_->audit().AuditPage({.after = 0, .limit = 1000});
  for (const AuditRecord& r : audit) {
    audited |=
        r.action == "withdraw" && r.user == "pat" &&
        r.detail == "plan " + std::to_string(plan->sequence) + ": withdrawn by pat: wrong sol";
  }
  EXPECT_TRUE(audited);
}

TEST_F(PlannerTest, APlanTheRoverHoldsCannotBeWithdrawn) {
  const auto plan = planner_->ApproveCalibration(pat_, 3, "sweep");
  ASSERT_TRUE(plan.ok());
  ASSERT_EQ(plan->state, PlanState::kPending);
  const auto refused = planner_->Withdraw(pat_, plan->sequence, "too late");
  EXPECT_EQ(refused.status().code(), StatusCode::kConflict);
  EXPECT_NE(refused.status().message().find("is pending: only a plan the rover has not received"),
            std::string::npos)
      << refused.status().message();
  EXPECT_EQ(planner_->Withdraw(pat_, 999, "none").status().code(), StatusCode::kNotFound);
  EXPECT_EQ(StateOf(plan->sequence), PlanState::kPending);
}

TEST_F(PlannerTest, TheApprovalWindowCountsFromTheRoversSolAsLastHeardBeforeARestart) {
  link_.status.set_sol(40);
  ASSERT_TRUE(planner_->ApproveCalibration(pat_, 40, "heard at sol 40").ok());
  // A restarted ground (a new watch) with the rover out of contact.
  RoverWatch fresh;
  link_.reachable = false;
  Planner restarted(&store_->downlink(), &store_->observations(), &store_->targets(),
                    &store_->plans(), bank_.get(), &link_, &fresh, keys_.secret_key, calibration_,
                    PlanPolicy{3600, 2, "test-rover"});
  EXPECT_TRUE(restarted.ApproveCalibration(pat_, 42, "two ahead").ok());
  EXPECT_EQ(restarted.ApproveCalibration(pat_, 43, "three ahead").status().message(),
            "sol 43 is beyond the approval window: the rover's last known sol is 40 and "
            "approvals reach 2 sols ahead (approval_window_sols)");
}

TEST_F(PlannerTest, AStaleOrDecidedProposalOrATakenSolIsAConflictNamingWhy) {
  StoredProposal p = NewProposal("hips");
  const int64_t old_model = p.model_id;
  StoredModel model;
  model.algorithm = "hips";
  model.report_json = "{}";
  const int64_t stale = store_->targets().InsertProposals({p}, "sam")->front();
  const int64_t refit = *store_->models().InsertModel(model, "test");
  const auto refused = planner_->Approve(pat_, stale, 4, "go");
  EXPECT_EQ(refused.status().code(), StatusCode::kConflict);
  EXPECT_EQ(refused.status().message(), "stale: proposal " + std::to_string(stale) +
                                            " came from hips model " + std::to_string(old_model) +
                                            "; the models were refit since (now model " +
                                            std::to_string(refit) + "): propose again");

  p.model_id = refit;
  const int64_t current = store_->targets().InsertProposals({p}, "sam")->front();
  const auto approved = planner_->Approve(pat_, current, 4, "go");
  ASSERT_TRUE(approved.ok()) << approved.status().message();
  EXPECT_EQ(approved->plan_id, "sol4-move-7");
  EXPECT_EQ(planner_->Approve(pat_, current, 5, "again").status().message(),
            "proposal " + std::to_string(current) + " is already approved");
  const int64_t other = store_->targets().InsertProposals({p}, "sam")->front();
  EXPECT_EQ(planner_->Approve(pat_, other, 4, "same sol").status().message(),
            "sol 4 already has plan sol4-move-7 approved by pat");
  EXPECT_EQ(planner_->Approve(pat_, 999, 5, "none").status().code(), StatusCode::kNotFound);
  EXPECT_EQ(planner_->Propose(pat_, 999).status().code(), StatusCode::kNotFound);
  EXPECT_EQ(planner_->Approve(pat_, 999, 5, "none").status().message(), "no proposal 999");
}

TEST_F(PlannerTest, AnApprovedMoveAsksTheRoverForTheSidesItsCommandIsAimedFor) {
  StoredProposal p = NewProposal("joint");
  p.approach = (Eigen::VectorXd(5) << 1, -1, 0, 1, -1).finished();
  StoredProposal plain = p;
  plain.approach.resize(0);  // a model without backlash: any side
  const std::vector<int64_t> ids = *store_->targets().InsertProposals({p, plain}, "sam");
  ASSERT_TRUE(planner_->Approve(pat_, ids[0], 4, "aimed").ok());
  ASSERT_TRUE(planner_->Approve(pat_, ids[1], 5, "plain").ok());
  ASSERT_EQ(link_.uplinked.size(), 2u);
  const auto aimed = VerifyPlan(link_.uplinked[0], keys_.public_key);
  ASSERT_TRUE(aimed.ok()) << aimed.status().message();
  ASSERT_EQ(aimed->move().approach_size(), 5);
  for (int j = 0; j < 5; ++j) EXPECT_EQ(aimed->move().approach(j), p.approach[j]) << j;
  EXPECT_EQ(aimed->move().target().q_rad(2), 0.25);
  EXPECT_EQ(VerifyPlan(link_.uplinked[1], keys_.public_key)->move().approach_size(), 0);
}

TEST(WhyStale, NamesTheRefitOrTheNewObservations) {
  StoredProposal p;
  p.algorithm = "hips";
  p.model_id = 4;
  p.online_samples = 2;
  EXPECT_FALSE(WhyStale(p, 4, 2).has_value());
  EXPECT_EQ(*WhyStale(p, 5, 2),
            "came from hips model 4; the models were refit since (now model 5)");
  EXPECT_EQ(*WhyStale(p, 4, 3), "used 2 observed poses of its target, there are 3 now");
}

TEST(ApproachFrom, IsTheWayEachJointMovesAndAStillJointKeepsItsSide) {
  GroundReading last;
  last.q_measured = Eigen::Vector3d(0.1, 0.2, 0.3);
  last.approach = Eigen::Vector3d(-1, 1, -1);
  EXPECT_EQ(ApproachFrom(last, Eigen::Vector3d(0.2, 0.1, 0.3)), Eigen::Vector3d(1, -1, -1));
  last.approach.resize(0);  // a rover that does not report it: a still joint's side is unknown
  EXPECT_EQ(ApproachFrom(last, Eigen::Vector3d(0.2, 0.1, 0.3)), Eigen::Vector3d(1, -1, 0));
  EXPECT_EQ(ApproachFrom(last, Eigen::Vector2d(0.2, 0.1)).size(), 0);  // another arm's reading
}

}  // namespace
}  // namespace vgm

#include "vgm/storage/ground_store.h"

#include <gtest/gtest.h>
#include <sqlite3.h>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <thread>

namespace vgm {
namespace {

class GroundStoreTest : public ::testing::Test {
 protected:
  void SetUp() override {
    path_ = (std::filesystem::path(::testing::TempDir()) /
             ("ground_store_" +
              std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()) + ".db"))
                .string();
    for (const char* suffix : {"", "-wal", "-shm"}) std::filesystem::remove(path_ + suffix);
    auto store = GroundStore::Open(path_);
    ASSERT_TRUE(store.ok()) << store.status().message();
    store_ = std::move(*store);
  }
  // Raw SQL on the file, as another tool (or an attacker) would.
  int Sql(const std::string& sql) {
    sqlite3* db = nullptr;
    EXPECT_EQ(sqlite3_open(path_.c_str(), &db), SQLITE_OK);
    const int rc = sqlite3_exec(db, sql.c_str(), nullptr, nullptr, nullptr);
    sqlite3_close(db);
    return rc;
  }
  static GroundImage Image(uint64_t plan, int pose, const std::string& camera, uint64_t cursor) {
    GroundImage image;
    image.plan_sequence = plan;
    image.pose_index = pose;
    image.camera = camera;
    image.cursor = cursor;
    image.sha256 = "00";
    image.png = std::string("\x89PNG\0data", 9);
    return image;
  }
  int64_t Model(const std::string& algorithm) {
    StoredModel m;
    m.algorithm = algorithm;
    m.files["arm.json"] = "{}";
    m.report_json = "{}";
    auto id = store_->models().InsertModel(m, "test");
    EXPECT_TRUE(id.ok());
    return *id;
  }
  int64_t Target(const std::string& name) {
    GroundTarget t;
    t.name = name;
    t.designated_by = "sam";
    auto id = store_->targets().InsertTarget(t);
    EXPECT_TRUE(id.ok()) << id.status().message();
    return *id;
  }
  int64_t Proposal(int64_t target, int64_t model, const std::string& algorithm = "hips") {
    StoredProposal p;
    p.target_id = target;
    p.algorithm = algorithm;
    p.model_id = model;
    p.q = Eigen::VectorXd::Constant(5, 0.25);
    p.predicted_residual_mm = 0.5;
    auto ids = store_->targets().InsertProposals({p}, "sam");
    EXPECT_TRUE(ids.ok());
    return ids->front();
  }
  // A decision that takes the facts at their word (the planner's rules are tested with the
  // planner): the next sequence, signed "signed N"; `seen` keeps the facts it was given.
  static ApprovalDecision Accept(int64_t sol, ApprovalFacts* seen = nullptr) {
    return [=](const ApprovalFacts& facts) -> StatusOr<GroundPlan> {
      if (seen != nullptr) *seen = facts;
      GroundPlan plan;
      plan.sequence = facts.highest_sequence + 1;
      plan.sol = sol;
      plan.plan_id = "plan-" + std::to_string(plan.sequence);
      plan.kind = facts.proposal_id != 0 ? "move" : "calibration";
      plan.proposal_id = facts.proposal_id;
      plan.target_id = facts.proposal ? facts.proposal->target_id : 0;
      plan.approved_by = "pat";
      plan.reason = "test";
      plan.state = PlanState::kSigned;
      plan.signed_plan = "signed " + std::to_string(plan.sequence);
      return plan;
    };
  }
  std::string path_;
  std::unique_ptr<GroundStore> store_;
};

TEST_F(GroundStoreTest, DownlinkIsIdempotentAndKeepsTheHighestCursor) {
  DownlinkBatch batch;
  batch.cursor = 3;
  batch.images = {Image(1, 0, "left", 2), Image(1, 0, "right", 3)};
  batch.readings = {{1, 0, Eigen::VectorXd::Zero(5), Eigen::VectorXd::Constant(5, 0.1), 7, {}}};
  ASSERT_TRUE(store_->downlink().StoreDownlink(batch).ok());
  ASSERT_TRUE(store_->downlink().StoreDownlink(batch).ok());  // a replayed pull
  batch.cursor = 1;
  batch.images.clear();
  ASSERT_TRUE(store_->downlink().StoreDownlink(batch).ok());
  EXPECT_EQ(*store_->downlink().DownlinkCursor(), 3u);
  EXPECT_EQ(store_->observations().Counts()->images, 2);
  const auto poses = store_->observations().PosesToObserve(10);
  ASSERT_TRUE(poses.ok());
  ASSERT_EQ(poses->size(), 1u);
  EXPECT_EQ((*poses)[0].left.png, Image(1, 0, "left", 2).png);
  EXPECT_NEAR((*poses)[0].reading.q_measured[4], 0.1, 1e-15);

  Observation o;
  o.plan_sequence = 1;
  o.left = {(*poses)[0].left.id, true, {10.5, 20.25}, 0.9, ""};
  o.right = {(*poses)[0].right.id, false, {0, 0}, 0, "fiducial not found: no candidate"};
  ASSERT_TRUE(store_->observations().StoreObservation(o).ok());
  EXPECT_TRUE(store_->observations().PosesToObserve(10)->empty());
  EXPECT_EQ(store_->observations().Counts()->detections_refused, 1);
}

TEST_F(GroundStoreTest, ApprovalReadsTheFactsInItsTransactionAndStoresTheDecision) {
  const int64_t hips = Model("hips");
  const int64_t target = Target("rock");
  const int64_t a = Proposal(target, hips);
  ApprovalFacts facts;
  auto first = store_->plans().Approve(a, 4, Accept(4, &facts));
  ASSERT_TRUE(first.ok()) << first.status().message();
  ASSERT_TRUE(facts.proposal.has_value());
  EXPECT_EQ(facts.proposal->id, a);
  EXPECT_EQ(facts.current_model_id, hips);
  EXPECT_EQ(facts.observed_poses, 0);
  EXPECT_FALSE(facts.sol_holder.has_value());
  EXPECT_EQ(facts.highest_sequence, 0u);
  EXPECT_EQ((*store_->targets().FindProposal(a))->status, "approved");
  ASSERT_EQ(store_->plans().Decisions(target, 0, INT64_MAX)->size(), 1u);
  EXPECT_EQ((*store_->plans().FindPlan(first->sequence))->signed_plan, "signed 1");

  // The next approval for the sol sees who holds it and the refit.
  const int64_t refit = Model("hips");
  const int64_t b = Proposal(target, hips);
  ASSERT_TRUE(store_->plans()
                  .Approve(b, 4,
                           [&](const ApprovalFacts& f) -> StatusOr<GroundPlan> {
                             facts = f;
                             return Conflict("refused");
                           })
                  .status()
                  .code() == StatusCode::kConflict);
  ASSERT_TRUE(facts.sol_holder.has_value());
  EXPECT_EQ(facts.sol_holder->plan_id, "plan-1");
  EXPECT_EQ(facts.current_model_id, refit);
  EXPECT_EQ(facts.highest_sequence, 1u);
  EXPECT_EQ((*store_->targets().FindProposal(b))->status, "open");  // a refusal keeps nothing
  EXPECT_EQ(store_->plans().Plans()->size(), 1u);
}

// The database's own guard, whatever a caller decides: one live plan per sol.
TEST_F(GroundStoreTest, OneLivePlanPerSolAndRejectedPlansFreeTheirSol) {
  ASSERT_TRUE(store_->plans().Approve(0, 4, Accept(4)).ok());
  EXPECT_FALSE(store_->plans().Approve(0, 4, Accept(4)).ok());
  EXPECT_EQ(store_->plans().Plans()->size(), 1u);
  ASSERT_TRUE(store_->plans().UpdatePlanState(1, PlanState::kRejected, "fault protection").ok());
  ApprovalFacts facts;
  auto again = store_->plans().Approve(0, 4, Accept(4, &facts));
  ASSERT_TRUE(again.ok()) << again.status().message();
  EXPECT_FALSE(facts.sol_holder.has_value());
  EXPECT_EQ(again->sequence, 2u);
}

TEST_F(GroundStoreTest, ADecidedProposalCannotBeRejectedTwice) {
  const int64_t target = Target("rock");
  const int64_t current = Proposal(target, Model("hips"));
  ASSERT_TRUE(store_->plans().Reject(current, "pat", "too close to the wheel").ok());
  const Status again = store_->plans().Reject(current, "quinn", "no");
  EXPECT_EQ(again.code(), StatusCode::kConflict);
  const auto decisions = store_->plans().Decisions(target, 0, INT64_MAX);
  ASSERT_EQ(decisions->size(), 1u);
  EXPECT_EQ((*decisions)[0].reason, "too close to the wheel");
}

// A row damaged by another tool is an error naming the table, row and column: never an
// exception, never a silently wrong value.
TEST_F(GroundStoreTest, ImagesAreListedInPagesWithTheirPlanAndDetection) {
  DownlinkBatch batch;
  batch.cursor = 6;
  for (int pose = 0; pose < 3; ++pose) {
    batch.images.push_back(Image(4, pose, "left", static_cast<uint64_t>(2 * pose + 1)));
    batch.images.push_back(Image(4, pose, "right", static_cast<uint64_t>(2 * pose + 2)));
  }
  batch.images.push_back(Image(9, 0, "left", 7));
  batch.readings = {{4, 0, Eigen::VectorXd::Zero(5), Eigen::VectorXd::Zero(5), 7, {}}};
  batch.cursor = 7;
  ASSERT_TRUE(store_->downlink().StoreDownlink(batch).ok());
  const auto poses = store_->observations().PosesToObserve(1);
  ASSERT_TRUE(poses.ok() && poses->size() == 1) << poses.status().message();
  Observation o;
  o.plan_sequence = 4;
  o.left = {(*poses)[0].left.id, true, {10.5, 20.25}, 0.9, ""};
  o.right = {(*poses)[0].right.id, false, {0, 0}, 0, "no candidate"};
  ASSERT_TRUE(store_->observations().StoreObservation(o).ok());

  const auto first = store_->observations().ListImages({.after = 0, .limit = 4}, 0);
  ASSERT_TRUE(first.ok()) << first.status().message();
  ASSERT_EQ(first->size(), 4u);
  EXPECT_EQ((*first)[0].plan_sequence, 4u);
  EXPECT_EQ((*first)[0].bytes, 9);
  EXPECT_EQ((*first)[0].png_head, Image(4, 0, "left", 1).png);  // shorter than 33 bytes: all
  EXPECT_EQ((*first)[0].sol, -1);                               // no plan of the ground's
  ASSERT_TRUE((*first)[0].detection.has_value());
  EXPECT_TRUE((*first)[0].detection->found);
  EXPECT_DOUBLE_EQ((*first)[0].detection->uv.y(), 20.25);
  EXPECT_FALSE((*first)[1].detection->found);
  EXPECT_FALSE((*first)[2].detection.has_value());  // not observed yet
  const auto rest = store_->observations().ListImages({.after = first->back().id, .limit = 4}, 0);
  ASSERT_TRUE(rest.ok());
  EXPECT_EQ(rest->size(), 3u);
  const auto newest = store_->observations().ListImages({.limit = 2, .newest = true}, 0);
  ASSERT_TRUE(newest.ok());
  ASSERT_EQ(newest->size(), 2u);  // the last two of the seven, in id order
  EXPECT_EQ((*newest)[0].id, (*rest)[1].id);
  EXPECT_EQ((*newest)[1].id, (*rest)[2].id);
  const auto only9 = store_->observations().ListImages({.limit = 100}, 9);
  ASSERT_TRUE(only9.ok());
  ASSERT_EQ(only9->size(), 1u);
  EXPECT_EQ((*only9)[0].camera, "left");
}

TEST_F(GroundStoreTest, AProposalKeepsItsPredictedFiducial) {
  const int64_t hips = Model("hips");
  const int64_t target = Target("rock");
  StoredProposal p;
  p.target_id = target;
  p.algorithm = "hips";
  p.model_id = hips;
  p.q = Eigen::VectorXd::Constant(5, 0.25);
  PredictedFiducial f;
  f.p_Rover = {0.84, -0.13, 0.04};
  f.covariance_m2 << 1, 0.1, 0.2, 0.1, 2, 0.3, 0.2, 0.3, 3;
  f.covariance_m2 *= 1e-7;
  f.left = {{340.25, 307.5}, (Eigen::Matrix2d() << 0.5, 0.1, 0.1, 0.25).finished()};
  f.right = {{244.5, 306.75}, (Eigen::Matrix2d() << 0.6, -0.1, -0.1, 0.3).finished()};
  p.predicted = f;
  StoredProposal none = p;
  none.q.resize(0);
  none.predicted.reset();
  none.note = "out of reach";
  const auto ids = store_->targets().InsertProposals({p, none}, "sam");
  ASSERT_TRUE(ids.ok());
  const auto read = store_->targets().FindProposal(ids->front());
  ASSERT_TRUE(read.ok() && read->has_value());
  ASSERT_TRUE((*read)->predicted.has_value());
  EXPECT_EQ((*read)->predicted->p_Rover, f.p_Rover);
  EXPECT_EQ((*read)->predicted->covariance_m2, f.covariance_m2);
  EXPECT_EQ((*read)->predicted->left.uv, f.left.uv);
  EXPECT_EQ((*read)->predicted->right.covariance_px2, f.right.covariance_px2);
  EXPECT_FALSE((*store_->targets().FindProposal(ids->back()))->predicted.has_value());
  ASSERT_EQ(
      Sql("UPDATE proposals SET predicted = '1,2,3' WHERE id = " + std::to_string(ids->front())),
      SQLITE_OK);
  const auto damaged = store_->targets().FindProposal(ids->front());
  ASSERT_FALSE(damaged.ok());
  EXPECT_NE(damaged.status().message().find("column 'predicted': 3 numbers, not 22"),
            std::string::npos)
      << damaged.status().message();
}

TEST_F(GroundStoreTest, AVersionOneDatabaseGainsThePredictionColumn) {
  const int64_t proposal = Proposal(Target("rock"), Model("hips"));
  store_.reset();
  // Undo migrations 5 and 4 (approach), 3 (the history's indexes) and 2: the file is as
  // version 1 left it.
  ASSERT_EQ(Sql("ALTER TABLE proposals DROP COLUMN approach; "
                "ALTER TABLE readings DROP COLUMN approach; "
                "ALTER TABLE samples DROP COLUMN approach; "
                "DROP INDEX decisions_by_target; DROP INDEX plans_by_target; "
                "ALTER TABLE proposals DROP COLUMN predicted; DROP INDEX outcomes_by_plan; "
                "PRAGMA user_version = 1"),
            SQLITE_OK);
  auto reopened = GroundStore::Open(path_);
  ASSERT_TRUE(reopened.ok()) << reopened.status().message();
  const auto read = (*reopened)->targets().FindProposal(proposal);
  ASSERT_TRUE(read.ok() && read->has_value()) << read.status().message();
  EXPECT_FALSE((*read)->predicted.has_value());
  EXPECT_EQ((*read)->approach.size(), 0);
  EXPECT_NEAR((*read)->predicted_residual_mm, 0.5, 1e-15);
}

TEST_F(GroundStoreTest, AProposalKeepsTheSidesItsCommandIsAimedFor) {
  StoredProposal p;
  p.target_id = Target("rock");
  p.algorithm = "joint";
  p.model_id = Model("joint");
  p.q = Eigen::VectorXd::Constant(5, 0.25);
  p.approach = (Eigen::VectorXd(5) << 1, -1, 0, 1, -1).finished();
  StoredProposal none = p;
  none.approach.resize(0);  // a model without backlash assumes no side
  const auto ids = store_->targets().InsertProposals({p, none}, "sam");
  ASSERT_TRUE(ids.ok()) << ids.status().message();
  EXPECT_EQ((*store_->targets().FindProposal(ids->front()))->approach, p.approach);
  EXPECT_EQ((*store_->targets().FindProposal(ids->back()))->approach.size(), 0);
  // A damaged side is refused by name, not sent to the rover.
  ASSERT_EQ(
      Sql("UPDATE proposals SET approach = '1,2,0,1,-1' WHERE id = " + std::to_string(ids->back())),
      SQLITE_OK);
  const auto damaged = store_->targets().FindProposal(ids->back());
  ASSERT_FALSE(damaged.ok());
  EXPECT_NE(damaged.status().message().find("column 'approach': side 2 is 2, not -1, 0 or 1"),
            std::string::npos)
      << damaged.status().message();
  // A version 4 file: its proposals gain an empty approach.
  store_.reset();
  ASSERT_EQ(Sql("ALTER TABLE proposals DROP COLUMN approach; PRAGMA user_version = 4"), SQLITE_OK);
  auto reopened = GroundStore::Open(path_);
  ASSERT_TRUE(reopened.ok()) << reopened.status().message();
  const auto read = (*reopened)->targets().FindProposal(ids->front());
  ASSERT_TRUE(read.ok() && read->has_value()) << read.status().message();
  EXPECT_EQ((*read)->approach.size(), 0);
  EXPECT_EQ((*read)->q, p.q);
}

TEST_F(GroundStoreTest, ReadingsAndSamplesKeepTheApproachAndOlderRowsHaveNone) {
  // A reading from before the rover reported its approach, in a version 3 file.
  DownlinkBatch old_batch;
  old_batch.cursor = 2;
  old_batch.images = {Image(1, 0, "left", 1), Image(1, 0, "right", 2)};
  old_batch.readings = {{1, 0, Eigen::VectorXd::Zero(5), Eigen::VectorXd::Constant(5, 0.1), 7, {}}};
  ASSERT_TRUE(store_->downlink().StoreDownlink(old_batch).ok());
  store_.reset();
  ASSERT_EQ(Sql("ALTER TABLE proposals DROP COLUMN approach; "
                "ALTER TABLE readings DROP COLUMN approach; "
                "ALTER TABLE samples DROP COLUMN approach; PRAGMA user_version = 3"),
            SQLITE_OK);
  auto reopened = GroundStore::Open(path_);
  ASSERT_TRUE(reopened.ok()) << reopened.status().message();
  store_ = std::move(*reopened);
  auto last = store_->downlink().LastReading();
  ASSERT_TRUE(last.ok() && last->has_value()) << last.status().message();
  EXPECT_EQ((*last)->approach.size(), 0);  // not reported

  DownlinkBatch batch;
  batch.cursor = 4;
  batch.images = {Image(2, 0, "left", 3), Image(2, 0, "right", 4)};
  Eigen::VectorXd approach(5);
  approach << 1, -1, 0, 1, -1;
  batch.readings = {
      {2, 0, Eigen::VectorXd::Zero(5), Eigen::VectorXd::Constant(5, 0.2), 8, approach}};
  ASSERT_TRUE(store_->downlink().StoreDownlink(batch).ok());
  last = store_->downlink().LastReading();
  ASSERT_TRUE(last.ok() && last->has_value());
  EXPECT_EQ((*last)->plan_sequence, 2u);  // the newest
  EXPECT_EQ((*last)->approach, approach);
  EXPECT_NEAR((*last)->q_measured[0], 0.2, 1e-15);

  const auto poses = store_->observations().PosesToObserve(10);
  ASSERT_TRUE(poses.ok()) << poses.status().message();
  ASSERT_EQ(poses->size(), 2u);
  for (const PoseToObserve& pose : *poses) {
    Observation o;
    o.plan_sequence = pose.plan_sequence;
    o.pose_index = pose.pose_index;
    o.left = {pose.left.id, true, {10.5, 20.25}, 0.9, ""};
    o.right = {pose.right.id, true, {11.5, 20.25}, 0.9, ""};
    StoredSample sample;
    sample.plan_sequence = pose.plan_sequence;
    sample.sample = {pose.reading.q_measured, o.left.uv, o.right.uv, pose.reading.approach};
    o.sample = sample;
    ASSERT_TRUE(store_->observations().StoreObservation(o).ok());
  }
  const auto samples = store_->observations().Samples(0);
  ASSERT_TRUE(samples.ok()) << samples.status().message();
  ASSERT_EQ(samples->size(), 2u);
  EXPECT_EQ((*samples)[0].sample.approach.size(), 0);
  EXPECT_EQ((*samples)[1].sample.approach, approach);
}

TEST_F(GroundStoreTest, ADamagedFileIsRefusedWhenOpened) {
  DownlinkBatch batch;
  for (int pose = 0; pose < 40; ++pose) {
    GroundImage image = Image(1, pose, "left", static_cast<uint64_t>(pose + 1));
    image.png = std::string(3000, static_cast<char>('a' + pose % 26));
    batch.images.push_back(image);
  }
  batch.cursor = 40;
  ASSERT_TRUE(store_->downlink().StoreDownlink(batch).ok());
  for (int i = 0; i < 30; ++i) Target("rock " + std::to_string(i));
  store_.reset();  // closes: the WAL is checkpointed into the file
  ASSERT_FALSE(std::filesystem::exists(path_ + "-wal") &&
               std::filesystem::file_size(path_ + "-wal") > 0);
  {
    // Scribble over a page in the middle, as a failing disk would.
    std::fstream file(path_, std::ios::in | std::ios::out | std::ios::binary);
    const auto size = std::filesystem::file_size(path_);
    ASSERT_GT(size, 40000u);
    file.seekp(static_cast<std::streamoff>(size / 2 / 4096 * 4096));
    const std::string garbage(4096, '\xab');
    file.write(garbage.data(), static_cast<std::streamsize>(garbage.size()));
  }
  const auto reopened = GroundStore::Open(path_);
  ASSERT_FALSE(reopened.ok());
  EXPECT_NE(reopened.status().message().find("integrity check failed"), std::string::npos)
      << reopened.status().message();
}

TEST_F(GroundStoreTest, ASchemaChangedByHandIsRefusedByName) {
  store_.reset();
  // Each a database whose version number is right but whose tables are not its version's.
  const std::vector<std::pair<std::string, std::string>> edits = {
      {"DROP INDEX proposals_by_target", "index proposals_by_target is missing"},
      {"ALTER TABLE targets ADD COLUMN colour TEXT", "table targets differs"},
      {"CREATE TABLE notes (x)", "table notes is not part of this schema"},
  };
  const std::string pristine = path_ + ".pristine";
  std::filesystem::copy_file(path_, pristine, std::filesystem::copy_options::overwrite_existing);
  for (const auto& [sql, said] : edits) {
    SCOPED_TRACE(sql);
    std::filesystem::copy_file(pristine, path_, std::filesystem::copy_options::overwrite_existing);
    ASSERT_EQ(Sql(sql), SQLITE_OK);
    const auto reopened = GroundStore::Open(path_);
    ASSERT_FALSE(reopened.ok());
    EXPECT_NE(reopened.status().message().find("schema check: " + said), std::string::npos)
        << reopened.status().message();
  }
  std::filesystem::copy_file(pristine, path_, std::filesystem::copy_options::overwrite_existing);
  EXPECT_TRUE(GroundStore::Open(path_).ok());
}

// An online backup while another connection (as vgm-groundd's would be) keeps writing: each copy
// opens as a ground database (quick_check, schema check), passes integrity_check, and holds a
// consistent prefix of the writes: never fewer rows than before it began, never more than after.
TEST_F(GroundStoreTest, ABackupTakenWhileAnotherConnectionWritesIsAConsistentSnapshot) {
  auto writer_store = GroundStore::Open(path_);
  ASSERT_TRUE(writer_store.ok()) << writer_store.status().message();
  std::atomic<int> written{0};
  std::atomic<bool> stop{false};
  std::thread writer([&] {
    while (!stop) {
      ASSERT_TRUE((*writer_store)->audit().Audit("pat", "note", std::string(500, 'x')).ok());
      ++written;
    }
  });
  int previous = 0;
  for (int i = 0; i < 8; ++i) {
    while (written < (i + 1) * 40) std::this_thread::yield();
    const std::string copy = path_ + ".backup" + std::to_string(i);
    for (const char* suffix : {"", "-wal", "-shm"}) std::filesystem::remove(copy + suffix);
    const int before = written;
    const auto pages = store_->Backup(copy);
    const int after = written;
    ASSERT_TRUE(pages.ok()) << pages.status().message();
    EXPECT_GT(*pages, 0);
    auto restored = GroundStore::Open(copy);
    ASSERT_TRUE(restored.ok()) << restored.status().message();
    const auto rows = (*restored)->audit().AuditPage({.after = 0, .limit = 1000000});
    ASSERT_TRUE(rows.ok());
    const int count = static_cast<int>(rows->size());
    EXPECT_GE(count, before);
    EXPECT_LE(count, after);
    EXPECT_GE(count, previous);
    previous = count;
    // Never over an existing file.
    const auto again = store_->Backup(copy);
    ASSERT_FALSE(again.ok());
    EXPECT_NE(again.status().message().find("exists"), std::string::npos);
  }
  stop = true;
  writer.join();
  EXPECT_GT(previous, 0);
}

TEST_F(GroundStoreTest, ADamagedRowIsAnErrorNamingTableRowAndColumn) {
  const int64_t hips = Model("hips");
  const int64_t target = Target("rock");
  const int64_t proposal = Proposal(target, hips);
  ASSERT_TRUE(store_->plans().Approve(proposal, 3, Accept(3)).ok());
  ASSERT_EQ(Sql("UPDATE proposals SET q = '0.25,oops' WHERE id = " + std::to_string(proposal)),
            SQLITE_OK);
  const auto read = store_->targets().FindProposal(proposal);
  ASSERT_FALSE(read.ok());
  EXPECT_EQ(read.status().message(), "ground.db: table proposals, row " + std::to_string(proposal) +
                                         ": column 'q': 'oops' is not a finite number");
  ASSERT_EQ(Sql("UPDATE plans SET state = 'lost'"), SQLITE_OK);
  const auto plans = store_->plans().Plans();
  ASSERT_FALSE(plans.ok());
  EXPECT_EQ(plans.status().message(),
            "ground.db: table plans, row 1: column 'state': 'lost' is not a plan state");
  ASSERT_EQ(Sql("UPDATE models SET files = '{not json'"), SQLITE_OK);
  const auto models = store_->models().CurrentModels();
  ASSERT_FALSE(models.ok());
  EXPECT_NE(models.status().message().find("table models, row 1: column 'files'"),
            std::string::npos)
      << models.status().message();
}

TEST(PlanStateNames, RoundTripAndOnlyTheRoversFiveHaveNumbers) {
  for (PlanState s :
       {PlanState::kPending, PlanState::kExecuting, PlanState::kExecuted, PlanState::kRejected,
        PlanState::kAborted, PlanState::kSigned, PlanState::kUplinked}) {
    EXPECT_EQ(ParsePlanState(ToString(s)), s) << ToString(s);
  }
  EXPECT_FALSE(ParsePlanState("Pending").has_value());
  EXPECT_EQ(RoverPlanState(3), PlanState::kExecuted);
  EXPECT_FALSE(RoverPlanState(0).has_value());
  EXPECT_FALSE(RoverPlanState(6).has_value());  // kSigned is the ground's alone
  EXPECT_TRUE(IsFinal(PlanState::kAborted));
  EXPECT_FALSE(IsFinal(PlanState::kUplinked));
}

TEST_F(GroundStoreTest, TargetNamesAreUnique) {
  (void)Target("rock");
  GroundTarget again;
  again.name = "rock";
  EXPECT_EQ(store_->targets().InsertTarget(again).status().code(), StatusCode::kConflict);
}

TEST_F(GroundStoreTest, AuditLogIsAppendOnly) {
  ASSERT_TRUE(store_->audit().Audit("pat", "note", "first").ok());
  store_.reset();
  EXPECT_NE(Sql("UPDATE audit SET detail = 'forged'"), SQLITE_OK);
  EXPECT_NE(Sql("DELETE FROM audit"), SQLITE_OK);
  store_ = GroundStore::Open(path_).value();
  const auto entries = store_->audit().AuditPage({.after = 0, .limit = 1000});
  ASSERT_EQ(entries->size(), 1u);
  EXPECT_EQ((*entries)[0].detail, "first");
}

TEST_F(GroundStoreTest, TheAuditLogIsReadInPages) {
  for (int i = 1; i <= 7; ++i)
    ASSERT_TRUE(store_->audit().Audit("pat", "note", std::to_string(i)).ok());
  const auto first = store_->audit().AuditPage({.after = 0, .limit = 3});
  ASSERT_TRUE(first.ok());
  ASSERT_EQ(first->size(), 3u);
  EXPECT_EQ((*first)[2].detail, "3");
  const auto next = store_->audit().AuditPage({.after = (*first)[2].id, .limit = 3});
  ASSERT_EQ(next->size(), 3u);
  EXPECT_EQ((*next)[0].detail, "4");
  const auto newest = store_->audit().AuditPage({.limit = 2, .newest = true});
  ASSERT_EQ(newest->size(), 2u);
  EXPECT_EQ((*newest)[0].detail, "6");  // oldest first within the page
  EXPECT_EQ((*newest)[1].detail, "7");
}

TEST_F(GroundStoreTest, TargetsAndPlansAreReadInPages) {
  for (int i = 1; i <= 5; ++i) (void)Target("rock " + std::to_string(i));
  // Sequences 1..4 for sols 9, 8, 7, 6: a page follows the sequence, not the sol.
  for (int sol = 9; sol >= 6; --sol) ASSERT_TRUE(store_->plans().Approve(0, sol, Accept(sol)).ok());
  const auto first = store_->targets().TargetsPage({.after = 0, .limit = 2});
  ASSERT_TRUE(first.ok()) << first.status().message();
  ASSERT_EQ(first->size(), 2u);
  EXPECT_EQ((*first)[1].name, "rock 2");
  const auto next = store_->targets().TargetsPage({.after = (*first)[1].id, .limit = 2});
  ASSERT_EQ(next->size(), 2u);
  EXPECT_EQ((*next)[0].name, "rock 3");
  const auto newest = store_->targets().TargetsPage({.after = 1, .limit = 2, .newest = true});
  ASSERT_EQ(newest->size(), 2u);
  EXPECT_EQ((*newest)[0].name, "rock 4");  // `after` ignored, oldest first within the page
  EXPECT_EQ((*newest)[1].name, "rock 5");
  EXPECT_EQ(*store_->targets().TargetCount(), 5);

  const auto plans = store_->plans().PlansPage({.after = 1, .limit = 2});
  ASSERT_TRUE(plans.ok()) << plans.status().message();
  ASSERT_EQ(plans->size(), 2u);
  EXPECT_EQ((*plans)[0].sequence, 2u);
  EXPECT_EQ((*plans)[1].sol, 7);
  const auto last = store_->plans().PlansPage({.limit = 3, .newest = true});
  ASSERT_EQ(last->size(), 3u);
  EXPECT_EQ((*last)[0].sequence, 2u);
  EXPECT_EQ((*last)[2].sequence, 4u);
  EXPECT_TRUE(store_->plans().PlansPage({.after = 4, .limit = 10})->empty());
  EXPECT_EQ(*store_->plans().PlanCount(), 4);
}

TEST_F(GroundStoreTest, RefusesADatabaseFromANewerServer) {
  store_.reset();
  ASSERT_EQ(Sql("PRAGMA user_version = " + std::to_string(GroundStore::SchemaVersion() + 1)),
            SQLITE_OK);
  auto reopened = GroundStore::Open(path_);
  ASSERT_FALSE(reopened.ok());
  EXPECT_NE(reopened.status().message().find("newer than this server"), std::string::npos);
  EXPECT_NE(reopened.status().message().find(path_), std::string::npos);
}

TEST_F(GroundStoreTest, ReopeningKeepsTheSchemaAndData) {
  (void)Target("rock");
  store_.reset();
  auto reopened = GroundStore::Open(path_);
  ASSERT_TRUE(reopened.ok()) << reopened.status().message();
  EXPECT_EQ((*reopened)->targets().Targets()->size(), 1u);
}

}  // namespace
}  // namespace vgm

#include "vgm/storage/rover_store.h"

#include <gtest/gtest.h>
#include <sqlite3.h>

#include <filesystem>
#include <fstream>
#include <limits>

namespace vgm {
namespace {

class RoverStoreTest : public ::testing::Test {
 protected:
  void SetUp() override {
    path_ = (std::filesystem::path(::testing::TempDir()) /
             ("rover_store_" +
              std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()) + ".db"))
                .string();
    for (const char* suffix : {"", "-wal", "-shm"}) std::filesystem::remove(path_ + suffix);
  }
  static StoredPlan Plan(uint64_t sequence) {
    StoredPlan plan;
    plan.sequence = sequence;
    plan.sol = 4;
    plan.plan_id = "p" + std::to_string(sequence);
    plan.poses_total = 3;
    plan.signed_plan = std::string("\0\x01signed", 8);
    return plan;
  }
  std::string path_;
};

TEST_F(RoverStoreTest, PlansAndOutboxPersistAcrossReopen) {
  {
    auto store = RoverStore::Open(path_);
    ASSERT_TRUE(store.ok()) << store.status().message();
    ASSERT_TRUE((*store)->InsertPlan(Plan(3), {}).ok());
    StoredPlan plan = Plan(3);
    plan.state = PlanState::kExecuting;
    plan.poses_done = 1;
    const std::string png(100000, '\x89');
    ASSERT_TRUE((*store)
                    ->UpdatePlan(plan, {{.kind = "reading",
                                         .plan_sequence = 3,
                                         .pose_index = 0,
                                         .camera = "",
                                         .payload = "r0"},
                                        {.kind = "image",
                                         .plan_sequence = 3,
                                         .pose_index = 0,
                                         .camera = "left",
                                         .payload = png}})
                    .ok());
    ASSERT_TRUE((*store)->SetValue("manual_sol", 4).ok());
    ASSERT_TRUE((*store)->SetValue("manual_sol", 5).ok());
  }
  auto store = RoverStore::Open(path_);
  ASSERT_TRUE(store.ok());
  auto plan = (*store)->FindPlan(3);
  ASSERT_TRUE(plan.ok() && plan->has_value());
  EXPECT_EQ((*plan)->state, PlanState::kExecuting);
  EXPECT_EQ((*plan)->poses_done, 1);
  EXPECT_EQ((*plan)->signed_plan, std::string("\0\x01signed", 8));  // bytes, not text
  EXPECT_EQ(*(*store)->HighestSequence(), 3u);
  EXPECT_EQ(**(*store)->GetValue("manual_sol"), 5);
  auto records = (*store)->OutboxAfter(0, 0);
  ASSERT_TRUE(records.ok());
  ASSERT_EQ(records->size(), 2u);
  EXPECT_LT((*records)[0].cursor, (*records)[1].cursor);
  EXPECT_EQ((*records)[1].payload.size(), 100000u);
  EXPECT_EQ((*records)[1].camera, "left");
  EXPECT_EQ((*store)->OutboxAfter((*records)[0].cursor, 0)->size(), 1u);
  EXPECT_EQ((*store)->OutboxAfter(0, 1)->size(), 1u);
}

TEST_F(RoverStoreTest, AFailedChangeLeavesNothingBehind) {
  auto store = RoverStore::Open(path_);
  ASSERT_TRUE(store.ok());
  ASSERT_TRUE((*store)->InsertPlan(Plan(1), {}).ok());
  // The same sequence again, with a record: refused, and the record is not appended either.
  const Status duplicate = (*store)->InsertPlan(
      Plan(1),
      {{.kind = "outcome", .plan_sequence = 1, .pose_index = -1, .camera = "", .payload = "x"}});
  EXPECT_FALSE(duplicate.ok());
  EXPECT_EQ(*(*store)->LastCursor(), 0u);
  // An update of a plan that does not exist, likewise.
  const Status missing = (*store)->UpdatePlan(
      Plan(9),
      {{.kind = "reading", .plan_sequence = 9, .pose_index = 0, .camera = "", .payload = "x"}});
  EXPECT_NE(missing.message().find("plan 9 is not in the rover database"), std::string::npos);
  EXPECT_EQ(*(*store)->LastCursor(), 0u);
}

TEST_F(RoverStoreTest, RefusesAFileThatIsNotARoverDatabase) {
  std::ofstream(path_) << "not a database, just text that is long enough to have a header\n";
  auto store = RoverStore::Open(path_);
  ASSERT_FALSE(store.ok());
  EXPECT_NE(store.status().message().find(path_), std::string::npos) << store.status().message();
}

TEST_F(RoverStoreTest, RefusesAnUnknownSchemaVersion) {
  {
    auto store = RoverStore::Open(path_);
    ASSERT_TRUE(store.ok());
    ASSERT_TRUE((*store)->SetValue("schema_version", 99).ok());
  }
  auto store = RoverStore::Open(path_);
  ASSERT_FALSE(store.ok());
  EXPECT_NE(store.status().message().find("schema version 99"), std::string::npos)
      << store.status().message();
}

// CREATE TABLE IF NOT EXISTS keeps a table of the same name whatever its columns: the schema
// check is what refuses one that is not this version's.
TEST_F(RoverStoreTest, RefusesATableThatIsNotThisVersions) {
  ASSERT_TRUE(RoverStore::Open(path_).ok());
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(path_.c_str(), &db), SQLITE_OK);
  ASSERT_EQ(sqlite3_exec(db, "ALTER TABLE outbox ADD COLUMN extra TEXT", nullptr, nullptr, nullptr),
            SQLITE_OK);
  sqlite3_close(db);
  auto store = RoverStore::Open(path_);
  ASSERT_FALSE(store.ok());
  EXPECT_NE(store.status().message().find("schema check: table outbox differs"), std::string::npos)
      << store.status().message();
}

TEST_F(RoverStoreTest, KeepsUnsignedSequencesInOrderAcrossTwoToTheSixtyThree) {
  constexpr uint64_t kTop = std::numeric_limits<uint64_t>::max();
  constexpr uint64_t kAbove = (uint64_t{1} << 63) + 7;
  auto store = RoverStore::Open(path_);
  ASSERT_TRUE(store.ok());
  EXPECT_EQ((*store)->HighestSequence().value(), 0u);
  for (uint64_t sequence : {uint64_t{3}, kAbove, kTop}) {
    OutboxRecord record;
    record.kind = "outcome";
    record.plan_sequence = sequence;
    ASSERT_TRUE((*store)->InsertPlan(Plan(sequence), {record}).ok());
  }
  EXPECT_EQ((*store)->HighestSequence().value(), kTop);
  const auto plans = (*store)->Plans(std::nullopt).value();
  ASSERT_EQ(plans.size(), 3u);
  EXPECT_EQ(plans[0].sequence, 3u);
  EXPECT_EQ(plans[1].sequence, kAbove);
  EXPECT_EQ(plans[2].sequence, kTop);
  EXPECT_EQ((*store)->FindPlan(kAbove).value()->plan_id, Plan(kAbove).plan_id);
  const auto records = (*store)->OutboxAfter(0, 0).value();
  ASSERT_EQ(records.size(), 3u);
  EXPECT_EQ(records[2].plan_sequence, kTop);
  EXPECT_TRUE((*store)->OutboxAfter(kAbove, 0).value().empty());  // no cursor is that high
}

TEST_F(RoverStoreTest, MigratesAVersionOneDatabase) {
  // A version-1 file as that daemon wrote it: sequences as plain signed integers.
  {
    auto store = RoverStore::Open(path_);
    ASSERT_TRUE(store.ok());
  }
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(path_.c_str(), &db), SQLITE_OK);
  ASSERT_EQ(sqlite3_exec(db,
                         "DELETE FROM plans; DELETE FROM outbox;"
                         "INSERT INTO plans VALUES (5, 4, 'p5', 3, 'done', 3, 3, 1, 2, 3, X'00');"
                         "INSERT INTO outbox (kind, plan_sequence, pose_index, camera, payload) "
                         "VALUES ('outcome', 5, -1, '', X'');"
                         "UPDATE meta SET value = 1 WHERE key = 'schema_version';",
                         nullptr, nullptr, nullptr),
            SQLITE_OK);
  sqlite3_close(db);
  auto store = RoverStore::Open(path_);
  ASSERT_TRUE(store.ok()) << store.status().message();
  EXPECT_EQ((*store)->GetValue("schema_version").value(), 2);
  EXPECT_EQ((*store)->HighestSequence().value(), 5u);
  const auto plan = (*store)->FindPlan(5).value();
  ASSERT_TRUE(plan.has_value());
  EXPECT_EQ(plan->state, PlanState::kExecuted);
  EXPECT_EQ((*store)->OutboxAfter(0, 0).value().at(0).plan_sequence, 5u);
}

}  // namespace
}  // namespace vgm

// ModelBank in process: a real ground.db, the nominal testbed, real fits.
#include "vgm/server/model_bank.h"

#include <gtest/gtest.h>

#include "ground_parts_fixtures.h"
#include "vgm/camera/projection.h"

namespace vgm {
namespace {

class ModelBankTest : public ::testing::Test {
 protected:
  void SetUp() override {
    store_ = testing::FreshGroundStore();
    ASSERT_NE(store_, nullptr);
    auto nominal = ReadNominalSystem(VGM_SOURCE_DIR "/data/testbed");
    ASSERT_TRUE(nominal.ok()) << nominal.status().message();
    nominal_ = *nominal;
    bank_ =
        std::make_unique<ModelBank>(&store_->observations(), &store_->models(), &store_->plans(),
                                    nominal_, std::vector<std::string>{"flight"});
  }
  // A calibration sweep approved for `sol`, still pending on the rover.
  uint64_t Sweep(int64_t sol) {
    auto plan =
        store_->plans().Approve(0, sol, [sol](const ApprovalFacts& facts) -> StatusOr<GroundPlan> {
          GroundPlan p;
          p.sequence = facts.highest_sequence + 1;
          p.sol = sol;
          p.plan_id = "sweep-" + std::to_string(p.sequence);
          p.kind = "calibration";
          p.approved_by = "pat";
          p.reason = "test";
          p.state = PlanState::kPending;
          return p;
        });
    EXPECT_TRUE(plan.ok()) << plan.status().message();
    return plan->sequence;
  }
  // One calibration pose of plan `sequence` observed: its images, reading and sample.
  void Observed(uint64_t sequence, int pose) {
    DownlinkBatch batch;
    batch.cursor = ++cursor_;
    const Eigen::VectorXd q = DhChain(nominal_.arm).MidRange();
    batch.readings = {{sequence, pose, q, q, 0, {}}};
    for (const char* camera : {"left", "right"}) {
      GroundImage image;
      image.plan_sequence = sequence;
      image.pose_index = pose;
      image.camera = camera;
      image.cursor = cursor_;
      image.png = "png";
      batch.images.push_back(image);
    }
    ASSERT_TRUE(store_->downlink().StoreDownlink(batch).ok());
    const auto poses = store_->observations().PosesToObserve(8);
    ASSERT_TRUE(poses.ok() && !poses->empty());
    Observation o;
    o.plan_sequence = sequence;
    o.pose_index = pose;
    o.left = {poses->front().left.id, true, {300, 200}, 1, ""};
    o.right = {poses->front().right.id, true, {280, 200}, 1, ""};
    StoredSample sample;
    sample.plan_sequence = sequence;
    sample.pose_index = pose;
    sample.sample = {q, o.left.uv, o.right.uv, Eigen::VectorXd()};
    o.sample = sample;
    ASSERT_TRUE(store_->observations().StoreObservation(o).ok());
  }

  std::unique_ptr<GroundStore> store_;
  NominalSystem nominal_;
  std::unique_ptr<ModelBank> bank_;
  uint64_t cursor_ = 0;
};

// Issue #14's first finding: a calibration approved for a far-future sol held every refit back.
TEST_F(ModelBankTest, ASweepNotYetBegunDoesNotHoldTheRefitBack) {
  ASSERT_TRUE(bank_->RefitIfNeeded().ok());  // the first fit, on no samples
  ASSERT_NE(bank_->Get("flight"), nullptr);
  const uint64_t first = Sweep(1);
  ASSERT_NO_FATAL_FAILURE(Observed(first, 0));
  // Its poses are coming in and its outcome is not: wait for the rest.
  EXPECT_FALSE(*bank_->RefitIfNeeded());
  ASSERT_TRUE(store_->plans().UpdatePlanState(first, PlanState::kExecuted, "").ok());
  Sweep(1000000000000000);  // approved for sol 10^15
  EXPECT_TRUE(*bank_->RefitIfNeeded());
  EXPECT_EQ(bank_->Get("flight")->row.sample_count, 1);
}

TEST_F(ModelBankTest, FitsWithTheConfiguredDetectorSigma) {
  // No samples: the flight standard's predicted residual is the designation's detection noise
  // through the cameras, so it scales with the stated sigma the bank was given.
  FitOptions coarse;
  coarse.sigma_px = 1.0;
  ModelBank fine_bank(&store_->observations(), &store_->models(), &store_->plans(), nominal_,
                      {"flight"});
  ModelBank coarse_bank(&store_->observations(), &store_->models(), &store_->plans(), nominal_,
                        {"flight"}, coarse);
  ASSERT_TRUE(fine_bank.RefitIfNeeded().ok());
  ASSERT_TRUE(coarse_bank.RefitIfNeeded().ok());
  const Eigen::Vector3d p_Rover =
      DhChain(nominal_.arm).ToolPosition(DhChain(nominal_.arm).MidRange());
  const Eigen::Vector2d uv_left = ProjectToPixel(nominal_.left, p_Rover).value();
  const Eigen::Vector2d uv_right = ProjectToPixel(nominal_.right, p_Rover).value();
  const auto fine = fine_bank.Get("flight")->algorithm->Propose(uv_left, uv_right);
  const auto wide = coarse_bank.Get("flight")->algorithm->Propose(uv_left, uv_right);
  ASSERT_TRUE(fine.ok() && wide.ok()) << fine.status().message() << wide.status().message();
  EXPECT_NEAR(wide->predicted_residual_mm / fine->predicted_residual_mm, 10.0, 0.01);
}

}  // namespace
}  // namespace vgm

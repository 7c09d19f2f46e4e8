// DownlinkIntake in process: a real ground.db, a scripted rover.
#include "vgm/server/downlink_intake.h"

#include <gtest/gtest.h>

#include "ground_parts_fixtures.h"
#include "vgm/imaging/image.h"
#include "vgm/plan/plan_signing.h"

namespace vgm {
namespace {

class DownlinkIntakeTest : public ::testing::Test {
 protected:
  void SetUp() override {
    store_ = testing::FreshGroundStore();
    ASSERT_NE(store_, nullptr);
    GroundConfig::Downlink config;
    config.chunk_bytes = 1024;
    intake_ = std::make_unique<DownlinkIntake>(&store_->downlink(), &link_, config);
  }
  // One PNG as the rover sends it: chunks of 100 bytes under one cursor, each stating the
  // SHA-256 of `stated` (the image itself unless a test damages it).
  void AddImage(uint64_t cursor, const std::string& camera, const std::string& png,
                const std::string& stated) {
    for (size_t offset = 0; offset < png.size(); offset += 100) {
      v1::DownlinkRecord record;
      record.set_cursor(cursor);
      v1::ImageChunk* chunk = record.mutable_image();
      chunk->set_plan_sequence(1);
      chunk->set_pose_index(0);
      chunk->set_camera(camera);
      chunk->set_total_bytes(png.size());
      chunk->set_offset(offset);
      chunk->set_data(png.substr(offset, 100));
      chunk->set_sha256(Sha256Hex(stated));
      link_.records.push_back(record);
    }
  }
  static std::string Png() {
    GrayImage image(32, 24, 8);
    for (size_t i = 0; i < image.pixels.size(); ++i) image.pixels[i] = uint16_t(i % 251);
    return EncodePng(image);
  }

  testing::FakeRoverLink link_;
  std::unique_ptr<GroundStore> store_;
  std::unique_ptr<DownlinkIntake> intake_;
};

TEST_F(DownlinkIntakeTest, StoresWholeImagesReadingsAndOutcomes) {
  AddImage(1, "left", Png(), Png());
  v1::DownlinkRecord reading;
  reading.set_cursor(2);
  reading.mutable_reading()->set_plan_sequence(1);
  for (double q : {0.1, 0.2, 0.3, 0.4, 0.5}) {
    reading.mutable_reading()->mutable_q_measured()->add_q_rad(q);
    reading.mutable_reading()->mutable_q_commanded()->add_q_rad(q);
  }
  for (int a : {1, -1, 0, 1, 1}) reading.mutable_reading()->add_approach(a);
  link_.records.push_back(reading);
  v1::DownlinkRecord outcome;
  outcome.set_cursor(3);
  outcome.mutable_outcome()->set_sequence(1);
  outcome.mutable_outcome()->set_state(v1::PLAN_STATE_EXECUTED);
  link_.records.push_back(outcome);

  DownlinkIntake::Pulled pulled;
  ASSERT_TRUE(intake_->Pull(&pulled).ok());
  EXPECT_EQ(pulled.records, 3);
  EXPECT_EQ(pulled.images, 1);
  EXPECT_EQ(*store_->downlink().DownlinkCursor(), 3u);
  const auto image = store_->observations().FindImage(1, 0, "left");
  ASSERT_TRUE(image.ok() && image->has_value());
  EXPECT_TRUE((*image)->ok);
  EXPECT_EQ((*image)->png, Png());
  const auto last = store_->downlink().LastReading();
  ASSERT_TRUE(last.ok() && last->has_value());
  Eigen::VectorXd approach(5);
  approach << 1, -1, 0, 1, 1;
  EXPECT_EQ((*last)->approach, approach);
  // Nothing new: nothing pulled, the cursor stays.
  DownlinkIntake::Pulled again;
  ASSERT_TRUE(intake_->Pull(&again).ok());
  EXPECT_EQ(again.records, 0);
}

TEST_F(DownlinkIntakeTest, ADamagedImageIsFetchedAgainThenKeptAsRefused) {
  AddImage(1, "left", Png(), "not the image");
  for (int attempt = 1; attempt < DownlinkIntake::kMaxImageAttempts; ++attempt) {
    DownlinkIntake::Pulled pulled;
    const Status status = intake_->Pull(&pulled);
    ASSERT_FALSE(status.ok());
    EXPECT_NE(status.message().find("downlink record 1: checksum mismatch"), std::string::npos)
        << status.message();
    EXPECT_NE(status.message().find("fetching it again"), std::string::npos);
    EXPECT_EQ(*store_->downlink().DownlinkCursor(), 0u);  // not past it: it comes again
  }
  DownlinkIntake::Pulled pulled;
  ASSERT_TRUE(intake_->Pull(&pulled).ok());
  EXPECT_EQ(*store_->downlink().DownlinkCursor(), 1u);
  const auto image = store_->observations().FindImage(1, 0, "left");
  ASSERT_TRUE(image.ok() && image->has_value());
  EXPECT_FALSE((*image)->ok);
  EXPECT_NE((*image)->reason.find("(after 3 downlinks)"), std::string::npos) << (*image)->reason;
  EXPECT_EQ(link_.downlinks, DownlinkIntake::kMaxImageAttempts);
}

TEST_F(DownlinkIntakeTest, AWholeImageThatDoesNotDecodeIsRefusedAtOnce) {
  const std::string junk(300, 'x');
  AddImage(1, "right", junk, junk);
  DownlinkIntake::Pulled pulled;
  ASSERT_TRUE(intake_->Pull(&pulled).ok());
  const auto image = store_->observations().FindImage(1, 0, "right");
  ASSERT_TRUE(image.ok() && image->has_value());
  EXPECT_FALSE((*image)->ok);
  EXPECT_EQ(link_.downlinks, 1);
}

TEST_F(DownlinkIntakeTest, AnOutcomeInAStateVgmV1DoesNotDefineStopsThePull) {
  v1::DownlinkRecord outcome;
  outcome.set_cursor(1);
  outcome.mutable_outcome()->set_sequence(4);
  outcome.mutable_outcome()->set_state(static_cast<v1::PlanState>(9));
  link_.records.push_back(outcome);
  DownlinkIntake::Pulled pulled;
  const Status status = intake_->Pull(&pulled);
  EXPECT_EQ(
      status.message(),
      "downlink record 1: the rover reported plan 4 in state 9, which vgm.v1 does not define");
  EXPECT_EQ(*store_->downlink().DownlinkCursor(), 0u);
}

TEST_F(DownlinkIntakeTest, AReadingWithABadApproachStopsThePullNamingIt) {
  for (const auto& [approach, why] : std::vector<std::pair<std::vector<int>, std::string>>{
           {{1, -1, 2, 1, 1}, "approach 3 is 2, not -1, 0 or 1"},
           {{1, -1}, "2 approach values for 5 joints"}}) {
    SCOPED_TRACE(why);
    link_.records.clear();
    v1::DownlinkRecord reading;
    reading.set_cursor(1);
    reading.mutable_reading()->set_plan_sequence(7);
    reading.mutable_reading()->set_pose_index(2);
    for (int j = 0; j < 5; ++j) reading.mutable_reading()->mutable_q_measured()->add_q_rad(0.1);
    for (int a : approach) reading.mutable_reading()->add_approach(a);
    link_.records.push_back(reading);
    DownlinkIntake::Pulled pulled;
    const Status status = intake_->Pull(&pulled);
    EXPECT_EQ(status.message(), "downlink record 1, the reading of plan 7 pose 2: " + why);
    EXPECT_EQ(*store_->downlink().DownlinkCursor(), 0u);  // nothing stored past it
    EXPECT_FALSE(store_->downlink().LastReading()->has_value());
  }
}

}  // namespace
}  // namespace vgm

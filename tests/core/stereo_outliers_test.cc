#include "vgm/stereo/stereo_outliers.h"

#include <gtest/gtest.h>

#include "science_fixtures.h"

namespace vgm {
namespace {

std::vector<Sample> AllSamples(const Collection& c) {
  std::vector<Sample> samples = c.train;
  samples.insert(samples.end(), c.test.begin(), c.test.end());
  return samples;
}

// Camera-model errors, a camera bar's flex and a viewing-angle bias in detection move every
// pair's disagreement smoothly over the workspace: none stands out, at twice the testbed's sizes.
TEST(StereoOutliers, FindsNoneWhereOnlyTheModelsAreWrong) {
  const NominalSystem nominal = testing::TestbedSystem();
  for (const char* forms : {"default", "scale=2,bar_flex,detection_bias"}) {
    for (const uint64_t seed : {1u, 2u}) {
      const SimulatedTruth truth = SimulatedTruth::Draw(nominal, ErrorSources::Parse("all").value(),
                                                        seed, ErrorForms::Parse(forms).value());
      const Collection c = CollectGrid(truth, testing::TestbedGrid(), seed).value();
      const auto outliers = StereoOutliers(nominal, AllSamples(c));
      ASSERT_TRUE(outliers.ok()) << outliers.status().message();
      EXPECT_TRUE(outliers->empty())
          << forms << " seed " << seed << ": " << outliers->front().second;
    }
  }
}

// One view read 17 px off across the epipolar direction (as a link's lit face beside the plate
// made the detector do under a low sun) is the one pair named, whichever view it is.
TEST(StereoOutliers, NamesTheOnePairWhoseViewWasReadFalsely) {
  const NominalSystem nominal = testing::TestbedSystem();
  const testing::SimulatedData data = testing::Simulate("all", 3);
  for (const bool right : {false, true}) {
    std::vector<Sample> samples = AllSamples(data.collection);
    Eigen::Vector2d& uv = right ? samples[7].uv_right : samples[7].uv_left;
    uv.y() += 17.0;
    const auto outliers = StereoOutliers(nominal, samples);
    ASSERT_TRUE(outliers.ok()) << outliers.status().message();
    ASSERT_EQ(outliers->size(), 1u);
    EXPECT_EQ(outliers->front().first, 7u);
    EXPECT_NE(outliers->front().second.find("the two views disagree"), std::string::npos);
  }
  // Too few pairs to tell which is out: none named.
  const std::vector<Sample> two(data.collection.train.begin(), data.collection.train.begin() + 2);
  EXPECT_TRUE(StereoOutliers(nominal, two).value().empty());
}

TEST(StereoOutliers, FailsOnAPairThatCannotBeTriangulated) {
  const NominalSystem nominal = testing::TestbedSystem();
  std::vector<Sample> samples = AllSamples(testing::Simulate("all", 3).collection);
  samples[2].uv_right = samples[2].uv_left + Eigen::Vector2d(300, 0);  // rays diverge
  const auto outliers = StereoOutliers(nominal, samples);
  ASSERT_FALSE(outliers.ok());
  EXPECT_NE(outliers.status().message().find("sample 3"), std::string::npos)
      << outliers.status().message();
}

}  // namespace
}  // namespace vgm

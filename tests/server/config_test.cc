#include "vgm/server/config.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

namespace vgm {
namespace {

class GroundConfigTest : public ::testing::Test {
 protected:
  nlohmann::json Valid() const {
    return {
        {"nominal", "testbed"},
        {"rover", "127.0.0.1:1"},
        {"users", {{{"name", "pat"}, {"role", "planner"}, {"token_sha256", std::string(64, 'a')}}}},
        {"calibration", {{"grid", "grid.json"}}}};
  }
  StatusOr<GroundConfig> Read(const nlohmann::json& config) {
    const std::string path = ::testing::TempDir() + "/ground_config_" +
                             ::testing::UnitTest::GetInstance()->current_test_info()->name() +
                             ".json";
    std::ofstream(path) << config.dump();
    return ReadGroundConfig(path);
  }
  void ExpectRefused(const nlohmann::json& config, const std::string& field) {
    auto read = Read(config);
    ASSERT_FALSE(read.ok()) << config.dump();
    EXPECT_EQ(read.status().code(), StatusCode::kInvalidInput);
    EXPECT_NE(read.status().message().find(field), std::string::npos) << read.status().message();
  }
};

TEST_F(GroundConfigTest, ReadsAValidConfigurationWithPathsRelativeToIt) {
  auto config = Read(Valid());
  ASSERT_TRUE(config.ok()) << config.status().message();
  EXPECT_EQ(config->users.size(), 1u);
  EXPECT_EQ(config->users[0].role, Role::kPlanner);
  EXPECT_EQ(config->nominal, (std::filesystem::path(::testing::TempDir()) / "testbed").string());
  EXPECT_EQ(config->algorithms,
            (std::vector<std::string>{"flight", "hips", "epec", "dhtune", "joint"}));
}

// The example shipped in deploy/ (its tokens are "change-me-science", ... : replace them).
TEST_F(GroundConfigTest, TheDeployExampleIsValid) {
  auto config = ReadGroundConfig(std::string(VGM_SOURCE_DIR) + "/deploy/ground.json");
  ASSERT_TRUE(config.ok()) << config.status().message();
  EXPECT_EQ(config->users.size(), 3u);
  EXPECT_EQ(config->users[2].role, Role::kViewer);
  EXPECT_EQ(config->downlink.poll_ms, 1000);
  EXPECT_EQ(config->plan_lifetime_s, 177550);
}

TEST_F(GroundConfigTest, RefusesBadFieldsByName) {
  nlohmann::json c = Valid();
  c["detector"]["radius_px"] = -1;
  ExpectRefused(c, "config.detector.radius_px");
  c = Valid();
  c["users"][0]["role"] = "admin";
  ExpectRefused(c, "config.users[0].role");
  c = Valid();
  c["users"][0]["token_sha256"] = "secret";
  ExpectRefused(c, "config.users[0].token_sha256");
  c = Valid();
  c["users"].push_back(c["users"][0]);
  ExpectRefused(c, "config.users[1].name");
  c = Valid();
  c["algorithms"] = {"hips", "magic"};
  ExpectRefused(c, "config.algorithms");
  c = Valid();
  c["stereo_match"] = {{"range_min_m", 2.0}, {"range_max_m", 1.0}};
  ExpectRefused(c, "config.stereo_match.range_max_m");
  c = Valid();
  c["colour"] = "red";
  ExpectRefused(c, "config.colour: unknown field");
  c = Valid();
  c.erase("rover");
  ExpectRefused(c, "config.rover: required");
}

}  // namespace
}  // namespace vgm

#include "vgm/rover/config.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

namespace vgm {
namespace {

class RoverConfigTest : public ::testing::Test {
 protected:
  StatusOr<RoverConfig> Read(const std::string& text) {
    const auto path = std::filesystem::path(::testing::TempDir()) / "rover_config_test.json";
    std::ofstream(path) << text;
    return ReadRoverConfig(path.string());
  }
  static constexpr char kMinimal[] = R"({
    "arm_model": "arm.json", "ground_public_key": "ground.pub",
    "modbus": {"host": "10.0.0.2", "port": 5020},
    "camera": {"kind": "testbed", "address": "127.0.0.1:1"})";
};

TEST_F(RoverConfigTest, ReadsDefaultsAndResolvesPaths) {
  auto config = Read(std::string(kMinimal) + "}");
  ASSERT_TRUE(config.ok()) << config.status().message();
  EXPECT_EQ(config->modbus.port, 5020);
  EXPECT_EQ(config->sol.length_ms, 88'775'000);
  EXPECT_FALSE(config->sol.manual);
  EXPECT_TRUE(std::filesystem::path(config->arm_model).is_absolute());
  EXPECT_FALSE(config->fault_protection.has_ground);
  EXPECT_EQ(config->plans.max_sols_ahead, 10);
  EXPECT_EQ(config->plans.max_poses, 500);
}

TEST_F(RoverConfigTest, RefusesUnknownFieldsWrongTypesAndRanges) {
  auto unknown = Read(std::string(kMinimal) + R"(, "motion": {"pol_ms": 5}})");
  EXPECT_NE(unknown.status().message().find("config.motion.pol_ms: unknown field"),
            std::string::npos)
      << unknown.status().message();
  auto type = Read(std::string(kMinimal) + R"(, "sol": {"manual": "yes"}})");
  EXPECT_NE(type.status().message().find("config.sol.manual: expected true or false"),
            std::string::npos)
      << type.status().message();
  auto range = Read(std::string(kMinimal) + R"(, "motion": {"poll_ms": 0}})");
  EXPECT_NE(range.status().message().find("config.motion.poll_ms: 0 is outside [1, 10000]"),
            std::string::npos)
      << range.status().message();
  auto stall = Read(std::string(kMinimal) + R"(, "motion": {"poll_ms": 500, "stall_ms": 400}})");
  EXPECT_NE(stall.status().message().find("config.motion.stall_ms: 400 must exceed poll_ms (500)"),
            std::string::npos)
      << stall.status().message();
  auto poses = Read(std::string(kMinimal) + R"(, "plans": {"max_poses": 0}})");
  EXPECT_NE(poses.status().message().find("config.plans.max_poses: 0 is outside [1, 100000]"),
            std::string::npos)
      << poses.status().message();
  auto box = Read(std::string(kMinimal) +
                  R"(, "fault_protection": {"keep_out": [{"min": [0,0,0], "max": [1,-1,1]}]}})");
  EXPECT_NE(box.status().message().find("keep_out[0].min: must be below max"), std::string::npos)
      << box.status().message();
  auto key = Read(R"({"arm_model": "a.json", "modbus": {}, "camera": {}})");
  EXPECT_NE(key.status().message().find("ground_public_key: required"), std::string::npos)
      << key.status().message();
}

TEST(RoverConfig, TheDeployedExampleIsValid) {
  auto config = ReadRoverConfig(std::string(VGM_SOURCE_DIR) + "/deploy/rover.json");
  ASSERT_TRUE(config.ok()) << config.status().message();
  EXPECT_TRUE(config->fault_protection.has_ground);
  ASSERT_EQ(config->fault_protection.keep_out.size(), 1u);
  EXPECT_EQ(config->fault_protection.keep_out[0].name, "rover body");
}

}  // namespace
}  // namespace vgm

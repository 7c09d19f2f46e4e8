// The rover side as the ground sees it, for the integration tests and the rover bench: starts
// the real vgm-testbed and vgm-roverd on loopback with ephemeral ports, signs plans with a
// fresh ground key, and talks RoverService / TestbedService. Paths to the binaries and the
// source tree come from the build (VGM_TESTBED_BINARY, VGM_ROVERD_BINARY, VGM_SOURCE_DIR).
#pragma once

#include <grpcpp/grpcpp.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <tuple>

#include "support/process.h"
#include "vgm/io/dataset.h"
#include "vgm/plan/plan_signing.h"
#include "vgm/v1/rover.grpc.pb.h"
#include "vgm/v1/testbed.grpc.pb.h"

namespace vgm::testing {

inline int64_t NowMs() {
  return std::chrono::duration_cast<std::chrono::milliseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

struct TestbedOptions {
  double joint_speed = 2.0;
  int watchdog_ms = 500;
  uint64_t seed = 5;
};

struct Downlinked {
  std::map<uint64_t, std::vector<v1::PlanRecord>> outcomes;  // by plan sequence
  std::vector<v1::JointReading> readings;
  std::map<std::tuple<uint64_t, int, std::string>, std::string> images;  // (plan, pose, camera)
  uint64_t last_cursor = 0;
  uint64_t bytes = 0;  // serialized size of every record received
  std::string error;   // empty when the stream was whole and in order
};

class RoverHarness {
 public:
  explicit RoverHarness(std::filesystem::path dir) : dir_(std::move(dir)) {
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
    nominal_ = *ReadNominalSystem(std::string(VGM_SOURCE_DIR) + "/data/testbed");
    keys_ = GenerateKeyPair();
    VGM_CHECK(WritePublicKey((dir_ / "ground.pub").string(), keys_.public_key).ok());
  }
  ~RoverHarness() {
    roverd_.Kill(SIGKILL);
    testbed_.Kill(SIGTERM);
  }

  const std::filesystem::path& dir() const { return dir_; }
  const NominalSystem& nominal() const { return nominal_; }
  const KeyPair& keys() const { return keys_; }
  ChildProcess& testbed() { return testbed_; }
  ChildProcess& roverd() { return roverd_; }
  v1::TestbedService::Stub& testbed_stub() { return *testbed_stub_; }
  const std::string& rover_address() const { return rover_address_; }
  v1::RoverService::Stub& rover_stub() { return *rover_stub_; }
  // More vgm-testbed arguments for the next StartTestbed (--tls-cert, say).
  void set_testbed_args(std::vector<std::string> args) { testbed_args_ = std::move(args); }
  int modbus_port() const { return modbus_port_; }
  void set_controller(int modbus_port, std::string camera_address) {
    modbus_port_ = modbus_port;
    testbed_address_ = std::move(camera_address);
  }

  // Empty on success, else what went wrong (with the process's log).
  std::string StartTestbed(const TestbedOptions& options = {}) {
    std::vector<std::string> args = {
        VGM_TESTBED_BINARY, std::string(VGM_SOURCE_DIR) + "/data/testbed",
        "--seed",           std::to_string(options.seed),
        "--joint-speed",    std::to_string(options.joint_speed),
        "--watchdog-ms",    std::to_string(options.watchdog_ms)};
    args.insert(args.end(), testbed_args_.begin(), testbed_args_.end());
    if (!testbed_.Start(args, (dir_ / "testbed.log").string())) {
      return "cannot start vgm-testbed";
    }
    const auto line = testbed_.ReadLine(20000);
    if (!line) return "vgm-testbed never became ready:\n" + testbed_.Log();
    const std::string modbus = Field(*line, "modbus");
    set_controller(std::stoi(modbus.substr(modbus.rfind(':') + 1)), Field(*line, "grpc"));
    testbed_stub_ = v1::TestbedService::NewStub(
        grpc::CreateChannel(testbed_address_, grpc::InsecureChannelCredentials()));
    return "";
  }

  // A configuration with a manual sol clock at sol 1, a ground plane and the rover body.
  nlohmann::json Config() const {
    using nlohmann::json;
    return {{"listen", "127.0.0.1:0"},
            {"database", "rover.db"},
            {"arm_model", std::string(VGM_SOURCE_DIR) + "/data/testbed/arm.json"},
            {"ground_public_key", "ground.pub"},
            {"modbus",
             {{"host", "127.0.0.1"},
              {"port", modbus_port_},
              {"response_timeout_ms", 300},
              {"retries", 2},
              {"reconnect_delay_ms", 100}}},
            {"camera", {{"kind", "testbed"}, {"address", testbed_address_}, {"timeout_ms", 20000}}},
            {"sol", {{"manual", true}, {"first_sol", 1}, {"length_s", 88775}}},
            {"fault_protection",
             {{"max_joint_step_rad", 2.5},
              {"link_radius_m", 0.02},
              {"ground_z", 0.35},
              {"keep_out", json::array({{{"name", "rover body"},
                                         {"min", {-0.6, -0.5, -0.6}},
                                         {"max", {0.45, 0.5, 0.1}}}})}}},
            {"motion", {{"poll_ms", 10}, {"settle_ms", 20}, {"idle_poll_ms", 200}}}};
  }

  void WriteConfig(const nlohmann::json& config) {
    std::ofstream(dir_ / "rover.json") << config.dump(2);
  }

  std::string StartRoverd(const nlohmann::json& config) {
    WriteConfig(config);
    if (!roverd_.Start({VGM_ROVERD_BINARY, (dir_ / "rover.json").string()},
                       (dir_ / "roverd.log").string())) {
      return "cannot start vgm-roverd";
    }
    const auto line = roverd_.ReadLine(20000);
    if (!line) return "vgm-roverd never became ready:\n" + roverd_.Log();
    rover_address_ = Field(*line, "grpc");
    rover_stub_ = v1::RoverService::NewStub(
        grpc::CreateChannel(rover_address_, grpc::InsecureChannelCredentials()));
    return "";
  }

  v1::TestbedTruth Truth() {
    grpc::ClientContext context;
    context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(10));
    v1::TestbedTruth truth;
    const grpc::Status status = testbed_stub_->GetTruth(&context, v1::TruthRequest(), &truth);
    VGM_CHECK(status.ok());
    return truth;
  }

  // Empty on failure (the daemon is gone): callers see no plans.
  v1::RoverStatus GetStatus(std::string* error = nullptr) {
    grpc::ClientContext context;
    context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(10));
    v1::RoverStatus status;
    const grpc::Status result = rover_stub_->GetStatus(&context, v1::StatusRequest(), &status);
    if (error != nullptr) *error = result.ok() ? "" : result.error_message();
    return status;
  }

  grpc::Status AdvanceSol(int64_t sols = 1) {
    grpc::ClientContext context;
    v1::AdvanceSolRequest request;
    request.set_sols(sols);
    v1::RoverStatus status;
    return rover_stub_->AdvanceSol(&context, request, &status);
  }

  static v1::PlanBody Body(uint64_t sequence, int64_t sol) {
    v1::PlanBody body;
    body.set_sequence(sequence);
    body.set_sol(sol);
    body.set_expires_unix_ms(NowMs() + 3600 * 1000);
    body.set_plan_id("test-" + std::to_string(sequence));
    body.set_approved_by("test planner");
    body.set_rover_id("vgm-rover");  // the default identity of both daemons
    return body;
  }
  static v1::PlanBody WithMove(v1::PlanBody body, const Eigen::VectorXd& q, bool capture) {
    for (int i = 0; i < q.size(); ++i) body.mutable_move()->mutable_target()->add_q_rad(q[i]);
    body.mutable_move()->set_capture(capture);
    return body;
  }
  static v1::PlanBody WithSweep(v1::PlanBody body, const std::vector<Eigen::VectorXd>& poses) {
    for (const Eigen::VectorXd& q : poses) {
      v1::JointVector* pose = body.mutable_sweep()->add_poses();
      for (int i = 0; i < q.size(); ++i) pose->add_q_rad(q[i]);
    }
    return body;
  }

  v1::UplinkReply UplinkReply(const v1::SignedPlan& plan) {
    grpc::ClientContext context;
    context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(10));
    v1::UplinkReply reply;
    const grpc::Status status = rover_stub_->UplinkPlan(&context, plan, &reply);
    if (!status.ok()) reply.mutable_plan()->set_reason("rpc failed: " + status.error_message());
    return reply;
  }
  v1::PlanRecord Uplink(const v1::SignedPlan& plan) { return UplinkReply(plan).plan(); }
  v1::PlanRecord Uplink(const v1::PlanBody& body) {
    return Uplink(SignPlan(body, keys_.secret_key));
  }

  // Polls the daemon until the plan is in a final state or timeout_ms passes; the latest
  // record either way.
  v1::PlanRecord WaitFinal(uint64_t sequence, int timeout_ms) {
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
    v1::PlanRecord last;
    do {
      const v1::RoverStatus status = GetStatus();
      for (const v1::PlanRecord& plan : status.plans()) {
        if (plan.sequence() != sequence) continue;
        last = plan;
        if (plan.state() == v1::PLAN_STATE_EXECUTED || plan.state() == v1::PLAN_STATE_REJECTED ||
            plan.state() == v1::PLAN_STATE_ABORTED) {
          return plan;
        }
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    } while (std::chrono::steady_clock::now() < deadline);
    return last;
  }

  Downlinked Downlink(uint64_t after_cursor = 0, uint32_t chunk_bytes = 16 * 1024) {
    grpc::ClientContext context;
    context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(60));
    v1::DownlinkRequest request;
    request.set_after_cursor(after_cursor);
    request.set_chunk_bytes(chunk_bytes);
    auto reader = rover_stub_->Downlink(&context, request);
    Downlinked out;
    out.last_cursor = after_cursor;
    v1::DownlinkRecord record;
    std::map<uint64_t, std::string> partial;
    while (reader->Read(&record)) {
      out.bytes += record.ByteSizeLong();
      const bool same = record.has_image() && partial.count(record.cursor());
      if (!same && record.cursor() <= out.last_cursor && out.error.empty()) {
        out.error = "cursor " + std::to_string(record.cursor()) + " after " +
                    std::to_string(out.last_cursor);
      }
      if (record.has_outcome())
        out.outcomes[record.outcome().sequence()].push_back(record.outcome());
      if (record.has_reading()) out.readings.push_back(record.reading());
      if (record.has_image()) {
        const v1::ImageChunk& chunk = record.image();
        std::string& data = partial[record.cursor()];
        if (chunk.offset() != data.size() && out.error.empty())
          out.error = "image chunk out of order";
        data += chunk.data();
        if (data.size() == chunk.total_bytes()) {
          out.images[{chunk.plan_sequence(), chunk.pose_index(), chunk.camera()}] = data;
        }
      }
      out.last_cursor = record.cursor();
    }
    const grpc::Status status = reader->Finish();
    if (!status.ok()) out.error = "downlink: " + status.error_message();
    return out;
  }

 private:
  std::filesystem::path dir_;
  NominalSystem nominal_;
  KeyPair keys_;
  ChildProcess testbed_, roverd_;
  int modbus_port_ = 0;
  std::string testbed_address_;
  std::vector<std::string> testbed_args_;
  std::unique_ptr<v1::TestbedService::Stub> testbed_stub_;
  std::unique_ptr<v1::RoverService::Stub> rover_stub_;
  std::string rover_address_;
};

}  // namespace vgm::testing

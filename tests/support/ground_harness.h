// The ground server as its clients see it, for the integration tests and the ground bench:
// writes a configuration with one user per role, starts the real vgm-groundd on loopback with an
// ephemeral port against a rover address, and calls GroundService with a chosen user's token.
// VGM_GROUNDD_BINARY and VGM_SOURCE_DIR come from the build.
#pragma once

#include <grpcpp/grpcpp.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "support/process.h"
#include "vgm/camera/projection.h"
#include "vgm/plan/plan_signing.h"
#include "vgm/v1/ground.grpc.pb.h"

namespace vgm::testing {

// Users and their tokens: the configuration holds only the tokens' hashes.
inline const std::map<std::string, std::pair<std::string, std::string>>& GroundUsers() {
  static const std::map<std::string, std::pair<std::string, std::string>> users = {
      {"sam", {"science", "token-sam-science"}},
      {"pat", {"planner", "token-pat-planner"}},
      {"quinn", {"planner", "token-quinn-planner"}},
      {"val", {"viewer", "token-val-viewer"}},
  };
  return users;
}

class GroundHarness {
 public:
  // dir must exist; the rover's key pair signs (the rover trusts its public half).
  GroundHarness(std::filesystem::path dir, const KeyPair& keys) : dir_(std::move(dir)) {
    VGM_CHECK(WriteSecretKey((dir_ / "ground.key").string(), keys.secret_key).ok());
    VGM_CHECK(WritePublicKey((dir_ / "ground.pub").string(), keys.public_key).ok());
  }
  ~GroundHarness() { groundd_.Kill(SIGKILL); }

  // Writes a grid of every combination of xs, ys, zs for the calibration sweep.
  void WriteGrid(const std::vector<double>& xs, const std::vector<double>& ys,
                 const std::vector<double>& zs) {
    std::ofstream(dir_ / "grid.json") << nlohmann::json{{"x", xs}, {"y", ys}, {"z", zs}}.dump();
  }

  nlohmann::json Config(const std::string& rover_address) const {
    nlohmann::json users = nlohmann::json::array();
    for (const auto& [name, role_token] : GroundUsers()) {
      users.push_back({{"name", name},
                       {"role", role_token.first},
                       {"token_sha256", Sha256Hex(role_token.second)}});
    }
    return {{"listen", "127.0.0.1:0"},
            {"database", "ground.db"},
            {"nominal", std::string(VGM_SOURCE_DIR) + "/data/testbed"},
            {"rover", rover_address},
            {"secret_key", "ground.key"},
            {"public_key", "ground.pub"},
            {"users", users},
            {"calibration", {{"grid", "grid.json"}}},
            {"downlink", {{"poll_ms", 200}}}};
  }

  // Empty on success, else what went wrong (with the log).
  std::string Start(const nlohmann::json& config) {
    std::ofstream(dir_ / "ground.json") << config.dump(2);
    if (!groundd_.Start({VGM_GROUNDD_BINARY, (dir_ / "ground.json").string()},
                        (dir_ / "groundd.log").string())) {
      return "cannot start vgm-groundd";
    }
    const auto line = groundd_.ReadLine(60000);
    if (!line) return "vgm-groundd never became ready:\n" + groundd_.Log();
    address_ = Field(*line, "grpc");
    stub_ = v1::GroundService::NewStub(
        grpc::CreateChannel(address_, grpc::InsecureChannelCredentials()));
    return "";
  }

  ChildProcess& process() { return groundd_; }
  const std::string& address() const { return address_; }
  const std::filesystem::path& dir() const { return dir_; }

  // A context carrying `user`'s token (any string: an unknown token).
  static std::unique_ptr<grpc::ClientContext> As(const std::string& user, int timeout_ms = 60000) {
    auto context = std::make_unique<grpc::ClientContext>();
    context->set_deadline(std::chrono::system_clock::now() + std::chrono::milliseconds(timeout_ms));
    const auto it = GroundUsers().find(user);
    context->AddMetadata("authorization",
                         "Bearer " + (it != GroundUsers().end() ? it->second.second : user));
    return context;
  }
  v1::GroundService::Stub& stub() { return *stub_; }

  // A designation of p_Rover by the pixels where these cameras see it.
  static v1::DesignateRequest PixelsOf(const std::string& name, const CameraModel& left,
                                       const CameraModel& right, const Eigen::Vector3d& p_Rover) {
    const Eigen::Vector2d l = ProjectToPixel(left, p_Rover).value();
    const Eigen::Vector2d r = ProjectToPixel(right, p_Rover).value();
    v1::DesignateRequest request;
    request.set_name(name);
    request.mutable_left()->set_u(l.x());
    request.mutable_left()->set_v(l.y());
    request.mutable_right()->set_u(r.x());
    request.mutable_right()->set_v(r.y());
    return request;
  }

  // Proposals for a target, asked for by the science user.
  v1::ProposalList Propose(int64_t target_id, grpc::Status* status = nullptr) {
    v1::ProposeRequest request;
    request.set_target_id(target_id);
    v1::ProposalList reply;
    const grpc::Status result = stub_->Propose(As("sam").get(), request, &reply);
    if (status != nullptr) *status = result;
    return reply;
  }

  grpc::Status Approve(const std::string& user, int64_t proposal, int64_t sol,
                       v1::DecideReply* reply = nullptr) {
    v1::DecideRequest request;
    request.set_proposal_id(proposal);
    request.set_approve(true);
    request.set_sol(sol);
    request.set_reason("test: " + user + " approves");
    v1::DecideReply ignored;
    return stub_->Decide(As(user).get(), request, reply != nullptr ? reply : &ignored);
  }

  v1::GroundStatus Sync(grpc::Status* status = nullptr) {
    v1::GroundStatus reply;
    const grpc::Status result = stub_->Sync(As("val").get(), v1::SyncRequest(), &reply);
    if (status != nullptr) *status = result;
    return reply;
  }

 private:
  std::filesystem::path dir_;
  ChildProcess groundd_;
  std::string address_;
  std::unique_ptr<v1::GroundService::Stub> stub_;
};

}  // namespace vgm::testing

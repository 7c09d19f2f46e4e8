// The whole stack over mutual TLS, as docs/security.md deploys it: certificates from
// deploy/make-certs.sh, vgm-testbed, vgm-roverd and vgm-groundd each serving TLS and requiring a
// client certificate, the ground reaching the rover and the rover its cameras as TLS clients, a
// planner authenticated by the certificate alone. And what a client without the right
// credential meets.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <chrono>
#include <cstdlib>
#include <thread>

#include "grpc/health/v1/health.grpc.pb.h"
#include "support/ground_harness.h"
#include "support/rover_harness.h"
#include "vgm/rpc/tls.h"

namespace vgm {
namespace {

using testing::GroundHarness;
using testing::RoverHarness;

class GroundOverTls : public ::testing::Test {
 protected:
  void SetUp() override {
    rover_ = std::make_unique<RoverHarness>(std::filesystem::path(::testing::TempDir()) /
                                            ("vgm_ground_tls_" + std::to_string(::getpid())));
    certs_ = (rover_->dir() / "certs").string();
    const std::string make = "bash " + std::string(VGM_SOURCE_DIR) + "/deploy/make-certs.sh " +
                             certs_ + " --clients 'groundd roverd pat quinn stranger' >/dev/null";
    ASSERT_EQ(std::system(make.c_str()), 0) << make;
    rover_->set_testbed_args({"--tls-cert", Cert("testbed-server"), "--tls-key",
                              Key("testbed-server"), "--tls-ca", Cert("ca")});
    ASSERT_EQ(rover_->StartTestbed({.joint_speed = 4.0, .watchdog_ms = 500, .seed = 5}), "");
    nlohmann::json rover = rover_->Config();
    rover["tls"] = Tls("roverd-server");
    rover["tls"]["allowed_clients"] = {"groundd"};  // the CA signs more than the rover's caller
    rover["camera"]["tls"] = Tls("roverd");
    ASSERT_EQ(rover_->StartRoverd(rover), "");
    ground_ = std::make_unique<GroundHarness>(rover_->dir(), rover_->keys());
    ground_->WriteGrid({0.87}, {-0.10}, {-0.05, 0.07});
    nlohmann::json ground = ground_->Config(rover_->rover_address());
    ground["tls"] = Tls("groundd-server");
    ground["tls"]["revoked_sha256"] = {Fingerprint(Cert("quinn"))};  // quinn's laptop was lost
    ground["rover_tls"] = Tls("groundd");
    for (auto& user : ground["users"]) {
      if (user["name"] == "pat") user["certificate"] = "pat";
      if (user["name"] == "quinn") user["certificate"] = "quinn";
    }
    ASSERT_EQ(ground_->Start(ground), "");
  }
  void TearDown() override {
    if (ground_) {
      ground_->process().Signal(SIGTERM);
      EXPECT_EQ(ground_->process().Wait(10000), 0) << ground_->process().Log();
    }
  }

  // openssl's own SHA-256 fingerprint of a certificate (AB:CD:...), an independent reference.
  static std::string Fingerprint(const std::string& pem) {
    const std::string command = "openssl x509 -noout -fingerprint -sha256 -in " + pem;
    FILE* pipe = popen(command.c_str(), "r");
    char line[256] = {};
    const bool read = pipe != nullptr && std::fgets(line, sizeof(line), pipe) != nullptr;
    if (pipe != nullptr) pclose(pipe);
    const std::string text = read ? line : "";
    const size_t equals = text.find('=');
    return equals == std::string::npos ? "" : text.substr(equals + 1, 95);
  }
  std::string Cert(const std::string& name) const { return certs_ + "/" + name + ".pem"; }
  std::string Key(const std::string& name) const { return certs_ + "/" + name + ".key"; }
  nlohmann::json Tls(const std::string& name) const {
    return {{"cert", Cert(name)}, {"key", Key(name)}, {"ca", Cert("ca")}};
  }
  // A GroundService stub presenting `client`'s certificate ("" for none; "plaintext": no TLS).
  std::unique_ptr<v1::GroundService::Stub> Ground(const std::string& client) const {
    return v1::GroundService::NewStub(grpc::CreateChannel(ground_->address(), Credentials(client)));
  }
  std::shared_ptr<grpc::ChannelCredentials> Credentials(const std::string& client) const {
    if (client == "plaintext") return grpc::InsecureChannelCredentials();
    TlsOptions tls;
    tls.ca = Cert("ca");
    if (!client.empty()) {
      tls.cert = Cert(client);
      tls.key = Key(client);
    }
    return MakeChannelCredentials(tls, ground_->address(), "test").value();
  }
  static std::unique_ptr<grpc::ClientContext> Context(int timeout_ms = 10000) {
    auto context = std::make_unique<grpc::ClientContext>();
    context->set_deadline(std::chrono::system_clock::now() + std::chrono::milliseconds(timeout_ms));
    return context;
  }

  std::string certs_;
  std::unique_ptr<RoverHarness> rover_;
  std::unique_ptr<GroundHarness> ground_;
};

TEST_F(GroundOverTls, APlannerByCertificateRunsACalibrationThroughEveryTlsLink) {
  auto pat = Ground("pat");
  // The ground reaches the rover over mutual TLS.
  v1::GroundStatus status;
  for (int i = 0; i < 50 && !status.rover_reachable(); ++i) {
    ASSERT_TRUE(pat->Sync(Context().get(), {}, &status).ok());
    if (!status.rover_reachable()) std::this_thread::sleep_for(std::chrono::milliseconds(200));
  }
  ASSERT_TRUE(status.rover_reachable()) << status.last_error();
  // grpc.health.v1 over the same link: ground.db takes writes.
  grpc::health::v1::HealthCheckResponse health;
  ASSERT_TRUE(
      grpc::health::v1::Health::NewStub(grpc::CreateChannel(ground_->address(), Credentials("pat")))
          ->Check(Context().get(), {}, &health)
          .ok());
  EXPECT_EQ(health.status(), grpc::health::v1::HealthCheckResponse::SERVING);
  EXPECT_EQ(status.user(), "pat");  // named by the certificate: no token was sent
  EXPECT_EQ(status.role(), "planner");

  v1::CalibrationRequest request;
  request.set_sol(1);
  request.set_reason("over TLS");
  v1::DecideReply reply;
  const grpc::Status approved = pat->PlanCalibration(Context().get(), request, &reply);
  ASSERT_TRUE(approved.ok()) << approved.error_message();
  // The rover ran it, imaging through the testbed's TLS camera link; the ground downlinked and
  // detected both poses.
  for (int i = 0; i < 150 && status.samples() < 2; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    ASSERT_TRUE(pat->Sync(Context().get(), {}, &status).ok());
  }
  EXPECT_EQ(status.samples(), 2) << status.last_error();
  EXPECT_EQ(status.images(), 4);
}

TEST_F(GroundOverTls, RefusesPlaintextNoCertificateAndAnUnknownOne) {
  v1::GroundStatus status;
  // Plaintext to a TLS port, and TLS without a client certificate: no connection at all.
  for (const char* client : {"plaintext", ""}) {
    const grpc::Status refused = Ground(client)->GetStatus(Context(3000).get(), {}, &status);
    EXPECT_EQ(refused.error_code(), grpc::StatusCode::UNAVAILABLE) << client;
  }
  // A certificate from the deployment's CA that names no user: authenticated link, no user.
  const grpc::Status stranger = Ground("stranger")->GetStatus(Context().get(), {}, &status);
  EXPECT_EQ(stranger.error_code(), grpc::StatusCode::UNAUTHENTICATED);
  EXPECT_NE(stranger.error_message().find("certificate 'stranger' names no user"),
            std::string::npos)
      << stranger.error_message();
  // The rover answers no one without a certificate: not even AdvanceSol or the downlink.
  auto rover = v1::RoverService::NewStub(
      grpc::CreateChannel(rover_->rover_address(), grpc::InsecureChannelCredentials()));
  v1::AdvanceSolRequest advance;
  advance.set_sols(1);
  v1::RoverStatus rover_status;
  EXPECT_EQ(rover->AdvanceSol(Context(3000).get(), advance, &rover_status).error_code(),
            grpc::StatusCode::UNAVAILABLE);
}

// The rover is pinned to the ground's certificate: another certificate of the same CA is
// refused before any handler runs. A user's revoked certificate is refused though it names a
// user and its CA signed it; other users are unaffected.
TEST_F(GroundOverTls, APinnedRoverRefusesAnotherCertificateOfItsCaAndARevokedOneIsRefused) {
  TlsOptions stranger;
  stranger.ca = Cert("ca");
  stranger.cert = Cert("stranger");
  stranger.key = Key("stranger");
  auto rover = v1::RoverService::NewStub(grpc::CreateChannel(
      rover_->rover_address(),
      MakeChannelCredentials(stranger, rover_->rover_address(), "test").value()));
  v1::RoverStatus rover_status;
  const grpc::Status pinned = rover->GetStatus(Context().get(), {}, &rover_status);
  EXPECT_EQ(pinned.error_code(), grpc::StatusCode::UNAUTHENTICATED) << pinned.error_message();
  EXPECT_NE(pinned.error_message().find("'stranger' is not among this server's allowed_clients"),
            std::string::npos)
      << pinned.error_message();
  v1::GroundStatus status;
  const grpc::Status revoked = Ground("quinn")->GetStatus(Context().get(), {}, &status);
  EXPECT_EQ(revoked.error_code(), grpc::StatusCode::UNAUTHENTICATED) << revoked.error_message();
  EXPECT_NE(revoked.error_message().find("the certificate of 'quinn'"), std::string::npos)
      << revoked.error_message();
  EXPECT_NE(revoked.error_message().find("is revoked"), std::string::npos)
      << revoked.error_message();
  ASSERT_TRUE(Ground("pat")->GetStatus(Context().get(), {}, &status).ok());
  EXPECT_EQ(status.user(), "pat");
  EXPECT_TRUE(status.rover_reachable()) << status.last_error();  // the pinned ground gets in
}

TEST(GroundConfiguration, RefusesPlaintextOffLoopback) {
  const auto dir = std::filesystem::path(::testing::TempDir()) / "vgm_plaintext_off_loopback";
  std::filesystem::create_directories(dir);
  GroundHarness ground(dir, GenerateKeyPair());
  ground.WriteGrid({0.87}, {-0.10}, {0.07});
  nlohmann::json config = ground.Config("127.0.0.1:1");
  config["listen"] = "0.0.0.0:0";
  EXPECT_NE(ground.Start(config), "");
  const int status = ground.process().Wait(10000).value_or(-1);
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 2) << status;  // a configuration error
  EXPECT_NE(ground.process().Log().find("tls: listening on 0.0.0.0:0 needs TLS"), std::string::npos)
      << ground.process().Log();
}

}  // namespace
}  // namespace vgm

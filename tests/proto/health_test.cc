// grpc.health.v1 as a daemon serves it: the real server of vgm/rpc/serve.h on loopback, its
// status set by a HealthReporter whose probe the test makes fail and recover.
#include "vgm/rpc/health.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <thread>

#include "grpc/health/v1/health.grpc.pb.h"
#include "vgm/rpc/serve.h"
#include "vgm/rpc/tls.h"
#include "vgm/v1/testbed.grpc.pb.h"

namespace vgm {
namespace {

using grpc::health::v1::HealthCheckResponse;

HealthCheckResponse::ServingStatus Check(grpc::health::v1::Health::Stub& stub,
                                         const std::string& service = "") {
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(5));
  grpc::health::v1::HealthCheckRequest request;
  request.set_service(service);
  HealthCheckResponse reply;
  const grpc::Status status = stub.Check(&context, request, &reply);
  EXPECT_TRUE(status.ok()) << status.error_message();
  return reply.status();
}

// Polls until the server says `want` (the reporter probes every period), or 5 s.
bool Becomes(grpc::health::v1::Health::Stub& stub, HealthCheckResponse::ServingStatus want) {
  for (int i = 0; i < 100; ++i) {
    if (Check(stub) == want) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  return false;
}

TEST(HealthReporter, SaysNotServingWhileTheDatabaseRefusesWritesAndServingAgainAfter) {
  v1::TestbedService::Service any_service;  // the daemon's own service: unused here
  auto serving =
      Serve("127.0.0.1:0", &any_service, MakeServerCredentials({}, "127.0.0.1:0", "tls").value());
  ASSERT_TRUE(serving.ok()) << serving.status().message();
  std::atomic<bool> writable{true};
  HealthReporter reporter(
      serving->server->GetHealthCheckService(),
      [&] { return writable ? Status::Ok() : Internal("database or disk is full"); }, 50,
      "health_test");
  auto stub = grpc::health::v1::Health::NewStub(
      grpc::CreateChannel(serving->address, grpc::InsecureChannelCredentials()));
  EXPECT_EQ(Check(*stub), HealthCheckResponse::SERVING);  // probed before the constructor returned
  EXPECT_TRUE(reporter.serving());
  writable = false;
  EXPECT_TRUE(Becomes(*stub, HealthCheckResponse::NOT_SERVING));
  EXPECT_FALSE(reporter.serving());
  writable = true;
  EXPECT_TRUE(Becomes(*stub, HealthCheckResponse::SERVING));
  serving->server->Shutdown();
}

}  // namespace
}  // namespace vgm

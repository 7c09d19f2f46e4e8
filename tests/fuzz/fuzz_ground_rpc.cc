// The ground server's request handlers as a client meets them: the real vgm-groundd on loopback
// (one per fuzzing process, its database kept across inputs, as a server's is), the input's first
// byte picks an RPC and the caller (science, planner or viewer), and the rest is parsed as that
// RPC's request, as gRPC parses the bytes on the wire (bytes that are no such message never reach
// a handler). The server must answer every call with a status; after each call it must still be
// running (a crash or a sanitizer report in it stops the fuzzer here).
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <string>

#include "fuzz_input.h"
#include "support/ground_harness.h"

namespace {

using vgm::testing::GroundHarness;
using Stub = vgm::v1::GroundService::Stub;

struct Server {
  std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("vgm_fuzz_ground_" + std::to_string(getpid()));
  std::unique_ptr<GroundHarness> ground;
  Server() {
    std::filesystem::remove_all(dir);
    std::filesystem::create_directories(dir);
    ground = std::make_unique<GroundHarness>(dir, vgm::GenerateKeyPair());
    ground->WriteGrid({0.75, 0.87}, {-0.22, -0.10}, {0.07});
    nlohmann::json config = ground->Config("127.0.0.1:1");  // no rover: its calls fail fast
    config["rpc_timeout_ms"] = 200;
    config["calls_per_minute_per_user"] = 1000000;
    const std::string error = ground->Start(config);
    if (!error.empty()) {
      std::fprintf(stderr, "fuzz_ground_rpc: %s\n", error.c_str());
      std::abort();
    }
  }
  ~Server() {
    ground.reset();
    std::filesystem::remove_all(dir);
  }
};

// Triage: each call's answer (VGM_FUZZ_VERBOSE=1 with the replay).
void Report(const grpc::Status& status) {
  static const bool verbose = std::getenv("VGM_FUZZ_VERBOSE") != nullptr;
  if (verbose) std::fprintf(stderr, "%d %s\n", status.error_code(), status.error_message().c_str());
}

template <typename Request, typename Reply>
void Unary(grpc::Status (Stub::*method)(grpc::ClientContext*, const Request&, Reply*), Stub& stub,
           const std::string& bytes, const std::string& user) {
  Request request;
  if (!request.ParseFromString(bytes)) return;
  Reply reply;
  Report((stub.*method)(GroundHarness::As(user, 5000).get(), request, &reply));
}

void Fetch(Stub& stub, const std::string& bytes, const std::string& user) {
  vgm::v1::FetchImageRequest request;
  if (!request.ParseFromString(bytes)) return;
  auto context = GroundHarness::As(user, 5000);
  auto reader = stub.FetchImage(context.get(), request);
  vgm::v1::StoredImageChunk chunk;
  while (reader->Read(&chunk)) {
  }
  Report(reader->Finish());
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static Server server;
  if (size == 0) return 0;
  static const char* const kUsers[] = {"sam", "pat", "val"};
  const std::string user = kUsers[(data[0] >> 5) % 3];
  const std::string bytes = vgm::fuzz::Text(data + 1, size - 1);
  Stub& stub = server.ground->stub();
  switch (data[0] & 31) {
    case 0:
      Unary(&Stub::Designate, stub, bytes, user);
      break;
    case 1:
      Unary(&Stub::ListTargets, stub, bytes, user);
      break;
    case 2:
      Unary(&Stub::Propose, stub, bytes, user);
      break;
    case 3:
      Unary(&Stub::ListProposals, stub, bytes, user);
      break;
    case 4:
      Unary(&Stub::Decide, stub, bytes, user);
      break;
    case 5:
      Unary(&Stub::PlanCalibration, stub, bytes, user);
      break;
    case 6:
      Unary(&Stub::Withdraw, stub, bytes, user);
      break;
    case 7:
      Unary(&Stub::GetTimeline, stub, bytes, user);
      break;
    case 8:
      Unary(&Stub::GetTargetHistory, stub, bytes, user);
      break;
    case 9:
      Unary(&Stub::Sync, stub, bytes, user);
      break;
    case 10:
      Unary(&Stub::GetStatus, stub, bytes, user);
      break;
    case 11:
      Unary(&Stub::GetAudit, stub, bytes, user);
      break;
    case 12:
      Unary(&Stub::ListImages, stub, bytes, user);
      break;
    case 13:
      Fetch(stub, bytes, user);
      break;
    case 14:
      Unary(&Stub::MatchStereo, stub, bytes, user);
      break;
    case 15:
      Unary(&Stub::GetModelResiduals, stub, bytes, user);
      break;
    default:
      return 0;
  }
  if (server.ground->process().Wait(0)) {
    std::fprintf(stderr, "fuzz_ground_rpc: vgm-groundd died on this input; its log:\n%s\n",
                 server.ground->process().Log().c_str());
    std::abort();
  }
  return 0;
}

// The rover daemon's request handlers as a client on its port meets them: the real vgm-roverd
// and vgm-testbed on loopback (one pair per fuzzing process, the rover's database kept across
// inputs, as a daemon's is). The input's first byte picks an RPC (low three bits) and, for a plan
// body, whether the harness signs it with the ground's key (the path past the signature), keeps
// its own sequence or takes the next one, and keeps its expiry or expires in an hour; the rest is
// parsed as that RPC's request, as gRPC parses the bytes on the wire. The daemon must answer
// every call with a status and still be running after it (a crash or a sanitizer report in it
// stops the fuzzer here).
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <string>
#include <type_traits>

#include "fuzz_input.h"
#include "support/rover_harness.h"

namespace {

using vgm::testing::RoverHarness;
using Stub = vgm::v1::RoverService::Stub;

struct Rover {
  std::unique_ptr<RoverHarness> harness;
  uint64_t next_sequence = 1;
  Rover() {
    harness = std::make_unique<RoverHarness>(std::filesystem::temp_directory_path() /
                                             ("vgm_fuzz_rover_" + std::to_string(getpid())));
    std::string error = harness->StartTestbed({.joint_speed = 2.0, .watchdog_ms = 500});
    if (error.empty()) error = harness->StartRoverd(harness->Config());
    if (!error.empty()) {
      std::fprintf(stderr, "fuzz_rover_rpc: %s\n", error.c_str());
      std::abort();
    }
  }
  ~Rover() {
    const std::filesystem::path dir = harness->dir();
    harness.reset();
    std::filesystem::remove_all(dir);
  }
};

std::unique_ptr<grpc::ClientContext> Deadline() {
  auto context = std::make_unique<grpc::ClientContext>();
  context->set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(5));
  return context;
}

// Triage: each call's answer (VGM_FUZZ_VERBOSE=1 with the replay).
void Report(const grpc::Status& status) {
  static const bool verbose = std::getenv("VGM_FUZZ_VERBOSE") != nullptr;
  if (verbose) std::fprintf(stderr, "%d %s\n", status.error_code(), status.error_message().c_str());
}

template <typename Reply>
void Report(const grpc::Status& status, const Reply& reply) {
  Report(status);
  static const bool verbose = std::getenv("VGM_FUZZ_VERBOSE") != nullptr;
  if constexpr (std::is_same_v<Reply, vgm::v1::UplinkReply>) {
    if (verbose && status.ok()) {
      std::fprintf(stderr, "  plan %llu: state %d, %s\n",
                   static_cast<unsigned long long>(reply.plan().sequence()), reply.plan().state(),
                   reply.plan().reason().c_str());
    }
  }
}

template <typename Request, typename Reply>
void Unary(grpc::Status (Stub::*method)(grpc::ClientContext*, const Request&, Reply*), Stub& stub,
           const Request& request) {
  Reply reply;
  const grpc::Status status = (stub.*method)(Deadline().get(), request, &reply);
  Report(status, reply);
}

template <typename Request, typename Reply>
void Unary(grpc::Status (Stub::*method)(grpc::ClientContext*, const Request&, Reply*), Stub& stub,
           const std::string& bytes) {
  Request request;
  if (request.ParseFromString(bytes)) Unary(method, stub, request);
}

void Downlink(Stub& stub, const std::string& bytes) {
  vgm::v1::DownlinkRequest request;
  if (!request.ParseFromString(bytes)) return;
  auto context = Deadline();
  auto reader = stub.Downlink(context.get(), request);
  vgm::v1::DownlinkRecord record;
  while (reader->Read(&record)) {
  }
  Report(reader->Finish());
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static Rover rover;
  if (size == 0) return 0;
  const std::string bytes = vgm::fuzz::Text(data + 1, size - 1);
  Stub& stub = rover.harness->rover_stub();
  switch (data[0] & 7) {
    case 0:
      Unary(&Stub::UplinkPlan, stub, bytes);
      break;
    case 1: {  // a body the ground signed: every check after the signature
      vgm::v1::PlanBody body;
      if (!body.ParseFromString(bytes)) return 0;
      // A sequence of its own above the next one moves the counter past it, so that the inputs
      // after it are not all out of order.
      if ((data[0] & 0x10) == 0) {
        body.set_sequence(rover.next_sequence++);
      } else if (body.sequence() >= rover.next_sequence && body.sequence() < UINT64_MAX) {
        rover.next_sequence = body.sequence() + 1;
      }
      if ((data[0] & 0x20) == 0) body.set_expires_unix_ms(vgm::testing::NowMs() + 3600 * 1000);
      Unary(&Stub::UplinkPlan, stub, vgm::SignPlan(body, rover.harness->keys().secret_key));
      break;
    }
    case 2:
      Unary(&Stub::GetStatus, stub, bytes);
      break;
    case 3:
      Downlink(stub, bytes);
      break;
    case 4:
      Unary(&Stub::AdvanceSol, stub, bytes);
      break;
    default:
      return 0;
  }
  if (rover.harness->roverd().Wait(0)) {
    std::fprintf(stderr, "fuzz_rover_rpc: vgm-roverd died on this input; its log:\n%s\n",
                 rover.harness->roverd().Log().c_str());
    std::abort();
  }
  return 0;
}

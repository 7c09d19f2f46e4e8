#include "vgm/server/rover_link.h"

#include <grpcpp/grpcpp.h>

#include "vgm/common/clock.h"
#include "vgm/v1/rover.grpc.pb.h"

namespace vgm {
namespace {

// gRPC backs off reconnecting exponentially up to 120 s: after a few drops of a link that comes
// and goes (a relay pass, a flaky radio), the ground would sit out of contact long after the
// link is back. Reconnect attempts are cheap; contact is what the sol plan waits for.
grpc::ChannelArguments RoverChannelArguments() {
  grpc::ChannelArguments args;
  args.SetInt(GRPC_ARG_INITIAL_RECONNECT_BACKOFF_MS, 250);
  args.SetInt(GRPC_ARG_MIN_RECONNECT_BACKOFF_MS, 250);
  args.SetInt(GRPC_ARG_MAX_RECONNECT_BACKOFF_MS, 2000);
  return args;
}

class GrpcRoverLink final : public RoverLink {
 public:
  GrpcRoverLink(std::string address, std::shared_ptr<grpc::ChannelCredentials> credentials,
                int rpc_timeout_ms, int downlink_timeout_ms)
      : address_(std::move(address)),
        rpc_timeout_ms_(rpc_timeout_ms),
        downlink_timeout_ms_(downlink_timeout_ms),
        stub_(v1::RoverService::NewStub(grpc::CreateCustomChannel(address_, std::move(credentials),
                                                                  RoverChannelArguments()))) {}

  const std::string& address() const override { return address_; }

  StatusOr<v1::RoverStatus> GetStatus() override {
    grpc::ClientContext context;
    context.set_deadline(DeadlineAfterMs(rpc_timeout_ms_));
    v1::RoverStatus status;
    const grpc::Status result = stub_->GetStatus(&context, v1::StatusRequest(), &status);
    if (!result.ok()) return Failed(result);
    return status;
  }

  StatusOr<v1::UplinkReply> Uplink(const v1::SignedPlan& plan) override {
    grpc::ClientContext context;
    context.set_deadline(DeadlineAfterMs(rpc_timeout_ms_));
    v1::UplinkReply reply;
    const grpc::Status result = stub_->UplinkPlan(&context, plan, &reply);
    if (!result.ok()) return Failed(result);
    return reply;
  }

  Status Downlink(uint64_t after_cursor, uint32_t chunk_bytes,
                  const std::function<bool(const v1::DownlinkRecord&)>& visit) override {
    grpc::ClientContext context;
    context.set_deadline(DeadlineAfterMs(downlink_timeout_ms_));
    v1::DownlinkRequest request;
    request.set_after_cursor(after_cursor);
    request.set_chunk_bytes(chunk_bytes);
    auto reader = stub_->Downlink(&context, request);
    v1::DownlinkRecord record;
    bool stopped = false;
    while (reader->Read(&record)) {
      if (!visit(record)) {
        stopped = true;
        context.TryCancel();
        break;
      }
    }
    const grpc::Status finished = reader->Finish();
    if (stopped || finished.ok()) return Status::Ok();
    return Internal("downlink from " + address_ + ": " + finished.error_message());
  }

 private:
  Status Failed(const grpc::Status& status) const {
    return Internal("rover " + address_ + ": " + status.error_message());
  }

  const std::string address_;
  const int rpc_timeout_ms_;
  const int downlink_timeout_ms_;
  std::unique_ptr<v1::RoverService::Stub> stub_;
};

}  // namespace

std::unique_ptr<RoverLink> ConnectRoverLink(const std::string& address,
                                            std::shared_ptr<grpc::ChannelCredentials> credentials,
                                            int rpc_timeout_ms, int downlink_timeout_ms) {
  return std::make_unique<GrpcRoverLink>(address, std::move(credentials), rpc_timeout_ms,
                                         downlink_timeout_ms);
}

void RoverWatch::Refresh(RoverLink& link) {
  const StatusOr<v1::RoverStatus> status = link.GetStatus();
  std::lock_guard lock(mutex_);
  view_.reachable = status.ok();
  if (!status.ok()) {
    view_.last_error = status.status().message();
    return;
  }
  view_.sol = status->sol();
  view_.highest_sequence = status->highest_sequence();
}

void RoverWatch::NoteError(const std::string& error) {
  std::lock_guard lock(mutex_);
  view_.last_error = error;
}

RoverView RoverWatch::view() const {
  std::lock_guard lock(mutex_);
  return view_;
}

}  // namespace vgm

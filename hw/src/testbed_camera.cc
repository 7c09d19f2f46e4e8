// StereoCamera onto vgm-testbed's rendered cameras (TestbedService.Capture over gRPC).
#include <grpcpp/grpcpp.h>

#include <chrono>

#include "vgm/common/clock.h"
#include "vgm/hw/stereo_camera.h"
#include "vgm/v1/testbed.grpc.pb.h"

namespace vgm {
namespace {

class TestbedStereoCamera final : public StereoCamera {
 public:
  TestbedStereoCamera(const std::string& address,
                      std::shared_ptr<grpc::ChannelCredentials> credentials, int timeout_ms)
      : address_(address),
        timeout_ms_(timeout_ms),
        stub_(v1::TestbedService::NewStub(grpc::CreateChannel(address, std::move(credentials)))) {}

  StatusOr<StereoFrame> Capture() override {
    grpc::ClientContext context;
    context.set_deadline(DeadlineAfterMs(timeout_ms_));
    v1::StereoFrame reply;
    const grpc::Status status = stub_->Capture(&context, v1::CaptureRequest(), &reply);
    if (!status.ok()) {
      return Internal("testbed cameras at " + address_ + ": " + status.error_message());
    }
    StereoFrame frame;
    frame.left_png = std::move(*reply.mutable_left_png());
    frame.right_png = std::move(*reply.mutable_right_png());
    frame.unix_ms = reply.unix_ms();
    return frame;
  }

 private:
  std::string address_;
  int timeout_ms_;
  std::unique_ptr<v1::TestbedService::Stub> stub_;
};

}  // namespace

std::unique_ptr<StereoCamera> MakeTestbedStereoCamera(
    const std::string& address, std::shared_ptr<grpc::ChannelCredentials> credentials,
    int timeout_ms) {
  return std::make_unique<TestbedStereoCamera>(address, std::move(credentials), timeout_ms);
}

}  // namespace vgm

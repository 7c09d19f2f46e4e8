// The gRPC adapter: vgm.v1.RoverService onto Rover.
#pragma once

#include "vgm/rover/rover.h"
#include "vgm/v1/rover.grpc.pb.h"

namespace vgm {

class RoverServiceImpl final : public v1::RoverService::Service {
 public:
  explicit RoverServiceImpl(Rover* rover) : rover_(rover) {}

  grpc::Status UplinkPlan(grpc::ServerContext*, const v1::SignedPlan* request,
                          v1::UplinkReply* reply) override;
  grpc::Status GetStatus(grpc::ServerContext*, const v1::StatusRequest*,
                         v1::RoverStatus* reply) override;
  grpc::Status Downlink(grpc::ServerContext* context, const v1::DownlinkRequest* request,
                        grpc::ServerWriter<v1::DownlinkRecord>* writer) override;
  grpc::Status AdvanceSol(grpc::ServerContext*, const v1::AdvanceSolRequest* request,
                          v1::RoverStatus* reply) override;

 private:
  Rover* rover_;
};

}  // namespace vgm

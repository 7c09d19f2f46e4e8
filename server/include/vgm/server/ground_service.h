// GroundService over gRPC: who is calling (a bearer token naming a user), whether their role
// may do what they ask (science designates, planners decide, everyone reads), and the
// conversion between the wire messages and the engine's types.
#pragma once

#include "vgm/server/access.h"
#include "vgm/server/ground.h"
#include "vgm/server/heavy_work.h"
#include "vgm/server/planner.h"
#include "vgm/server/targeting.h"
#include "vgm/server/views.h"
#include "vgm/v1/ground.grpc.pb.h"

namespace vgm {

class GroundServiceImpl final : public v1::GroundService::Service {
 public:
  GroundServiceImpl(Access* access, Targeting* targeting, Planner* planner, Views* views,
                    Ground* ground, HeavyWork* heavy)
      : access_(access),
        targeting_(targeting),
        planner_(planner),
        views_(views),
        ground_(ground),
        heavy_(heavy) {}

  grpc::Status Designate(grpc::ServerContext* context, const v1::DesignateRequest* request,
                         v1::Target* reply) override;
  grpc::Status ListTargets(grpc::ServerContext* context, const v1::ListTargetsRequest* request,
                           v1::TargetList* reply) override;
  grpc::Status Propose(grpc::ServerContext* context, const v1::ProposeRequest* request,
                       v1::ProposalList* reply) override;
  grpc::Status ListProposals(grpc::ServerContext* context, const v1::ListProposalsRequest* request,
                             v1::ProposalList* reply) override;
  grpc::Status Decide(grpc::ServerContext* context, const v1::DecideRequest* request,
                      v1::DecideReply* reply) override;
  grpc::Status PlanCalibration(grpc::ServerContext* context, const v1::CalibrationRequest* request,
                               v1::DecideReply* reply) override;
  grpc::Status Withdraw(grpc::ServerContext* context, const v1::WithdrawRequest* request,
                        v1::DecideReply* reply) override;
  grpc::Status GetTimeline(grpc::ServerContext* context, const v1::TimelineRequest* request,
                           v1::Timeline* reply) override;
  grpc::Status GetTargetHistory(grpc::ServerContext* context, const v1::TargetRequest* request,
                                v1::TargetHistory* reply) override;
  grpc::Status Sync(grpc::ServerContext* context, const v1::SyncRequest* request,
                    v1::GroundStatus* reply) override;
  grpc::Status GetStatus(grpc::ServerContext* context, const v1::SyncRequest* request,
                         v1::GroundStatus* reply) override;
  grpc::Status GetAudit(grpc::ServerContext* context, const v1::AuditRequest* request,
                        v1::AuditLog* reply) override;
  grpc::Status ListImages(grpc::ServerContext* context, const v1::ListImagesRequest* request,
                          v1::ImageList* reply) override;
  grpc::Status FetchImage(grpc::ServerContext* context, const v1::FetchImageRequest* request,
                          grpc::ServerWriter<v1::StoredImageChunk>* writer) override;
  grpc::Status MatchStereo(grpc::ServerContext* context, const v1::MatchRequest* request,
                           v1::StereoMatch* reply) override;
  grpc::Status GetModelResiduals(grpc::ServerContext* context,
                                 const v1::ModelResidualsRequest* request,
                                 v1::ModelResidualsList* reply) override;

 private:
  // The caller, if their token is known and their role is among `roles` (empty: any role);
  // otherwise the status to return (refusals of a known user are audited).
  StatusOr<GroundUser> Caller(grpc::ServerContext* context, std::initializer_list<Role> roles,
                              const std::string& action, grpc::Status* refusal);
  grpc::Status FillStatus(const GroundUser& user, v1::GroundStatus* reply);
  // The plan a decision made (or the refusal), as the reply shows it.
  grpc::Status PlanReply(const StatusOr<GroundPlan>& plan, v1::DecideReply* reply);
  // A heavy-work slot until the call's deadline, or the status to return without one.
  std::optional<HeavyWork::Slot> Heavy(grpc::ServerContext* context, grpc::Status* refusal);

  Access* access_;
  Targeting* targeting_;
  Planner* planner_;
  Views* views_;
  Ground* ground_;  // the sync cycle
  HeavyWork* heavy_;
};

}  // namespace vgm

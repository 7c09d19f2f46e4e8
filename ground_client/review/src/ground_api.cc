#include "vgm/review/ground_api.h"

#include <chrono>

namespace vgm::review {
namespace {

// Images are megabytes: with HTTP/2's default 64 KiB stream window and 16 KiB frames the server
// waits for a window update every 64 KiB. A window of a few 1 MiB chunks and frames of 1 MiB
// (measured on loopback: a 3.4 MiB pair in 41 ms instead of 49).
grpc::ChannelArguments ChannelArguments() {
  grpc::ChannelArguments args;
  args.SetInt(GRPC_ARG_HTTP2_STREAM_LOOKAHEAD_BYTES, 8 << 20);
  args.SetInt(GRPC_ARG_HTTP2_MAX_FRAME_SIZE, 1 << 20);
  return args;
}

}  // namespace

std::string Describe(const grpc::Status& status, const std::string& address) {
  switch (status.error_code()) {
    case grpc::StatusCode::OK:
      return "";
    case grpc::StatusCode::UNAVAILABLE:
      return "the ground server at " + address + " is unreachable (" + status.error_message() + ")";
    case grpc::StatusCode::DEADLINE_EXCEEDED:
      return "the ground server at " + address + " did not answer in time";
    case grpc::StatusCode::UNAUTHENTICATED:
      return "the server does not know this token (" + status.error_message() + ")";
    default:
      return status.error_message();
  }
}

GroundApi::GroundApi(std::string address, std::string token, int timeout_ms,
                     std::shared_ptr<grpc::ChannelCredentials> credentials)
    : address_(std::move(address)),
      token_(std::move(token)),
      timeout_ms_(timeout_ms),
      stub_(v1::GroundService::NewStub(
          grpc::CreateCustomChannel(address_, std::move(credentials), ChannelArguments()))) {}

std::unique_ptr<grpc::ClientContext> GroundApi::Context() const {
  auto context = std::make_unique<grpc::ClientContext>();
  context->set_deadline(std::chrono::system_clock::now() + std::chrono::milliseconds(timeout_ms_));
  if (!token_.empty()) context->AddMetadata("authorization", "Bearer " + token_);
  return context;
}

Reply<v1::GroundStatus> GroundApi::Status() {
  return Call(&v1::GroundService::Stub::GetStatus, v1::SyncRequest());
}

Reply<v1::GroundStatus> GroundApi::Sync() {
  return Call(&v1::GroundService::Stub::Sync, v1::SyncRequest());
}

Reply<v1::TargetList> GroundApi::Targets(const v1::ListTargetsRequest& page) {
  return Call(&v1::GroundService::Stub::ListTargets, page);
}

Reply<v1::TargetHistory> GroundApi::History(int64_t target_id, int newest) {
  v1::TargetRequest request;
  request.set_target_id(target_id);
  request.set_limit(newest);
  request.set_newest(true);
  return Call(&v1::GroundService::Stub::GetTargetHistory, request);
}

Reply<v1::ProposalList> GroundApi::Proposals(int64_t target_id) {
  v1::ListProposalsRequest request;
  request.set_target_id(target_id);
  request.set_limit(kProposalsRead);
  request.set_newest(true);
  return Call(&v1::GroundService::Stub::ListProposals, request);
}

Reply<v1::ProposalList> GroundApi::Propose(int64_t target_id) {
  v1::ProposeRequest request;
  request.set_target_id(target_id);
  return Call(&v1::GroundService::Stub::Propose, request);
}

Reply<v1::StereoMatch> GroundApi::Match(double u, double v, uint64_t image_plan, int image_pose) {
  v1::MatchRequest request;
  request.mutable_left()->set_u(u);
  request.mutable_left()->set_v(v);
  request.set_image_plan(image_plan);
  request.set_image_pose(image_pose);
  return Call(&v1::GroundService::Stub::MatchStereo, request);
}

Reply<v1::Target> GroundApi::Designate(const std::string& name, double ul, double vl,
                                       std::optional<std::pair<double, double>> right,
                                       uint64_t image_plan, int image_pose) {
  v1::DesignateRequest request;
  request.set_name(name);
  request.mutable_left()->set_u(ul);
  request.mutable_left()->set_v(vl);
  if (right) {
    request.mutable_right()->set_u(right->first);
    request.mutable_right()->set_v(right->second);
  }
  request.set_image_plan(image_plan);
  request.set_image_pose(image_pose);
  return Call(&v1::GroundService::Stub::Designate, request);
}

Reply<v1::DecideReply> GroundApi::Decide(int64_t proposal_id, bool approve, int64_t sol,
                                         const std::string& reason) {
  v1::DecideRequest request;
  request.set_proposal_id(proposal_id);
  request.set_approve(approve);
  request.set_sol(sol);
  request.set_reason(reason);
  return Call(&v1::GroundService::Stub::Decide, request);
}

Reply<v1::DecideReply> GroundApi::Calibrate(int64_t sol, const std::string& reason) {
  v1::CalibrationRequest request;
  request.set_sol(sol);
  request.set_reason(reason);
  return Call(&v1::GroundService::Stub::PlanCalibration, request);
}

Reply<v1::DecideReply> GroundApi::Withdraw(uint64_t sequence, const std::string& reason) {
  v1::WithdrawRequest request;
  request.set_sequence(sequence);
  request.set_reason(reason);
  return Call(&v1::GroundService::Stub::Withdraw, request);
}

Reply<v1::Timeline> GroundApi::Timeline(const v1::TimelineRequest& page) {
  return Call(&v1::GroundService::Stub::GetTimeline, page);
}

Reply<v1::AuditLog> GroundApi::AuditNewest(int limit) {
  v1::AuditRequest request;
  request.set_limit(limit);
  request.set_newest(true);
  return Call(&v1::GroundService::Stub::GetAudit, request);
}

Reply<v1::ModelResidualsList> GroundApi::ModelResiduals(int newest) {
  v1::ModelResidualsRequest request;
  request.set_limit(newest);
  request.set_newest(true);
  return Call(&v1::GroundService::Stub::GetModelResiduals, request);
}

Reply<std::vector<v1::ImageInfo>> GroundApi::Images(uint64_t plan) {
  Reply<std::vector<v1::ImageInfo>> r;
  v1::ListImagesRequest request;
  request.set_plan(plan);
  request.set_limit(1000);
  while (true) {
    const Reply<v1::ImageList> page = Call(&v1::GroundService::Stub::ListImages, request);
    r.status = page.status;
    if (!r.status.ok()) return r;
    for (const v1::ImageInfo& i : page.value.images()) r.value.push_back(i);
    if (page.value.next_after_id() == 0) return r;
    request.set_after_id(page.value.next_after_id());
  }
}

Reply<std::vector<v1::ImageInfo>> GroundApi::NewestImages(int limit) {
  v1::ListImagesRequest request;
  request.set_limit(limit);
  request.set_newest(true);
  Reply<std::vector<v1::ImageInfo>> r;
  const Reply<v1::ImageList> page = Call(&v1::GroundService::Stub::ListImages, request);
  r.status = page.status;
  r.value.assign(page.value.images().begin(), page.value.images().end());
  return r;
}

Reply<std::string> GroundApi::FetchImage(uint64_t plan, int pose, const std::string& camera) {
  v1::FetchImageRequest request;
  request.set_plan(plan);
  request.set_pose(pose);
  request.set_camera(camera);
  Reply<std::string> r;
  auto context = Context();
  auto reader = stub_->FetchImage(context.get(), request);
  v1::StoredImageChunk chunk;
  while (reader->Read(&chunk)) {
    if (chunk.offset() != static_cast<int64_t>(r.value.size())) {
      context->TryCancel();
      (void)reader->Finish();  // cancelled by us: the broken order is the error
      r.status = {grpc::StatusCode::DATA_LOSS, "image chunk at offset " +
                                                   std::to_string(chunk.offset()) + ", expected " +
                                                   std::to_string(r.value.size())};
      return r;
    }
    if (r.value.size() + chunk.data().size() > kMaxImageBytes) {
      context->TryCancel();
      (void)reader->Finish();
      r.status = {grpc::StatusCode::RESOURCE_EXHAUSTED,
                  "image larger than " + std::to_string(kMaxImageBytes >> 20) + " MiB"};
      return r;
    }
    r.value += chunk.data();
  }
  r.status = reader->Finish();
  return r;
}

}  // namespace vgm::review

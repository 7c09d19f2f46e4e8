#include "vgm/server/ground_service.h"

#include <algorithm>
#include <numeric>

#include "vgm/rpc/grpc_status.h"
#include "vgm/rpc/tls.h"

namespace vgm {
namespace {

void ToWire(const StoredModel& m, v1::Model* out) {
  out->set_id(m.id);
  out->set_algorithm(m.algorithm);
  out->set_sample_count(m.sample_count);
  out->set_residual_before(m.residual_before);
  out->set_residual_after(m.residual_after);
  out->set_residual_unit(m.residual_unit);
  out->set_created_unix_ms(m.created_unix_ms);
}

// A list request's page; `fallback` when the caller left the limit at 0.
PageRequest PageOf(int64_t after, int32_t limit, bool newest, int fallback) {
  return {.after = after, .limit = limit == 0 ? fallback : limit, .newest = newest};
}

// The key to pass for the next page: only a full page read forward may have one.
template <typename Row, typename Key>
int64_t NextAfter(const std::vector<Row>& rows, const PageRequest& page, Key key) {
  if (page.newest || static_cast<int>(rows.size()) < page.limit || rows.empty()) return 0;
  return static_cast<int64_t>(key(rows.back()));
}

constexpr int kDefaultPage = 500;

v1::Pixel ToPixel(const Eigen::Vector2d& uv) {
  v1::Pixel p;
  p.set_u(uv.x());
  p.set_v(uv.y());
  return p;
}

v1::Target ToProto(const GroundTarget& t) {
  v1::Target out;
  out.set_id(t.id);
  out.set_name(t.name);
  *out.mutable_left() = ToPixel(t.uv_left);
  *out.mutable_right() = ToPixel(t.uv_right);
  out.set_correlation_score(t.correlation_score);
  out.set_designated_by(t.designated_by);
  out.set_created_unix_ms(t.created_unix_ms);
  for (int k = 0; k < 3; ++k) out.add_p_rover(t.p_Rover[k]);
  out.set_image_plan(t.image_plan);
  out.set_image_pose(t.image_pose);
  return out;
}

v1::Proposal ToProto(const StoredProposal& p, const std::vector<StoredModel>& current,
                     int current_online) {
  v1::Proposal out;
  out.set_id(p.id);
  out.set_target_id(p.target_id);
  out.set_algorithm(p.algorithm);
  out.set_model_id(p.model_id);
  out.set_online_samples(p.online_samples);
  for (int i = 0; i < p.q.size(); ++i) out.add_q_rad(p.q[i]);
  out.set_predicted_residual_mm(p.predicted_residual_mm);
  std::string status = p.status;
  if (status == "open") {
    const auto model = std::find_if(current.begin(), current.end(), [&](const StoredModel& m) {
      return m.algorithm == p.algorithm;
    });
    if (WhyStale(p, model != current.end() ? model->id : 0, current_online)) status = "stale";
  }
  out.set_status(status);
  out.set_created_unix_ms(p.created_unix_ms);
  out.set_note(p.note);
  if (p.predicted) {
    v1::PredictedFiducial* predicted = out.mutable_predicted();
    for (int k = 0; k < 3; ++k) predicted->add_p_rover(p.predicted->p_Rover[k]);
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) predicted->add_covariance_m2(p.predicted->covariance_m2(r, c));
    }
    for (const auto& [image, wire] : {std::pair{&p.predicted->left, predicted->mutable_left()},
                                      std::pair{&p.predicted->right, predicted->mutable_right()}}) {
      *wire->mutable_pixel() = ToPixel(image->uv);
      wire->mutable_covariance_px2()->set_uu(image->covariance_px2(0, 0));
      wire->mutable_covariance_px2()->set_uv(image->covariance_px2(0, 1));
      wire->mutable_covariance_px2()->set_vv(image->covariance_px2(1, 1));
    }
  }
  return out;
}

v1::ImageInfo ToProto(const GroundImageInfo& i) {
  v1::ImageInfo out;
  out.set_id(i.id);
  out.set_plan(i.plan_sequence);
  out.set_pose(i.pose_index);
  out.set_camera(i.camera);
  out.set_sol(i.sol);
  out.set_plan_kind(i.plan_kind);
  out.set_target_id(i.target_id);
  out.set_ok(i.ok);
  out.set_reason(i.reason);
  out.set_bytes(i.bytes);
  if (const auto size = ReadPngSize(i.png_head)) {
    out.set_width(size->width);
    out.set_height(size->height);
    out.set_bit_depth(size->bit_depth);
  }
  out.set_received_unix_ms(i.received_unix_ms);
  if (i.detection && i.detection->found) {
    out.set_detected(true);
    *out.mutable_fiducial() = ToPixel(i.detection->uv);
  }
  return out;
}

v1::Plan ToProto(const PlanView& view) {
  const GroundPlan& p = view.plan;
  v1::Plan out;
  out.set_sequence(p.sequence);
  out.set_sol(p.sol);
  out.set_plan_id(p.plan_id);
  out.set_kind(p.kind);
  out.set_proposal_id(p.proposal_id);
  out.set_target_id(p.target_id);
  out.set_algorithm(view.algorithm);
  out.set_approved_by(p.approved_by);
  out.set_reason(p.reason);
  out.set_state(ToString(p.state));
  out.set_rover_reason(p.rover_reason);
  out.set_poses(p.poses);
  out.set_created_unix_ms(p.created_unix_ms);
  out.set_achieved_px(view.achieved_px);
  out.set_achieved_mm(view.achieved_mm);
  out.set_predicted_residual_mm(view.predicted_residual_mm);
  out.set_predicted_px(view.predicted_px);
  out.set_poses_done(view.progress.poses_done);
  out.set_poses_downlinked(view.progress.poses_downlinked);
  out.set_poses_observed(view.progress.poses_observed);
  out.set_poses_detected(view.progress.poses_detected);
  return out;
}

}  // namespace

std::optional<HeavyWork::Slot> GroundServiceImpl::Heavy(grpc::ServerContext* context,
                                                        grpc::Status* refusal) {
  std::optional<HeavyWork::Slot> slot = heavy_->Acquire(context->deadline());
  if (!slot) {
    *refusal = {grpc::StatusCode::DEADLINE_EXCEEDED,
                "the server's " + std::to_string(heavy_->slots()) +
                    " heavy-work slots stayed busy until the call's deadline: try again"};
  }
  return slot;
}

StatusOr<GroundUser> GroundServiceImpl::Caller(grpc::ServerContext* context,
                                               std::initializer_list<Role> roles,
                                               const std::string& action, grpc::Status* refusal) {
  const auto& metadata = context->client_metadata();
  const auto it = metadata.find("authorization");
  std::string token;
  if (it != metadata.end()) {
    const std::string value(it->second.data(), it->second.size());
    if (value.rfind("Bearer ", 0) == 0) token = value.substr(7);
  }
  bool locked_out = false;
  const std::string certificate = PeerCertificateName(*context);
  const std::optional<GroundUser> user =
      access_->Authenticate(certificate, token, PeerHost(context->peer()), &locked_out);
  if (locked_out) {
    *refusal = {grpc::StatusCode::RESOURCE_EXHAUSTED,
                "too many failed authentications from this address: try again in a minute"};
    return InvalidInput("locked out");
  }
  if (!user) {
    *refusal = {grpc::StatusCode::UNAUTHENTICATED, WhyUnauthenticated(certificate, token)};
    return InvalidInput("unauthenticated");
  }
  int64_t retry_ms = 0;
  if (!access_->Admit(*user, &retry_ms)) {
    *refusal = {grpc::StatusCode::RESOURCE_EXHAUSTED,
                "user '" + user->name + "' has used this minute's calls: try again in " +
                    std::to_string((retry_ms + 999) / 1000) + " s"};
    return InvalidInput("rate limited");
  }
  if (roles.size() != 0 && std::find(roles.begin(), roles.end(), user->role) == roles.end()) {
    std::string allowed;
    for (Role r : roles) allowed += (allowed.empty() ? "" : " or ") + ToString(r);
    const std::string message = "user '" + user->name + "' (" + ToString(user->role) +
                                ") may not " + action + ": " + allowed + " only";
    access_->AuditRefusal(*user, message);
    *refusal = {grpc::StatusCode::PERMISSION_DENIED, message};
    return InvalidInput(message);
  }
  return *user;
}

grpc::Status GroundServiceImpl::Designate(grpc::ServerContext* context,
                                          const v1::DesignateRequest* request, v1::Target* reply) {
  grpc::Status refusal;
  auto user = Caller(context, {Role::kScience}, "designate targets", &refusal);
  if (!user.ok()) return refusal;
  const auto slot = Heavy(context, &refusal);  // the epipolar match reads and correlates images
  if (!slot) return refusal;
  if (!request->has_left()) {
    return {grpc::StatusCode::INVALID_ARGUMENT, "left: the target's left pixel is required"};
  }
  DesignateArgs args;
  args.name = request->name();
  args.uv_left = {request->left().u(), request->left().v()};
  if (request->has_right())
    args.uv_right = Eigen::Vector2d(request->right().u(), request->right().v());
  args.image_plan = request->image_plan();
  args.image_pose = request->image_pose();
  auto target = targeting_->Designate(*user, args);
  if (!target.ok()) return ToGrpc(target.status());
  *reply = ToProto(*target);
  return grpc::Status::OK;
}

grpc::Status GroundServiceImpl::ListTargets(grpc::ServerContext* context,
                                            const v1::ListTargetsRequest* request,
                                            v1::TargetList* reply) {
  grpc::Status refusal;
  if (!Caller(context, {}, "read", &refusal).ok()) return refusal;
  const PageRequest page =
      PageOf(request->after_id(), request->limit(), request->newest(), kDefaultPage);
  auto targets = views_->Targets(page);
  if (!targets.ok()) return ToGrpc(targets.status());
  auto total = views_->TargetCount();
  if (!total.ok()) return ToGrpc(total.status());
  for (const GroundTarget& t : *targets) *reply->add_targets() = ToProto(t);
  reply->set_next_after_id(NextAfter(*targets, page, [](const GroundTarget& t) { return t.id; }));
  reply->set_total(*total);
  return grpc::Status::OK;
}

grpc::Status GroundServiceImpl::Propose(grpc::ServerContext* context,
                                        const v1::ProposeRequest* request,
                                        v1::ProposalList* reply) {
  grpc::Status refusal;
  auto user = Caller(context, {Role::kScience, Role::kPlanner}, "request proposals", &refusal);
  if (!user.ok()) return refusal;
  const auto slot = Heavy(context, &refusal);
  if (!slot) return refusal;
  auto proposals = planner_->Propose(*user, request->target_id());
  if (!proposals.ok()) return ToGrpc(proposals.status());
  const std::vector<StoredModel> models = views_->Models();
  for (const StoredProposal& p : *proposals) {
    *reply->add_proposals() = ToProto(p, models, p.online_samples);
  }
  return grpc::Status::OK;
}

grpc::Status GroundServiceImpl::ListProposals(grpc::ServerContext* context,
                                              const v1::ListProposalsRequest* request,
                                              v1::ProposalList* reply) {
  grpc::Status refusal;
  if (!Caller(context, {}, "read", &refusal).ok()) return refusal;
  const PageRequest page =
      PageOf(request->after_id(), request->limit(), request->newest(), kDefaultPage);
  auto proposals = views_->Proposals(request->target_id(), page);
  if (!proposals.ok()) return ToGrpc(proposals.status());
  reply->set_next_after_id(
      NextAfter(*proposals, page, [](const StoredProposal& p) { return p.id; }));
  const std::vector<StoredModel> models = views_->Models();
  std::map<int64_t, int> online;
  for (const StoredProposal& p : *proposals) {
    if (!online.count(p.target_id)) {
      auto observed = views_->ObservedPoses(p.target_id);
      if (!observed.ok()) return ToGrpc(observed.status());
      online[p.target_id] = *observed;
    }
    *reply->add_proposals() = ToProto(p, models, online[p.target_id]);
  }
  return grpc::Status::OK;
}

grpc::Status GroundServiceImpl::PlanReply(const StatusOr<GroundPlan>& plan,
                                          v1::DecideReply* reply) {
  if (!plan.ok()) return ToGrpc(plan.status());
  auto view = views_->View(*plan);
  if (!view.ok()) return ToGrpc(view.status());
  *reply->mutable_plan() = ToProto(*view);
  return grpc::Status::OK;
}

grpc::Status GroundServiceImpl::Decide(grpc::ServerContext* context,
                                       const v1::DecideRequest* request, v1::DecideReply* reply) {
  grpc::Status refusal;
  auto user = Caller(context, {Role::kPlanner},
                     request->approve() ? "approve proposals" : "reject proposals", &refusal);
  if (!user.ok()) return refusal;
  if (request->approve()) {
    const grpc::Status planned = PlanReply(
        planner_->Approve(*user, request->proposal_id(), request->sol(), request->reason()), reply);
    if (!planned.ok()) return planned;
  } else {
    const Status rejected = planner_->Reject(*user, request->proposal_id(), request->reason());
    if (!rejected.ok()) return ToGrpc(rejected);
  }
  auto proposal = views_->FindProposal(request->proposal_id());
  if (proposal.ok() && proposal->has_value()) {
    *reply->mutable_proposal() = ToProto(**proposal, views_->Models(), (*proposal)->online_samples);
  }
  return grpc::Status::OK;
}

grpc::Status GroundServiceImpl::Withdraw(grpc::ServerContext* context,
                                         const v1::WithdrawRequest* request,
                                         v1::DecideReply* reply) {
  grpc::Status refusal;
  auto user = Caller(context, {Role::kPlanner}, "withdraw plans", &refusal);
  if (!user.ok()) return refusal;
  return PlanReply(planner_->Withdraw(*user, request->sequence(), request->reason()), reply);
}

grpc::Status GroundServiceImpl::PlanCalibration(grpc::ServerContext* context,
                                                const v1::CalibrationRequest* request,
                                                v1::DecideReply* reply) {
  grpc::Status refusal;
  auto user = Caller(context, {Role::kPlanner}, "approve a calibration sweep", &refusal);
  if (!user.ok()) return refusal;
  return PlanReply(planner_->ApproveCalibration(*user, request->sol(), request->reason()), reply);
}

grpc::Status GroundServiceImpl::GetTimeline(grpc::ServerContext* context,
                                            const v1::TimelineRequest* request,
                                            v1::Timeline* reply) {
  grpc::Status refusal;
  if (!Caller(context, {}, "read", &refusal).ok()) return refusal;
  if (request->after_sequence() > static_cast<uint64_t>(INT64_MAX)) {
    return {grpc::StatusCode::INVALID_ARGUMENT,
            "after_sequence: " + std::to_string(request->after_sequence()) +
                " is beyond the ground's sequences (at most 2^63-1)"};
  }
  const PageRequest page = PageOf(static_cast<int64_t>(request->after_sequence()), request->limit(),
                                  request->newest(), kDefaultPage);
  auto views = views_->Timeline(page);
  if (!views.ok()) return ToGrpc(views.status());
  auto total = views_->PlanCount();
  if (!total.ok()) return ToGrpc(total.status());
  for (const PlanView& view : *views) *reply->add_plans() = ToProto(view);
  reply->set_rover_sol(views_->Rover().sol);
  reply->set_next_after_sequence(static_cast<uint64_t>(
      NextAfter(*views, page, [](const PlanView& v) { return v.plan.sequence; })));
  reply->set_total(*total);
  return grpc::Status::OK;
}

grpc::Status GroundServiceImpl::GetTargetHistory(grpc::ServerContext* context,
                                                 const v1::TargetRequest* request,
                                                 v1::TargetHistory* reply) {
  grpc::Status refusal;
  if (!Caller(context, {}, "read", &refusal).ok()) return refusal;
  auto target = views_->FindTarget(request->target_id());
  if (!target.ok()) return ToGrpc(target.status());
  if (!target->has_value()) {
    return {grpc::StatusCode::NOT_FOUND, "no target " + std::to_string(request->target_id())};
  }
  *reply->mutable_target() = ToProto(**target);
  constexpr int kDefaultHistoryPage = 100;
  const PageRequest page =
      PageOf(request->after_id(), request->limit(), request->newest(), kDefaultHistoryPage);
  auto history = views_->TargetHistory(request->target_id(), page);
  if (!history.ok()) return ToGrpc(history.status());
  auto observed = views_->ObservedPoses(request->target_id());
  if (!observed.ok()) return ToGrpc(observed.status());
  const std::vector<StoredModel> models = views_->Models();
  for (const StoredProposal& p : history->proposals) {
    *reply->add_proposals() = ToProto(p, models, *observed);
  }
  reply->set_next_after_id(
      NextAfter(history->proposals, page, [](const StoredProposal& p) { return p.id; }));
  reply->set_total(history->total);
  for (const StoredDecision& d : history->decisions) {
    v1::Decision* out = reply->add_decisions();
    out->set_proposal_id(d.proposal_id);
    out->set_user(d.user);
    out->set_approve(d.approve);
    out->set_reason(d.reason);
    out->set_unix_ms(d.unix_ms);
  }
  for (const PlanView& view : history->plans) *reply->add_plans() = ToProto(view);
  return grpc::Status::OK;
}

grpc::Status GroundServiceImpl::FillStatus(const GroundUser& user, v1::GroundStatus* reply) {
  reply->set_user(user.name);
  reply->set_role(ToString(user.role));
  const RoverView rover = views_->Rover();
  reply->set_rover_sol(rover.sol);
  reply->set_rover_reachable(rover.reachable);
  reply->set_last_error(rover.last_error);
  auto cursor = views_->DownlinkCursor();
  auto counts = views_->Counts();
  if (!cursor.ok()) return ToGrpc(cursor.status());
  if (!counts.ok()) return ToGrpc(counts.status());
  reply->set_downlink_cursor(*cursor);
  reply->set_images(counts->images);
  reply->set_images_refused(counts->images_refused);
  reply->set_samples(counts->samples);
  reply->set_detections_refused(counts->detections_refused);
  for (const StoredModel& m : views_->Models()) ToWire(m, reply->add_models());
  return grpc::Status::OK;
}

grpc::Status GroundServiceImpl::Sync(grpc::ServerContext* context, const v1::SyncRequest*,
                                     v1::GroundStatus* reply) {
  grpc::Status refusal;
  auto user = Caller(context, {}, "read", &refusal);
  if (!user.ok()) return refusal;
  const auto slot = Heavy(context, &refusal);  // a downlink pass and its detections
  if (!slot) return refusal;
  auto report = ground_->Sync();
  if (!report.ok()) return ToGrpc(report.status());
  return FillStatus(*user, reply);
}

grpc::Status GroundServiceImpl::GetStatus(grpc::ServerContext* context, const v1::SyncRequest*,
                                          v1::GroundStatus* reply) {
  grpc::Status refusal;
  auto user = Caller(context, {}, "read", &refusal);
  if (!user.ok()) return refusal;
  return FillStatus(*user, reply);
}

grpc::Status GroundServiceImpl::GetAudit(grpc::ServerContext* context,
                                         const v1::AuditRequest* request, v1::AuditLog* reply) {
  grpc::Status refusal;
  if (!Caller(context, {}, "read", &refusal).ok()) return refusal;
  const PageRequest page =
      PageOf(request->after_id(), request->limit(), request->newest(), kDefaultPage);
  auto records = views_->Audit(page);
  if (!records.ok()) return ToGrpc(records.status());
  reply->set_next_after_id(NextAfter(*records, page, [](const AuditRecord& r) { return r.id; }));
  for (const AuditRecord& r : *records) {
    v1::AuditEntry* out = reply->add_entries();
    out->set_id(r.id);
    out->set_unix_ms(r.unix_ms);
    out->set_user(r.user);
    out->set_action(r.action);
    out->set_detail(r.detail);
  }
  return grpc::Status::OK;
}

grpc::Status GroundServiceImpl::ListImages(grpc::ServerContext* context,
                                           const v1::ListImagesRequest* request,
                                           v1::ImageList* reply) {
  grpc::Status refusal;
  if (!Caller(context, {}, "read", &refusal).ok()) return refusal;
  constexpr int kDefaultImagePage = 200;
  const PageRequest page =
      PageOf(request->after_id(), request->limit(), request->newest(), kDefaultImagePage);
  auto images = views_->Images(page, request->plan());
  if (!images.ok()) return ToGrpc(images.status());
  for (const GroundImageInfo& i : *images) *reply->add_images() = ToProto(i);
  // A full page may have a next one; the caller learns it is the last from an empty page.
  reply->set_next_after_id(NextAfter(*images, page, [](const GroundImageInfo& i) { return i.id; }));
  return grpc::Status::OK;
}

grpc::Status GroundServiceImpl::FetchImage(grpc::ServerContext* context,
                                           const v1::FetchImageRequest* request,
                                           grpc::ServerWriter<v1::StoredImageChunk>* writer) {
  grpc::Status refusal;
  if (!Caller(context, {}, "read", &refusal).ok()) return refusal;
  auto image = views_->Image(request->plan(), request->pose(), request->camera());
  if (!image.ok()) return ToGrpc(image.status());
  if (!image->has_value()) {
    return {grpc::StatusCode::NOT_FOUND, "no " + request->camera() + " image of plan " +
                                             std::to_string(request->plan()) + " pose " +
                                             std::to_string(request->pose())};
  }
  const GroundImage& stored = **image;
  // The image's own record: the one-entry page that starts just before its id.
  auto infos = views_->Images({.after = stored.id - 1, .limit = 1}, stored.plan_sequence);
  if (!infos.ok()) return ToGrpc(infos.status());
  constexpr size_t kChunkBytes = 1 << 20;
  size_t offset = 0;
  do {
    v1::StoredImageChunk chunk;
    if (offset == 0) {
      if (!infos->empty()) *chunk.mutable_info() = ToProto(infos->front());
      chunk.set_sha256(stored.sha256);
    }
    chunk.set_offset(static_cast<int64_t>(offset));
    const size_t n = std::min(kChunkBytes, stored.png.size() - offset);
    chunk.set_data(stored.png.substr(offset, n));
    if (context->IsCancelled()) return {grpc::StatusCode::CANCELLED, "the caller went away"};
    if (!writer->Write(chunk)) return {grpc::StatusCode::CANCELLED, "the stream closed"};
    offset += n;
  } while (offset < stored.png.size());
  return grpc::Status::OK;
}

grpc::Status GroundServiceImpl::MatchStereo(grpc::ServerContext* context,
                                            const v1::MatchRequest* request,
                                            v1::StereoMatch* reply) {
  grpc::Status refusal;
  if (!Caller(context, {}, "read", &refusal).ok()) return refusal;
  const auto slot = Heavy(context, &refusal);
  if (!slot) return refusal;
  if (!request->has_left()) {
    return {grpc::StatusCode::INVALID_ARGUMENT, "left: the left pixel is required"};
  }
  auto view = targeting_->Match({request->left().u(), request->left().v()}, request->image_plan(),
                                request->image_pose());
  if (!view.ok()) return ToGrpc(view.status());
  reply->set_image_plan(view->image_plan);
  reply->set_image_pose(view->image_pose);
  for (const Eigen::Vector2d& uv : view->epipolar_curve) *reply->add_epipolar_curve() = ToPixel(uv);
  reply->set_matched(view->match.ok());
  if (!view->match.ok()) {
    reply->set_refusal(view->match.message());
    return grpc::Status::OK;
  }
  *reply->mutable_right() = ToPixel(view->result.uv_right);
  reply->set_score(view->result.score);
  reply->set_second_score(view->result.second_score);
  reply->set_range_m(view->result.range_m);
  if (view->p_Rover) {
    for (int k = 0; k < 3; ++k) reply->add_p_rover((*view->p_Rover)[k]);
  }
  return grpc::Status::OK;
}

grpc::Status GroundServiceImpl::GetModelResiduals(grpc::ServerContext* context,
                                                  const v1::ModelResidualsRequest* request,
                                                  v1::ModelResidualsList* reply) {
  grpc::Status refusal;
  if (!Caller(context, {}, "read", &refusal).ok()) return refusal;
  const PageRequest page =
      PageOf(request->after_sample_id(), request->limit(), request->newest(), kDefaultPage);
  if (const Status checked = Views::CheckPage(page); !checked.ok()) return ToGrpc(checked);
  auto models = views_->FittedModels(request->algorithm());
  if (!models.ok()) return ToGrpc(models.status());
  for (const auto& fitted : *models) {
    v1::ModelResiduals* out = reply->add_models();
    ToWire(fitted->row, out->mutable_model());
    out->set_total(static_cast<int32_t>(fitted->samples.size()));
    const FitReport& report = fitted->algorithm->report();
    // Rows the algorithm does not report one by one (none today) are left without a residual
    // rather than paired with the wrong sample.
    if (report.sample_residuals.size() != fitted->samples.size()) continue;
    // The page, by sample id: the fit's rows after `after`, or its newest.
    std::vector<size_t> rows(fitted->samples.size());
    std::iota(rows.begin(), rows.end(), size_t{0});
    std::stable_sort(rows.begin(), rows.end(), [&](size_t a, size_t b) {
      return fitted->samples[a].id < fitted->samples[b].id;
    });
    const size_t limit = static_cast<size_t>(page.limit);
    std::vector<size_t> shown;
    if (page.newest) {
      shown.assign(rows.end() - std::ptrdiff_t(std::min(limit, rows.size())), rows.end());
    } else {
      for (size_t i : rows) {
        if (fitted->samples[i].id > page.after && shown.size() < limit) shown.push_back(i);
      }
    }
    if (!page.newest && shown.size() == limit && shown.back() != rows.back()) {
      out->set_next_after_sample_id(fitted->samples[shown.back()].id);
    }
    for (size_t i : shown) {
      const StoredSample& s = fitted->samples[i];
      v1::SampleResidual* r = out->add_samples();
      r->set_sample_id(s.id);
      r->set_plan(s.plan_sequence);
      r->set_pose(s.pose_index);
      r->set_residual(report.sample_residuals[i]);
      const auto& down = report.downweighted;
      const auto it = std::find(down.begin(), down.end(), static_cast<int>(i));
      if (it != down.end()) {
        r->set_downweighted(true);
        const size_t k = static_cast<size_t>(it - down.begin());
        if (k < report.downweighted_reasons.size()) r->set_reason(report.downweighted_reasons[k]);
      }
    }
  }
  return grpc::Status::OK;
}

}  // namespace vgm

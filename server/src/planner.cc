#include "vgm/server/planner.h"

#include <iostream>

#include "vgm/common/clock.h"
#include "vgm/rpc/plan_state_wire.h"

namespace vgm {

Planner::Planner(GroundStore* store, const ModelBank* bank, RoverLink* link, RoverWatch* watch,
                 SecretKey key, std::vector<Eigen::VectorXd> calibration, int64_t plan_lifetime_s)
    : store_(store),
      bank_(bank),
      link_(link),
      watch_(watch),
      key_(key),
      calibration_(std::move(calibration)),
      plan_lifetime_s_(plan_lifetime_s) {}

StatusOr<std::vector<StoredProposal>> Planner::Propose(const GroundUser& user, int64_t target_id) {
  VGM_ASSIGN_OR_RETURN(const auto target, store_->FindTarget(target_id));
  if (!target) return InvalidInput("no target " + std::to_string(target_id));
  VGM_ASSIGN_OR_RETURN(const std::vector<StoredSample> observed, store_->Samples(target_id));
  const std::vector<Sample> online = SamplesOf(observed);
  std::vector<StoredProposal> proposals;
  for (const std::string& name : bank_->algorithms()) {
    const std::shared_ptr<const FittedModel> fitted = bank_->Get(name);
    if (!fitted) return Internal(name + ": no model yet");
    StoredProposal p;
    p.target_id = target_id;
    p.algorithm = name;
    p.model_id = fitted->row.id;
    p.online_samples = static_cast<int>(online.size());
    auto proposal = online.empty() ? fitted->algorithm->Propose(target->uv_left, target->uv_right)
                                   : fitted->algorithm->ProposeOnline(target->uv_left,
                                                                      target->uv_right, online);
    if (proposal.ok()) {
      p.q = proposal->q;
      p.predicted_residual_mm = proposal->predicted_residual_mm;
    } else {
      p.note = proposal.status().message();
    }
    proposals.push_back(std::move(p));
  }
  VGM_ASSIGN_OR_RETURN(const std::vector<int64_t> ids,
                       store_->InsertProposals(proposals, user.name));
  for (size_t i = 0; i < ids.size(); ++i) proposals[i].id = ids[i];
  return proposals;
}

StatusOr<GroundPlan> Planner::ApprovePlan(const GroundUser& user, const ApprovalRequest& request,
                                          const v1::PlanBody& command) {
  watch_->Refresh(*link_);
  const RoverView view = watch_->view();
  if (view.reachable && request.sol < view.sol) {
    return InvalidInput("sol " + std::to_string(request.sol) + " has passed: the rover is in sol " +
                        std::to_string(view.sol));
  }
  if (request.reason.empty()) return InvalidInput("reason: an approval needs a reason");
  ApprovalRequest r = request;
  r.user = user.name;
  r.min_sequence = view.highest_sequence + 1;
  const int64_t lifetime_ms = plan_lifetime_s_ * 1000;
  VGM_ASSIGN_OR_RETURN(
      GroundPlan plan,
      store_->Approve(r, [&](uint64_t sequence, const std::string& id) -> StatusOr<std::string> {
        v1::PlanBody body = command;
        body.set_sequence(sequence);
        body.set_sol(r.sol);
        body.set_expires_unix_ms(UnixMs() + lifetime_ms);
        body.set_plan_id(id);
        body.set_approved_by(user.name);
        return SignPlan(body, key_).SerializeAsString();
      }));
  Uplink(plan);
  VGM_ASSIGN_OR_RETURN(auto stored, store_->FindPlan(plan.sequence));
  VGM_CHECK(stored.has_value());
  return *stored;
}

StatusOr<GroundPlan> Planner::Approve(const GroundUser& user, int64_t proposal_id, int64_t sol,
                                      const std::string& reason) {
  VGM_ASSIGN_OR_RETURN(const auto proposal, store_->FindProposal(proposal_id));
  if (!proposal) return InvalidInput("no proposal " + std::to_string(proposal_id));
  v1::PlanBody command;
  for (int i = 0; i < proposal->q.size(); ++i) {
    command.mutable_move()->mutable_target()->add_q_rad(proposal->q[i]);
  }
  command.mutable_move()->set_capture(true);  // the downlinked pair measures what was achieved
  ApprovalRequest request;
  request.proposal_id = proposal_id;
  request.reason = reason;
  request.sol = sol;
  request.kind = "move";
  request.poses = 1;
  return ApprovePlan(user, request, command);
}

StatusOr<GroundPlan> Planner::ApproveCalibration(const GroundUser& user, int64_t sol,
                                                 const std::string& reason) {
  v1::PlanBody command;
  for (const Eigen::VectorXd& q : calibration_) {
    v1::JointVector* pose = command.mutable_sweep()->add_poses();
    for (int i = 0; i < q.size(); ++i) pose->add_q_rad(q[i]);
  }
  ApprovalRequest request;
  request.reason = reason;
  request.sol = sol;
  request.kind = "calibration";
  request.poses = static_cast<int>(calibration_.size());
  return ApprovePlan(user, request, command);
}

Status Planner::Reject(const GroundUser& user, int64_t proposal_id, const std::string& reason) {
  if (reason.empty()) return InvalidInput("reason: a rejection needs a reason");
  return store_->Reject(proposal_id, user.name, reason);
}

void Planner::Uplink(const GroundPlan& plan) {
  // The approving call and the background sync may both try a fresh plan: one uplinks it, the
  // other finds it no longer "signed" (a second uplink would come back as a replay).
  std::lock_guard uplink_lock(uplink_mutex_);
  const auto current = store_->FindPlan(plan.sequence);
  if (!current.ok() || !current->has_value() || (*current)->state != PlanState::kSigned) return;
  v1::SignedPlan signed_plan;
  VGM_CHECK(signed_plan.ParseFromString(plan.signed_plan));  // the ground's own bytes
  const StatusOr<v1::UplinkReply> sent = link_->Uplink(signed_plan);
  if (!sent.ok()) {
    // Stays "signed": the next sync uplinks it again.
    watch_->NoteError("uplink of " + plan.plan_id + ": " + sent.status().message());
    return;
  }
  const v1::UplinkReply& reply = *sent;
  StatusOr<PlanState> state = rpc::FromWire(reply.plan());
  // The rover already holds it (an earlier uplink whose reply was lost): its outcome comes
  // down with the downlink.
  if (reply.refusal() == v1::UPLINK_REFUSAL_REPLAY) state = PlanState::kUplinked;
  if (!state.ok()) {
    watch_->NoteError("uplink of " + plan.plan_id + ": " + state.status().message());
    return;
  }
  const Status stored = store_->UpdatePlanState(plan.sequence, *state, reply.plan().reason());
  if (!stored.ok()) std::cerr << "vgm-groundd: " << stored.message() << std::endl;
}

Status Planner::UplinkPending() {
  VGM_ASSIGN_OR_RETURN(const std::vector<GroundPlan> plans, store_->Plans());
  for (const GroundPlan& plan : plans) {
    if (plan.state == PlanState::kSigned) Uplink(plan);
  }
  return Status::Ok();
}

}  // namespace vgm

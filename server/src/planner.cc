#include "vgm/server/planner.h"

#include <algorithm>
#include <iostream>

#include "vgm/common/clock.h"
#include "vgm/common/display_text.h"
#include "vgm/rpc/plan_state_wire.h"

namespace vgm {

std::optional<std::string> WhyStale(const StoredProposal& proposal, int64_t current_model_id,
                                    int current_online_samples) {
  if (current_model_id != proposal.model_id) {
    return "came from " + proposal.algorithm + " model " + std::to_string(proposal.model_id) +
           "; the models were refit since (now model " + std::to_string(current_model_id) + ")";
  }
  if (current_online_samples != proposal.online_samples) {
    return "used " + std::to_string(proposal.online_samples) +
           " observed poses of its target, there are " + std::to_string(current_online_samples) +
           " now";
  }
  return std::nullopt;
}

Status CheckApproval(const ApprovalFacts& facts, int64_t sol) {
  if (facts.proposal_id != 0) {
    const std::string name = "proposal " + std::to_string(facts.proposal_id);
    if (!facts.proposal) return NotFound("no " + name);
    const StoredProposal& p = *facts.proposal;
    if (p.status != "open") return Conflict(name + " is already " + p.status);
    if (p.q.size() == 0) return Conflict(name + " has no joint command: " + p.note);
    if (auto stale = WhyStale(p, facts.current_model_id, facts.observed_poses)) {
      return Conflict("stale: " + name + " " + *stale + ": propose again");
    }
  }
  if (facts.sol_holder) {
    return Conflict("sol " + std::to_string(sol) + " already has plan " +
                    facts.sol_holder->plan_id + " approved by " + facts.sol_holder->approved_by);
  }
  return Status::Ok();
}

Eigen::VectorXd ApproachFrom(const GroundReading& last, const Eigen::VectorXd& q) {
  if (last.q_measured.size() != q.size()) return {};
  Eigen::VectorXd side = (q - last.q_measured).array().sign().matrix();
  for (int j = 0; j < side.size(); ++j) {
    if (side[j] == 0) side[j] = last.approach.size() == side.size() ? last.approach[j] : 0.0;
  }
  return side;
}

Planner::Planner(DownlinkRepository* downlink, ObservationRepository* observations,
                 TargetRepository* targets, PlanRepository* plans, const ModelBank* bank,
                 RoverLink* link, RoverWatch* watch, SecretKey key,
                 std::vector<Eigen::VectorXd> calibration, PlanPolicy policy)
    : downlink_(downlink),
      observations_(observations),
      targets_(targets),
      plans_(plans),
      bank_(bank),
      link_(link),
      watch_(watch),
      key_(key),
      calibration_(std::move(calibration)),
      policy_(std::move(policy)) {}

StatusOr<std::vector<StoredProposal>> Planner::Propose(const GroundUser& user, int64_t target_id) {
  VGM_ASSIGN_OR_RETURN(const auto target, targets_->FindTarget(target_id));
  if (!target) return NotFound("no target " + std::to_string(target_id));
  VGM_ASSIGN_OR_RETURN(const std::vector<StoredSample> observed, observations_->Samples(target_id));
  const std::vector<Sample> online = SamplesOf(observed);
  // The move starts where the arm was last seen: from there each joint is driven one way, and a
  // model with backlash aims its command for that side.
  VGM_ASSIGN_OR_RETURN(const std::optional<GroundReading> last, downlink_->LastReading());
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
      // A model with backlash aims for the sides the move takes from the last reading, and the
      // approved move asks the rover to end from them (an arm moved in between would otherwise
      // come in from elsewhere).
      if (last && proposal->backlash_rad.size() == p.q.size()) {
        p.approach = ApproachFrom(*last, p.q);
        p.q = proposal->CommandApproaching(p.approach);
      }
      p.predicted_residual_mm = proposal->predicted_residual_mm;
      p.predicted = proposal->predicted;
    } else {
      p.note = proposal.status().message();
    }
    proposals.push_back(std::move(p));
  }
  VGM_ASSIGN_OR_RETURN(const std::vector<int64_t> ids,
                       targets_->InsertProposals(proposals, user.name));
  for (size_t i = 0; i < ids.size(); ++i) proposals[i].id = ids[i];
  return proposals;
}

StatusOr<GroundPlan> Planner::ApprovePlan(const GroundUser& user, const Approval& approval,
                                          const CommandFor& command) {
  watch_->Refresh(*link_);
  const RoverView view = watch_->view();
  if (view.reachable && approval.sol < view.sol) {
    return InvalidInput("sol " + std::to_string(approval.sol) +
                        " has passed: the rover is in sol " + std::to_string(view.sol));
  }
  // The window counts from the rover's sol as last heard, here or before a restart (0 when
  // it was never heard from).
  int64_t rover_sol = view.sol;
  if (view.reachable) {
    VGM_RETURN_IF_ERROR(downlink_->NoteRoverSol(view.sol));
  } else {
    VGM_ASSIGN_OR_RETURN(const std::optional<int64_t> heard, downlink_->LastRoverSol());
    rover_sol = std::max(rover_sol, heard.value_or(0));
  }
  if (approval.sol < 0 || approval.sol - rover_sol > policy_.approval_window_sols) {
    return InvalidInput("sol " + std::to_string(approval.sol) +
                        " is beyond the approval window: "
                        "the rover's last known sol is " +
                        std::to_string(rover_sol) + " and approvals reach " +
                        std::to_string(policy_.approval_window_sols) +
                        " sols ahead (approval_window_sols)");
  }
  VGM_RETURN_IF_ERROR(CheckDisplayText("reason", approval.reason, 1, kMaxReasonChars));
  const int64_t lifetime_ms = policy_.plan_lifetime_s * 1000;
  auto decide = [&](const ApprovalFacts& facts) -> StatusOr<GroundPlan> {
    VGM_RETURN_IF_ERROR(CheckApproval(facts, approval.sol));
    v1::PlanBody body = command(facts);
    GroundPlan plan;
    // Above every plan the ground has signed and every sequence the rover has received.
    plan.sequence = std::max(facts.highest_sequence, view.highest_sequence) + 1;
    plan.sol = approval.sol;
    plan.plan_id = "sol" + std::to_string(approval.sol) + "-" + approval.kind + "-" +
                   std::to_string(plan.sequence);
    plan.kind = approval.kind;
    plan.proposal_id = approval.proposal_id;
    plan.target_id = facts.proposal ? facts.proposal->target_id : 0;
    plan.approved_by = user.name;
    plan.reason = approval.reason;
    plan.state = PlanState::kSigned;
    plan.poses = body.has_sweep() ? body.sweep().poses_size() : 1;
    body.set_sequence(plan.sequence);
    body.set_sol(plan.sol);
    body.set_expires_unix_ms(UnixMs() + lifetime_ms);
    body.set_plan_id(plan.plan_id);
    body.set_approved_by(user.name);
    body.set_rover_id(policy_.rover_id);
    plan.signed_plan = SignPlan(body, key_).SerializeAsString();
    return plan;
  };
  VGM_ASSIGN_OR_RETURN(GroundPlan plan,
                       plans_->Approve(approval.proposal_id, approval.sol, decide));
  Uplink(plan);
  VGM_ASSIGN_OR_RETURN(auto stored, plans_->FindPlan(plan.sequence));
  VGM_CHECK(stored.has_value());
  return *stored;
}

StatusOr<GroundPlan> Planner::Approve(const GroundUser& user, int64_t proposal_id, int64_t sol,
                                      const std::string& reason) {
  if (proposal_id == 0) return InvalidInput("proposal_id: 0 names no proposal");
  return ApprovePlan(user, {proposal_id, sol, reason, "move"}, [](const ApprovalFacts& facts) {
    v1::PlanBody command;
    const Eigen::VectorXd& q = facts.proposal->q;
    for (int i = 0; i < q.size(); ++i) command.mutable_move()->mutable_target()->add_q_rad(q[i]);
    const Eigen::VectorXd& side = facts.proposal->approach;
    for (int i = 0; i < side.size(); ++i) {
      command.mutable_move()->add_approach(static_cast<int32_t>(side[i]));
    }
    command.mutable_move()->set_capture(true);  // the downlinked pair measures what was achieved
    return command;
  });
}

StatusOr<GroundPlan> Planner::ApproveCalibration(const GroundUser& user, int64_t sol,
                                                 const std::string& reason) {
  return ApprovePlan(user, {0, sol, reason, "calibration"}, [this](const ApprovalFacts&) {
    v1::PlanBody command;
    for (const Eigen::VectorXd& q : calibration_) {
      v1::JointVector* pose = command.mutable_sweep()->add_poses();
      for (int i = 0; i < q.size(); ++i) pose->add_q_rad(q[i]);
    }
    return command;
  });
}

Status Planner::Reject(const GroundUser& user, int64_t proposal_id, const std::string& reason) {
  VGM_RETURN_IF_ERROR(CheckDisplayText("reason", reason, 1, kMaxReasonChars));
  return plans_->Reject(proposal_id, user.name, reason);
}

StatusOr<GroundPlan> Planner::Withdraw(const GroundUser& user, uint64_t sequence,
                                       const std::string& reason) {
  VGM_RETURN_IF_ERROR(CheckDisplayText("reason", reason, 1, kMaxReasonChars));
  {
    std::lock_guard uplink_lock(uplink_mutex_);
    VGM_RETURN_IF_ERROR(
        plans_->WithdrawPlan(sequence, user.name, "withdrawn by " + user.name + ": " + reason));
  }
  VGM_ASSIGN_OR_RETURN(auto stored, plans_->FindPlan(sequence));
  VGM_CHECK(stored.has_value());
  return *stored;
}

void Planner::Uplink(const GroundPlan& plan) {
  // The approving call and the background sync may both try a fresh plan: one uplinks it, the
  // other finds it no longer "signed" (a second uplink would come back as a replay).
  std::lock_guard uplink_lock(uplink_mutex_);
  const auto current = plans_->FindPlan(plan.sequence);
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
  const Status stored = plans_->UpdatePlanState(plan.sequence, *state, reply.plan().reason());
  if (!stored.ok()) std::cerr << "vgm-groundd: " << stored.message() << std::endl;
}

Status Planner::UplinkPending() {
  VGM_ASSIGN_OR_RETURN(const std::vector<GroundPlan> plans, plans_->Plans());
  for (const GroundPlan& plan : plans) {
    if (plan.state == PlanState::kSigned) Uplink(plan);
  }
  return Status::Ok();
}

}  // namespace vgm

// Planning: a proposal per algorithm for a target (online when the target has observed poses),
// a planner's approval turned into a signed plan for a sol (the store checks staleness and the
// sol in one transaction), rejections, and the uplink of every signed plan not yet acknowledged.
#pragma once

#include <functional>
#include <mutex>
#include <optional>
#include <vector>

#include "vgm/plan/plan_signing.h"
#include "vgm/server/config.h"
#include "vgm/server/model_bank.h"
#include "vgm/server/rover_link.h"
#include "vgm/storage/ground_repositories.h"

namespace vgm {

// The one staleness rule: why a proposal may no longer be approved, or nothing while it may. It
// is stale once its algorithm's newest model is another (`current_model_id`, 0 for none) or its
// target has gained observed poses (`current_online_samples`): the command came from data that
// has been superseded.
std::optional<std::string> WhyStale(const StoredProposal& proposal, int64_t current_model_id,
                                    int current_online_samples);

// The approval rules, on the facts read in the approval's transaction: the proposal exists, is
// open, has a joint command and is not stale; no live plan holds the sol. kConflict (or
// kInvalidInput for a proposal that does not exist) naming what stood in the way.
Status CheckApproval(const ApprovalFacts& facts, int64_t sol);

// The side a move to q from the arm's last reading drives each joint toward (+1, -1): a joint the
// move leaves where it is keeps the side the reading reports (0 when it reports none). Empty
// when the reading is of another arm.
Eigen::VectorXd ApproachFrom(const GroundReading& last, const Eigen::VectorXd& q);

// A decision's reason: enough for the audit and the timeline, small enough that a list of them
// stays far below a message's limit.
constexpr size_t kMaxReasonChars = 500;

// What every plan the planner signs carries and may ask for.
struct PlanPolicy {
  int64_t plan_lifetime_s = 2 * 88775;  // a signed plan expires this long after approval
  int64_t approval_window_sols = 2;     // the rover's sol or one of the next this many
  std::string rover_id;                 // the one rover the plan is for (PlanBody.rover_id)
};

class Planner {
 public:
  Planner(DownlinkRepository* downlink, ObservationRepository* observations,
          TargetRepository* targets, PlanRepository* plans, const ModelBank* bank, RoverLink* link,
          RoverWatch* watch, SecretKey key, std::vector<Eigen::VectorXd> calibration,
          PlanPolicy policy);

  StatusOr<std::vector<StoredProposal>> Propose(const GroundUser& user, int64_t target_id);
  StatusOr<GroundPlan> Approve(const GroundUser& user, int64_t proposal_id, int64_t sol,
                               const std::string& reason);
  StatusOr<GroundPlan> ApproveCalibration(const GroundUser& user, int64_t sol,
                                          const std::string& reason);
  Status Reject(const GroundUser& user, int64_t proposal_id, const std::string& reason);
  // Withdraws an approved plan the rover has not received (still "signed", while the rover is
  // out of contact, say): it will never be uplinked and its sol is free for another approval.
  // Serialised with the uplink, so a plan is either sent or withdrawn, never both. The rover
  // cannot run it: its bytes never leave ground.db, and every later plan has a higher sequence,
  // below which the rover refuses any (out of order).
  StatusOr<GroundPlan> Withdraw(const GroundUser& user, uint64_t sequence,
                                const std::string& reason);
  // Uplinks every plan still only signed (a lost reply, an unreachable rover).
  Status UplinkPending();

 private:
  struct Approval {
    int64_t proposal_id = 0;  // 0: a calibration sweep
    int64_t sol = 0;
    std::string reason;
    std::string kind;  // move, calibration
  };
  // The command to sign, from the facts the approval was decided on.
  using CommandFor = std::function<v1::PlanBody(const ApprovalFacts&)>;
  StatusOr<GroundPlan> ApprovePlan(const GroundUser& user, const Approval& approval,
                                   const CommandFor& command);
  void Uplink(const GroundPlan& plan);

  DownlinkRepository* downlink_;
  ObservationRepository* observations_;
  TargetRepository* targets_;
  PlanRepository* plans_;
  const ModelBank* bank_;
  RoverLink* link_;
  RoverWatch* watch_;
  const SecretKey key_;
  const std::vector<Eigen::VectorXd> calibration_;
  const PlanPolicy policy_;
  std::mutex uplink_mutex_;  // one uplink at a time
};

}  // namespace vgm

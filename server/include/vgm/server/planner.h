// Planning: a proposal per algorithm for a target (online when the target has observed poses),
// a planner's approval turned into a signed plan for a sol (the store checks staleness and the
// sol in one transaction), rejections, and the uplink of every signed plan not yet acknowledged.
#pragma once

#include <mutex>
#include <vector>

#include "vgm/plan/plan_signing.h"
#include "vgm/server/config.h"
#include "vgm/server/model_bank.h"
#include "vgm/server/rover_link.h"
#include "vgm/storage/ground_store.h"

namespace vgm {

class Planner {
 public:
  Planner(GroundStore* store, const ModelBank* bank, RoverLink* link, RoverWatch* watch,
          SecretKey key, std::vector<Eigen::VectorXd> calibration, int64_t plan_lifetime_s);

  StatusOr<std::vector<StoredProposal>> Propose(const GroundUser& user, int64_t target_id);
  StatusOr<GroundPlan> Approve(const GroundUser& user, int64_t proposal_id, int64_t sol,
                               const std::string& reason);
  StatusOr<GroundPlan> ApproveCalibration(const GroundUser& user, int64_t sol,
                                          const std::string& reason);
  Status Reject(const GroundUser& user, int64_t proposal_id, const std::string& reason);
  // Uplinks every plan still only signed (a lost reply, an unreachable rover).
  Status UplinkPending();

 private:
  StatusOr<GroundPlan> ApprovePlan(const GroundUser& user, const ApprovalRequest& request,
                                   const v1::PlanBody& command);
  void Uplink(const GroundPlan& plan);

  GroundStore* store_;
  const ModelBank* bank_;
  RoverLink* link_;
  RoverWatch* watch_;
  const SecretKey key_;
  const std::vector<Eigen::VectorXd> calibration_;
  const int64_t plan_lifetime_s_;
  std::mutex uplink_mutex_;  // one uplink at a time
};

}  // namespace vgm

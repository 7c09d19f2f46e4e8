// The ground's database seen by job: one interface per kind of record, so that each part of the
// ground server depends only on the tables it uses and can be tested with a fake of them. One
// GroundStore (ground_store.h) holds the connection and hands out all six.
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "vgm/storage/ground_records.h"

namespace vgm {

// What the rover sent: images, joint readings and plan outcomes, with the downlink's cursor.
class DownlinkRepository {
 public:
  virtual ~DownlinkRepository() = default;
  // The records and the new cursor in one transaction; records already stored (same plan, pose
  // and camera) are ignored, outcomes update their plan's state.
  virtual Status StoreDownlink(const DownlinkBatch& batch) = 0;
  virtual StatusOr<uint64_t> DownlinkCursor() = 0;
  // The rover's sol as last heard (kept across restarts: approvals are checked against it while
  // the rover is out of contact).
  virtual Status NoteRoverSol(int64_t sol) = 0;
  virtual StatusOr<std::optional<int64_t>> LastRoverSol() = 0;
  // The newest joint reading: where the arm was last seen (the next move starts there).
  virtual StatusOr<std::optional<GroundReading>> LastReading() = 0;
};

// What the ground made of the images: detections, samples and correction vectors, and the
// images themselves as the views list them.
class ObservationRepository {
 public:
  virtual ~ObservationRepository() = default;
  // The oldest `limit` of them, with their images (a page: a backlog is not held at once).
  virtual StatusOr<std::vector<PoseToObserve>> PosesToObserve(int limit) = 0;
  virtual Status StoreObservation(const Observation& observation) = 0;
  virtual StatusOr<std::optional<GroundImage>> FindImage(uint64_t plan_sequence, int pose_index,
                                                         const std::string& camera) = 0;
  // A page of image records (no bytes) by id; plan_sequence 0: any plan.
  virtual StatusOr<std::vector<GroundImageInfo>> ListImages(const PageRequest& page,
                                                            uint64_t plan_sequence) = 0;
  // The newest pose with both images accepted.
  virtual StatusOr<std::optional<std::pair<uint64_t, int>>> NewestPair() = 0;
  virtual StatusOr<std::vector<StoredSample>> Samples(int64_t target_id) = 0;
  virtual StatusOr<std::optional<StoredSample>> SampleOf(uint64_t plan_sequence,
                                                         int pose_index) = 0;
  virtual StatusOr<int> CorrectionVectorCount() = 0;
  virtual StatusOr<PlanProgress> Progress(uint64_t plan_sequence) = 0;
  virtual StatusOr<GroundCounts> Counts() = 0;
};

// The fitted models, with their files and fit reports.
class ModelRepository {
 public:
  virtual ~ModelRepository() = default;
  virtual StatusOr<int64_t> InsertModel(const StoredModel& model, const std::string& user) = 0;
  // The newest model of each algorithm.
  virtual StatusOr<std::map<std::string, StoredModel>> CurrentModels() = 0;
};

// The science team's targets and the proposals computed for them.
class TargetRepository {
 public:
  virtual ~TargetRepository() = default;
  // kConflict when the name is taken.
  virtual StatusOr<int64_t> InsertTarget(const GroundTarget& target) = 0;
  virtual StatusOr<std::vector<GroundTarget>> Targets() = 0;
  virtual StatusOr<std::vector<GroundTarget>> TargetsPage(const PageRequest& page) = 0;  // by id
  virtual StatusOr<int64_t> TargetCount() = 0;
  virtual StatusOr<std::optional<GroundTarget>> FindTarget(int64_t id) = 0;
  virtual StatusOr<std::vector<int64_t>> InsertProposals(
      const std::vector<StoredProposal>& proposals, const std::string& user) = 0;
  virtual StatusOr<std::vector<StoredProposal>> ProposalsPage(int64_t target_id,
                                                              const PageRequest& page) = 0;
  virtual StatusOr<int64_t> ProposalCount(int64_t target_id) = 0;  // 0: all
  virtual StatusOr<std::optional<StoredProposal>> FindProposal(int64_t id) = 0;
};

// The planners' decisions and the signed plans they made.
class PlanRepository {
 public:
  virtual ~PlanRepository() = default;
  // A target's decisions on the proposals with ids in [first_proposal, last_proposal], by id.
  virtual StatusOr<std::vector<StoredDecision>> Decisions(int64_t target_id, int64_t first_proposal,
                                                          int64_t last_proposal) = 0;
  // A rejection with its reason; kConflict when the proposal was already decided.
  virtual Status Reject(int64_t proposal_id, const std::string& user,
                        const std::string& reason) = 0;
  // In one transaction: reads the facts for the proposal (0: none) and the sol, asks `decide`,
  // and stores the plan it returns with the proposal marked approved, the decision and an audit
  // row; a refusal from `decide` stores nothing. The database keeps its own guard: one live
  // plan per sol, unique sequences.
  virtual StatusOr<GroundPlan> Approve(int64_t proposal_id, int64_t sol,
                                       const ApprovalDecision& decide) = 0;
  // A plan still "signed" (never acknowledged by the rover) becomes "rejected" with `why`, and
  // the audit records who withdrew it, in one transaction; kConflict naming its state when it
  // has gone further, kNotFound when there is no such plan.
  virtual Status WithdrawPlan(uint64_t sequence, const std::string& user,
                              const std::string& why) = 0;
  virtual Status UpdatePlanState(uint64_t sequence, PlanState state,
                                 const std::string& rover_reason) = 0;
  virtual StatusOr<std::vector<GroundPlan>> Plans() = 0;                             // by sol
  virtual StatusOr<std::vector<GroundPlan>> PlansPage(const PageRequest& page) = 0;  // by sequence
  virtual StatusOr<int64_t> PlanCount() = 0;
  // A target's plans of the proposals with ids in [first_proposal, last_proposal], by sol.
  virtual StatusOr<std::vector<GroundPlan>> TargetPlans(int64_t target_id, int64_t first_proposal,
                                                        int64_t last_proposal) = 0;
  virtual StatusOr<std::optional<GroundPlan>> FindPlan(uint64_t sequence) = 0;
};

// The append-only log of who did what.
class AuditRepository {
 public:
  virtual ~AuditRepository() = default;
  virtual Status Audit(const std::string& user, const std::string& action,
                       const std::string& detail) = 0;
  virtual StatusOr<std::vector<AuditRecord>> AuditPage(const PageRequest& page) = 0;  // by id
};

}  // namespace vgm

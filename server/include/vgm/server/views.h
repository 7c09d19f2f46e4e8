// What people read: the timeline (each plan with its prediction and, after the downlink, what it
// achieved), targets, proposals, decisions, counts and the audit log. Read-only.
#pragma once

#include "vgm/io/dataset.h"
#include "vgm/server/model_bank.h"
#include "vgm/server/rover_link.h"
#include "vgm/storage/ground_repositories.h"

namespace vgm {

struct PlanView {
  GroundPlan plan;
  std::string algorithm;
  double predicted_residual_mm = -1;
  double achieved_px = -1;  // mean image distance of the detected fiducial from the target
  double achieved_mm = -1;  // their triangulated distance (nominal cameras)
  // The proposal's predicted image distance: the mean over both cameras of the predicted
  // fiducial's RMS pixel spread, comparable with achieved_px (-1: no prediction).
  double predicted_px = -1;
  PlanProgress progress;
};

// A PNG's size and bit depth from its first 33 bytes (signature and IHDR); nullopt when they are
// not a PNG's.
struct PngSize {
  int width = 0, height = 0, bit_depth = 0;
};
std::optional<PngSize> ReadPngSize(const std::string& head);

class Views {
 public:
  Views(DownlinkRepository* downlink, ObservationRepository* observations,
        TargetRepository* targets, PlanRepository* plans, AuditRepository* audit,
        NominalSystem nominal, const ModelBank* bank, const RoverWatch* watch);

  StatusOr<PlanView> View(const GroundPlan& plan);
  // Every list is read in pages (limit 1..kMaxPage), so that no reply grows with the mission;
  // a page beyond the limit is refused, not cut.
  static constexpr int kMaxPage = 1000;
  // INVALID_INPUT naming the limit or the key when a page request is out of bounds.
  static Status CheckPage(const PageRequest& page, int max_page = kMaxPage);
  // A page of the plans by sequence, each with what it achieved; and how many there are.
  StatusOr<std::vector<PlanView>> Timeline(const PageRequest& page);
  StatusOr<int64_t> PlanCount();
  // A page of one target's proposals, with their decisions and plans (by sol), and how many
  // proposals the target has.
  struct HistoryPage {
    std::vector<StoredProposal> proposals;
    std::vector<StoredDecision> decisions;
    std::vector<PlanView> plans;
    int64_t total = 0;
  };
  // The history page is smaller than the other lists' (each proposal brings its decision's and
  // plan's texts), so that a reply stays far below gRPC's message limit.
  static constexpr int kMaxHistoryPage = 200;
  StatusOr<HistoryPage> TargetHistory(int64_t target_id, const PageRequest& page);
  StatusOr<std::vector<GroundTarget>> Targets(const PageRequest& page);
  StatusOr<int64_t> TargetCount();
  StatusOr<std::optional<GroundTarget>> FindTarget(int64_t id);
  StatusOr<std::vector<StoredProposal>> Proposals(int64_t target_id, const PageRequest& page);
  StatusOr<std::optional<StoredProposal>> FindProposal(int64_t id);
  // How many observed poses a target has now (a proposal that used fewer is stale).
  StatusOr<int> ObservedPoses(int64_t target_id);
  StatusOr<GroundCounts> Counts();
  StatusOr<uint64_t> DownlinkCursor();
  StatusOr<std::vector<AuditRecord>> Audit(const PageRequest& page);
  // A page of image records (plan_sequence 0: every plan's), and one image with its bytes.
  StatusOr<std::vector<GroundImageInfo>> Images(const PageRequest& page, uint64_t plan_sequence);
  StatusOr<std::optional<GroundImage>> Image(uint64_t plan_sequence, int pose_index,
                                             const std::string& camera);
  std::vector<StoredModel> Models() const { return bank_->Rows(); }
  // The current model of each configured algorithm (or of one: NOT_FOUND when it is not
  // configured or has no model yet), with the samples it was fit on.
  StatusOr<std::vector<std::shared_ptr<const FittedModel>>> FittedModels(
      const std::string& algorithm) const;
  RoverView Rover() const { return watch_->view(); }

 private:
  DownlinkRepository* downlink_;
  ObservationRepository* observations_;
  TargetRepository* targets_;
  PlanRepository* plans_;
  AuditRepository* audit_;
  const NominalSystem nominal_;
  const ModelBank* bank_;
  const RoverWatch* watch_;
};

}  // namespace vgm

#include "vgm/server/views.h"

#include <algorithm>
#include <cmath>

#include "vgm/stereo/triangulate.h"

namespace vgm {

Status Views::CheckPage(const PageRequest& page, int max_page) {
  if (page.limit < 1 || page.limit > max_page) {
    return InvalidInput("limit: " + std::to_string(page.limit) + " is not in 1.." +
                        std::to_string(max_page));
  }
  if (page.after < 0) return InvalidInput("after: " + std::to_string(page.after) + " is negative");
  return Status::Ok();
}

Views::Views(DownlinkRepository* downlink, ObservationRepository* observations,
             TargetRepository* targets, PlanRepository* plans, AuditRepository* audit,
             NominalSystem nominal, const ModelBank* bank, const RoverWatch* watch)
    : downlink_(downlink),
      observations_(observations),
      targets_(targets),
      plans_(plans),
      audit_(audit),
      nominal_(std::move(nominal)),
      bank_(bank),
      watch_(watch) {}

StatusOr<PlanView> Views::View(const GroundPlan& plan) {
  PlanView view;
  view.plan = plan;
  view.plan.signed_plan.clear();
  if (plan.kind == "calibration") view.algorithm = "calibration";
  if (plan.proposal_id != 0) {
    VGM_ASSIGN_OR_RETURN(const auto proposal, targets_->FindProposal(plan.proposal_id));
    if (proposal) {
      view.algorithm = proposal->algorithm;
      view.predicted_residual_mm = proposal->predicted_residual_mm;
      if (proposal->predicted) {
        view.predicted_px =
            0.5 * (std::sqrt(std::max(proposal->predicted->left.covariance_px2.trace(), 0.0)) +
                   std::sqrt(std::max(proposal->predicted->right.covariance_px2.trace(), 0.0)));
      }
    }
  }
  VGM_ASSIGN_OR_RETURN(view.progress, observations_->Progress(plan.sequence));
  if (plan.kind != "move" || plan.target_id == 0) return view;
  VGM_ASSIGN_OR_RETURN(const auto target, targets_->FindTarget(plan.target_id));
  VGM_ASSIGN_OR_RETURN(const auto sample, observations_->SampleOf(plan.sequence, 0));
  if (!target || !sample) return view;
  view.achieved_px = 0.5 * ((sample->sample.uv_left - target->uv_left).norm() +
                            (sample->sample.uv_right - target->uv_right).norm());
  auto achieved = Triangulate(nominal_.left, nominal_.right, sample->sample.uv_left,
                              sample->sample.uv_right, 0.0);  // the point only
  if (achieved.ok()) view.achieved_mm = 1000.0 * (achieved->p_Rover - target->p_Rover).norm();
  return view;
}

StatusOr<std::vector<PlanView>> Views::Timeline(const PageRequest& page) {
  VGM_RETURN_IF_ERROR(CheckPage(page));
  VGM_ASSIGN_OR_RETURN(const std::vector<GroundPlan> plans, plans_->PlansPage(page));
  std::vector<PlanView> views;
  for (const GroundPlan& plan : plans) {
    VGM_ASSIGN_OR_RETURN(PlanView view, View(plan));
    views.push_back(std::move(view));
  }
  return views;
}

StatusOr<int64_t> Views::PlanCount() { return plans_->PlanCount(); }

StatusOr<Views::HistoryPage> Views::TargetHistory(int64_t target_id, const PageRequest& page) {
  VGM_RETURN_IF_ERROR(CheckPage(page, kMaxHistoryPage));
  HistoryPage history;
  VGM_ASSIGN_OR_RETURN(history.proposals, targets_->ProposalsPage(target_id, page));
  VGM_ASSIGN_OR_RETURN(history.total, targets_->ProposalCount(target_id));
  if (history.proposals.empty()) return history;
  // Proposal ids are the page's key: its decisions and plans are those in its id range.
  const int64_t first = history.proposals.front().id, last = history.proposals.back().id;
  VGM_ASSIGN_OR_RETURN(history.decisions, plans_->Decisions(target_id, first, last));
  VGM_ASSIGN_OR_RETURN(const std::vector<GroundPlan> plans,
                       plans_->TargetPlans(target_id, first, last));
  for (const GroundPlan& plan : plans) {
    VGM_ASSIGN_OR_RETURN(PlanView view, View(plan));
    history.plans.push_back(std::move(view));
  }
  return history;
}

StatusOr<std::vector<GroundTarget>> Views::Targets(const PageRequest& page) {
  VGM_RETURN_IF_ERROR(CheckPage(page));
  return targets_->TargetsPage(page);
}

StatusOr<int64_t> Views::TargetCount() { return targets_->TargetCount(); }

StatusOr<std::optional<GroundTarget>> Views::FindTarget(int64_t id) {
  return targets_->FindTarget(id);
}
StatusOr<std::vector<StoredProposal>> Views::Proposals(int64_t target_id, const PageRequest& page) {
  VGM_RETURN_IF_ERROR(CheckPage(page));
  return targets_->ProposalsPage(target_id, page);
}
StatusOr<std::optional<StoredProposal>> Views::FindProposal(int64_t id) {
  return targets_->FindProposal(id);
}
StatusOr<int> Views::ObservedPoses(int64_t target_id) {
  VGM_ASSIGN_OR_RETURN(const std::vector<StoredSample> samples, observations_->Samples(target_id));
  return static_cast<int>(samples.size());
}
StatusOr<GroundCounts> Views::Counts() { return observations_->Counts(); }
StatusOr<uint64_t> Views::DownlinkCursor() { return downlink_->DownlinkCursor(); }
StatusOr<std::vector<AuditRecord>> Views::Audit(const PageRequest& page) {
  VGM_RETURN_IF_ERROR(CheckPage(page));
  return audit_->AuditPage(page);
}

std::optional<PngSize> ReadPngSize(const std::string& head) {
  static constexpr unsigned char kSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  if (head.size() < 33 || head.compare(0, 8, reinterpret_cast<const char*>(kSignature), 8) != 0 ||
      head.compare(12, 4, "IHDR") != 0) {
    return std::nullopt;
  }
  const auto be32 = [&](size_t at) {
    uint32_t x = 0;
    for (size_t k = 0; k < 4; ++k) x = (x << 8) | static_cast<unsigned char>(head[at + k]);
    return x;
  };
  const uint32_t width = be32(16), height = be32(20);
  if (width == 0 || height == 0 || width > (1u << 24) || height > (1u << 24)) return std::nullopt;
  return PngSize{static_cast<int>(width), static_cast<int>(height),
                 static_cast<unsigned char>(head[24])};
}

StatusOr<std::vector<GroundImageInfo>> Views::Images(const PageRequest& page,
                                                     uint64_t plan_sequence) {
  VGM_RETURN_IF_ERROR(CheckPage(page));
  return observations_->ListImages(page, plan_sequence);
}

StatusOr<std::optional<GroundImage>> Views::Image(uint64_t plan_sequence, int pose_index,
                                                  const std::string& camera) {
  if (camera != "left" && camera != "right") {
    return InvalidInput("camera: '" + camera + "' is not left or right");
  }
  return observations_->FindImage(plan_sequence, pose_index, camera);
}

StatusOr<std::vector<std::shared_ptr<const FittedModel>>> Views::FittedModels(
    const std::string& algorithm) const {
  const std::vector<std::string>& names = bank_->algorithms();
  if (!algorithm.empty() && std::find(names.begin(), names.end(), algorithm) == names.end()) {
    return NotFound("algorithm '" + algorithm + "' is not configured on this server");
  }
  std::vector<std::shared_ptr<const FittedModel>> out;
  for (const std::string& name : names) {
    if (!algorithm.empty() && name != algorithm) continue;
    if (auto model = bank_->Get(name)) out.push_back(std::move(model));
  }
  if (!algorithm.empty() && out.empty()) {
    return NotFound("algorithm '" + algorithm + "' has no model yet (no calibration samples)");
  }
  return out;
}

}  // namespace vgm

#include "vgm/server/observer.h"

#include "vgm/algorithms/algorithm.h"
#include "vgm/camera/projection.h"
#include "vgm/imaging/detect.h"
#include "vgm/imaging/image.h"
#include "vgm/stereo/correction_vector.h"

namespace vgm {

Observer::Observer(ObservationRepository* observations, NominalSystem nominal,
                   double search_radius_px, double sigma_px)
    : observations_(observations),
      nominal_(std::move(nominal)),
      search_radius_px_(search_radius_px),
      sigma_px_(sigma_px) {}

StatusOr<int> Observer::ObserveNew() {
  constexpr int kPage = 8;
  const DhChain chain(nominal_.arm);
  int observed = 0;
  while (true) {
    VGM_ASSIGN_OR_RETURN(const std::vector<PoseToObserve> poses,
                         observations_->PosesToObserve(kPage));
    for (const PoseToObserve& pose : poses) VGM_RETURN_IF_ERROR(ObservePose(chain, pose));
    observed += static_cast<int>(poses.size());
    if (poses.size() < kPage) return observed;
  }
}

Status Observer::ObservePose(const DhChain& chain, const PoseToObserve& pose) {
  Observation o;
  o.plan_sequence = pose.plan_sequence;
  o.pose_index = pose.pose_index;
  o.left.image_id = pose.left.id;
  o.right.image_id = pose.right.id;
  const Eigen::VectorXd& q = pose.reading.q_measured;
  const bool joints_ok = q.size() == nominal_.arm.NumJoints();
  const Eigen::Vector3d p_kin_Rover = joints_ok ? chain.ToolPosition(q) : Eigen::Vector3d::Zero();
  const GroundImage* images[2] = {&pose.left, &pose.right};
  const CameraModel* cameras[2] = {&nominal_.left, &nominal_.right};
  DetectionRecord* detections[2] = {&o.left, &o.right};
  for (int k = 0; k < 2; ++k) {
    DetectionRecord& d = *detections[k];
    if (!joints_ok) {
      d.reason = "the joint reading has " + std::to_string(q.size()) + " joints, the arm " +
                 std::to_string(nominal_.arm.NumJoints());
      continue;
    }
    if (!images[k]->ok) {
      d.reason = "image refused: " + images[k]->reason;
      continue;
    }
    auto image = DecodePng(images[k]->png, "downlinked image");
    auto predicted = ProjectToPixel(*cameras[k], p_kin_Rover);
    if (!image.ok() || !predicted.ok()) {
      d.reason = (!image.ok() ? image.status() : predicted.status()).message();
      continue;
    }
    auto found = DetectFiducial(*image, {*predicted, search_radius_px_});
    if (!found.ok()) {
      d.reason = found.status().message();
      continue;
    }
    d.found = true;
    d.uv = found->uv;
    d.confidence = found->confidence;
  }
  // Only the ground's own plans make samples: it knows what each pose was for.
  if (o.left.found && o.right.found && !pose.plan_kind.empty()) {
    StoredSample sample;
    sample.plan_sequence = pose.plan_sequence;
    sample.pose_index = pose.pose_index;
    sample.target_id = pose.plan_kind == "calibration" ? 0 : pose.target_id;
    // Which way the move drove each joint, as the rover reported it (empty: not reported).
    sample.sample = {q, o.left.uv, o.right.uv, pose.reading.approach};
    o.sample = sample;
    if (auto cv = MeasureCorrectionVector(nominal_, p_kin_Rover, o.left.uv, o.right.uv, sigma_px_);
        cv.ok()) {
      o.correction = *cv;
    }
  }
  return observations_->StoreObservation(o);
}

}  // namespace vgm

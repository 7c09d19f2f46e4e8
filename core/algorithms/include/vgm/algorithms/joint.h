// joint (vgm's own): one bundle adjustment of both cameras and the arm together, with a
// compliance term per joint for what no DH table holds: gravity droop, a deflection proportional
// to the gravity torque at the pose (as the MER arm software compensated it); and, when the
// samples record which way each joint was driven, a backlash per joint (the links lag the servos
// by it on the side of the approach). The gauge is fixed
// by holding the arm base at its nominal pose (the base and a rigid motion of both cameras are
// indistinguishable in the pixels); the priors pin what the data leave free (scale, E, ...).
#pragma once

#include "vgm/algorithms/algorithm.h"

namespace vgm {

class JointAlgorithm : public VgmAlgorithm {
 public:
  std::string Name() const override { return "joint"; }
  Status FitModel(const NominalSystem& nominal, const std::vector<Sample>& train,
                  const FitOptions& options) override;
  ModelFiles StandardFiles() const override;
  const std::vector<double>& compliance() const { return compliance_; }
  // rad per joint; empty when the training samples did not record their approach.
  const Eigen::VectorXd& backlash() const { return backlash_; }
  // The fitted arm's fiducial position, droop included.
  Eigen::Vector3d ModelToolPosition(const Eigen::VectorXd& q) const override;

 protected:
  StatusOr<Eigen::VectorXd> SolveArm(const Eigen::Vector3d& p_Rover,
                                     const Eigen::VectorXd& reference) const override;
  Eigen::Matrix3d ModelCovariance(const Proposal& proposal) const override;

 private:
  std::vector<double> compliance_;  // rad per metre of gravity lever, per joint
  // Of all fitted parameters: left camera (21), right camera (21), arm, compliance, backlash.
  Eigen::MatrixXd covariance_;
};

}  // namespace vgm

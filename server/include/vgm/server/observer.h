// Observation: runs the fiducial detector on each downlinked stereo pair not yet seen (searching
// around where the nominal kinematics put the fiducial), and for the ground's own plans turns a
// pair found in both images into a sample and a correction vector.
#pragma once

#include "vgm/io/dataset.h"
#include "vgm/storage/ground_repositories.h"

namespace vgm {

class Observer {
 public:
  // sigma_px: the detector's stated accuracy, for the correction vectors' covariance.
  Observer(ObservationRepository* observations, NominalSystem nominal, double search_radius_px,
           double sigma_px);
  // The number of poses observed.
  StatusOr<int> ObserveNew();

 private:
  Status ObservePose(const DhChain& chain, const PoseToObserve& pose);

  ObservationRepository* observations_;
  const NominalSystem nominal_;
  const double search_radius_px_;
  const double sigma_px_;
};

}  // namespace vgm

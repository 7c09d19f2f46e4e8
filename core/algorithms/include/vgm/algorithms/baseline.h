// Straightforward implementations of HIPS and DHTune, as someone would write them from the
// paper alone: plain least squares from the nominal models -- no priors, no robust loss, no
// residual scale, no cross-validated predictions -- with DHTune's mismatch measured where the
// paper measures it, in the workspace (the kinematics' fiducial against the stereo one). They
// are not offered to planners (neither is in CandidateAlgorithms): docs/results.md holds vgm's
// forms to being never worse than these.
#pragma once

#include "vgm/algorithms/algorithm.h"

namespace vgm {

// Each camera's model (every parameter its kind has) refit to the training pixels at the
// nominal arm's fiducial positions; used in T1.
class PlainHipsAlgorithm : public VgmAlgorithm {
 public:
  std::string Name() const override { return "hips-plain"; }
  Status FitModel(const NominalSystem& nominal, const std::vector<Sample>& train,
                  const FitOptions& options) override;
  ModelFiles StandardFiles() const override;

 protected:
  bool CalibratesPrediction() const override { return false; }
};

// Every joint's DH parameters (a, alpha, d, joint offset) and the tool point refit so that the
// arm's fiducial meets the nominal cameras' triangulated one (m); the base stays nominal (with
// the first joint free it is not observable apart). Used in T3.
class PlainDhTuneAlgorithm : public VgmAlgorithm {
 public:
  std::string Name() const override { return "dhtune-plain"; }
  Status FitModel(const NominalSystem& nominal, const std::vector<Sample>& train,
                  const FitOptions& options) override;
  ModelFiles StandardFiles() const override;

 protected:
  bool CalibratesPrediction() const override { return false; }
};

// "hips-plain", "dhtune-plain": the comparisons MakeAlgorithm also makes.
const std::vector<std::string>& BaselineAlgorithms();

}  // namespace vgm

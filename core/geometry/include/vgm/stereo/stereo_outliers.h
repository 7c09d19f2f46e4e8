// Pairs of detections the nominal stereo models cannot reconcile with the others: one view read
// falsely, by a scene that mimics the fiducial in that camera only.
//
// Frames, units, pixel convention and names: docs/conventions.md.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "vgm/common/status.h"
#include "vgm/io/dataset.h"

namespace vgm {

// The samples whose two detections the nominal stereo models reconcile far worse than the
// others' (index into `samples`, and why). A pair's disagreement is the larger reprojection
// distance of its triangulated point; a pair is an outlier beyond the median by 10 robust sigmas
// (MAD), the sigma at least 0.05 px (what the detector vouches for a centre). Camera-model errors
// make the disagreement vary smoothly over the workspace, not stand out in one pair; a false
// reading along the epipolar curve is not seen. Fails (naming the sample) when a pair cannot be
// triangulated. None with fewer than 3 samples.
StatusOr<std::vector<std::pair<size_t, std::string>>> StereoOutliers(
    const NominalSystem& nominal, const std::vector<Sample>& samples);

}  // namespace vgm

// A CAHV (linear, pinhole) model that approximates a CAHVOR/CAHVORE camera, as JPL's
// cmod_cahvore_warp_to_cahv builds one for rectification: the same C, A through the image
// centre, image axes orthogonalised from the original H, and scales chosen so the linear image
// spans the original's field of view along its edges.
//
// Frames, units, pixel convention and names: docs/conventions.md.
#pragma once

#include "vgm/camera/camera_model.h"
#include "vgm/common/status.h"

namespace vgm {

struct LinearizeOptions {
  int width = 0;  // size of the linear image (px); 0 keeps the original's
  int height = 0;
  // true: the smallest field of view the edges span (every linear pixel sees the original
  // image); false: the largest (the linear image holds every original pixel).
  bool minimize_fov = true;
  double limit_fov = 3.0 * 3.14159265358979323846 / 4.0;  // half-angles beyond this are capped
};

StatusOr<CameraModel> LinearizeToCahv(const CameraModel& model,
                                      const LinearizeOptions& options = {});

}  // namespace vgm

// Lets the camera and stereo templates branch on the value of a ceres::Jet. Private to core
// (geometry/ceres/, the vgm_jet_glue target): Ceres types stay out of the public headers.
#pragma once

#include <ceres/jet.h>

#include "vgm/camera/projection.h"

namespace vgm {

template <typename T, int N>
struct ScalarValue<ceres::Jet<T, N>> {
  static double Get(const ceres::Jet<T, N>& x) { return ScalarValue<T>::Get(x.a); }
};

}  // namespace vgm

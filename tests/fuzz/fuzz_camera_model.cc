// A .cahv / .cahvor / .cahvore file from outside: parsed, and when it parses, projected and
// unprojected (a model that parses must never make the math misbehave).
#include "fuzz_input.h"
#include "vgm/camera/model_io.h"
#include "vgm/camera/projection.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const auto model = vgm::ParseCameraModel(vgm::fuzz::Text(data, size), "fuzz.cahvore");
  if (!model.ok()) return 0;
  (void)vgm::RequireImageSize(*model, "fuzz.cahvore", "fuzzing");
  const Eigen::Vector3d p_Rover = model->c + model->a;
  const auto uv = vgm::ProjectToPixel(*model, p_Rover);
  if (uv.ok()) (void)vgm::PixelToRay(*model, *uv);
  return 0;
}

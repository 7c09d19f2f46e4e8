// Loads the vgm_video_capture module on demand (see stereo_camera.h for why it is separate).
#include <dlfcn.h>

#include "vgm/hw/stereo_camera.h"

namespace vgm {

StatusOr<std::unique_ptr<StereoCamera>> LoadVideoCaptureStereoCamera(
    const std::string& module_path, const VideoCaptureSources& sources) {
  // Never unloaded: the camera's code lives there for the life of the process.
  void* module = dlopen(module_path.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (module == nullptr) {
    return InvalidInput("cannot load the VideoCapture camera module " + module_path + ": " +
                        dlerror());
  }
  using Open = StereoCamera* (*)(const VideoCaptureSources*, std::string*);
  auto open = reinterpret_cast<Open>(dlsym(module, "VgmOpenVideoCaptureStereoCamera"));
  if (open == nullptr) {
    return InvalidInput(module_path +
                        ": not a vgm camera module (no VgmOpenVideoCaptureStereoCamera)");
  }
  std::string error;
  StereoCamera* camera = open(&sources, &error);
  if (camera == nullptr) return InvalidInput(error);
  return std::unique_ptr<StereoCamera>(camera);
}

}  // namespace vgm

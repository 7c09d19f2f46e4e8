// The stereo hazcams as the daemon sees them: a pair of grey PNG images taken together.
#pragma once

#include <grpcpp/security/credentials.h>

#include <cstdint>
#include <memory>
#include <string>

#include "vgm/common/status.h"

namespace vgm {

struct StereoFrame {
  std::string left_png;
  std::string right_png;
  int64_t unix_ms = 0;
};

class StereoCamera {
 public:
  virtual ~StereoCamera() = default;
  virtual StatusOr<StereoFrame> Capture() = 0;
};

// vgm-testbed's rendered cameras, reached over its gRPC TestbedService at host:port with
// `credentials` (vgm/rpc/tls.h).
std::unique_ptr<StereoCamera> MakeTestbedStereoCamera(
    const std::string& address, std::shared_ptr<grpc::ChannelCredentials> credentials,
    int timeout_ms);

// Two real cameras through OpenCV VideoCapture: a device path (/dev/video0), a stream URL or an
// image sequence (frames/left_%03d.png); frames are converted to grey and encoded as PNG.
struct VideoCaptureSources {
  std::string left, right;
  // OpenCV's backend: "any" (OpenCV probes them all), "v4l2", "ffmpeg", "gstreamer" or
  // "images". Naming it makes opening predictable and quick.
  std::string backend = "any";
};

// Defined in the vgm_video_capture module, which only a process that uses it loads: OpenCV's
// video I/O brings some 280 shared libraries (FFmpeg, GStreamer) that a daemon with simulated
// or networked cameras should not carry in memory.
StatusOr<std::unique_ptr<StereoCamera>> OpenVideoCaptureStereoCamera(
    const VideoCaptureSources& sources);

// Loads the module at module_path (dlopen) and opens the cameras through it; kInvalidInput
// naming the module when it cannot be loaded, the source when it cannot be opened.
StatusOr<std::unique_ptr<StereoCamera>> LoadVideoCaptureStereoCamera(
    const std::string& module_path, const VideoCaptureSources& sources);

}  // namespace vgm

// StereoCamera onto two OpenCV VideoCapture sources.
#include <chrono>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "vgm/common/clock.h"
#include "vgm/hw/stereo_camera.h"

namespace vgm {
namespace {

class VideoCaptureStereoCamera final : public StereoCamera {
 public:
  explicit VideoCaptureStereoCamera(const VideoCaptureSources& sources)
      : names_{sources.left, sources.right}, backend_(sources.backend) {}

  Status Open() {
    static const std::map<std::string, int> kBackends = {{"any", cv::CAP_ANY},
                                                         {"v4l2", cv::CAP_V4L2},
                                                         {"ffmpeg", cv::CAP_FFMPEG},
                                                         {"gstreamer", cv::CAP_GSTREAMER},
                                                         {"images", cv::CAP_IMAGES}};
    const auto backend = kBackends.find(backend_);
    if (backend == kBackends.end()) {
      return InvalidInput("camera backend '" + backend_ +
                          "' is not any, v4l2, ffmpeg, gstreamer or images");
    }
    for (int k = 0; k < 2; ++k) {
      if (!captures_[k].open(names_[k], backend->second)) {
        return InvalidInput("camera " + names_[k] + ": VideoCapture cannot open it (backend " +
                            backend_ + ")");
      }
    }
    return Status::Ok();
  }

  StatusOr<StereoFrame> Capture() override {
    // grab() both first, then retrieve(): the two exposures as close together as the sources allow.
    for (int k = 0; k < 2; ++k) {
      if (!captures_[k].grab()) return Internal("camera " + names_[k] + ": no frame");
    }
    StereoFrame frame;
    frame.unix_ms = UnixMs();
    std::string* out[2] = {&frame.left_png, &frame.right_png};
    for (int k = 0; k < 2; ++k) {
      cv::Mat image;
      if (!captures_[k].retrieve(image) || image.empty()) {
        return Internal("camera " + names_[k] + ": cannot retrieve the frame");
      }
      cv::Mat gray;
      if (image.channels() == 1) {
        gray = image;
      } else {
        cv::cvtColor(image, gray, image.channels() == 4 ? cv::COLOR_BGRA2GRAY : cv::COLOR_BGR2GRAY);
      }
      std::vector<uint8_t> bytes;
      if (!cv::imencode(".png", gray, bytes, {cv::IMWRITE_PNG_COMPRESSION, 1})) {
        return Internal("camera " + names_[k] + ": cannot encode the frame as PNG");
      }
      out[k]->assign(bytes.begin(), bytes.end());
    }
    return frame;
  }

 private:
  std::string names_[2];
  std::string backend_;
  cv::VideoCapture captures_[2];
};

}  // namespace

StatusOr<std::unique_ptr<StereoCamera>> OpenVideoCaptureStereoCamera(
    const VideoCaptureSources& sources) {
  auto camera = std::make_unique<VideoCaptureStereoCamera>(sources);
  VGM_RETURN_IF_ERROR(camera->Open());
  return std::unique_ptr<StereoCamera>(std::move(camera));
}

}  // namespace vgm

// The module's entry point for LoadVideoCaptureStereoCamera (C linkage, found by dlsym).
extern "C" __attribute__((visibility("default"))) vgm::StereoCamera*
VgmOpenVideoCaptureStereoCamera(const vgm::VideoCaptureSources* sources, std::string* error) {
  auto camera = vgm::OpenVideoCaptureStereoCamera(*sources);
  if (!camera.ok()) {
    *error = camera.status().message();
    return nullptr;
  }
  return camera->release();
}

// StereoCamera onto two OpenCV VideoCapture sources.
#include <chrono>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "vgm/hw/stereo_camera.h"

namespace vgm {
namespace {

class VideoCaptureStereoCamera final : public StereoCamera {
 public:
  VideoCaptureStereoCamera(std::string left, std::string right)
      : names_{std::move(left), std::move(right)} {}

  Status Open() {
    for (int k = 0; k < 2; ++k) {
      if (!captures_[k].open(names_[k])) {
        return InvalidInput("camera " + names_[k] + ": VideoCapture cannot open it");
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
    frame.unix_ms = std::chrono::duration_cast<std::chrono::milliseconds>(
                        std::chrono::system_clock::now().time_since_epoch())
                        .count();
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
  cv::VideoCapture captures_[2];
};

}  // namespace

StatusOr<std::unique_ptr<StereoCamera>> OpenVideoCaptureStereoCamera(const std::string& left,
                                                                     const std::string& right) {
  auto camera = std::make_unique<VideoCaptureStereoCamera>(left, right);
  VGM_RETURN_IF_ERROR(camera->Open());
  return std::unique_ptr<StereoCamera>(std::move(camera));
}

}  // namespace vgm

// The module's entry point for LoadVideoCaptureStereoCamera (C linkage, found by dlsym).
extern "C" __attribute__((visibility("default"))) vgm::StereoCamera*
VgmOpenVideoCaptureStereoCamera(const char* left, const char* right, std::string* error) {
  auto camera = vgm::OpenVideoCaptureStereoCamera(left, right);
  if (!camera.ok()) {
    *error = camera.status().message();
    return nullptr;
  }
  return camera->release();
}

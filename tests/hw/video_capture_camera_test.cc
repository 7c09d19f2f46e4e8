#include <gtest/gtest.h>

#include <filesystem>

#include "vgm/hw/stereo_camera.h"
#include "vgm/imaging/image.h"

namespace vgm {
namespace {

// An image sequence is a VideoCapture source like a device: the real implementation reads it.
TEST(VideoCaptureStereoCamera, ReadsFramesInOrderAsGreyPngs) {
  const auto dir = std::filesystem::path(::testing::TempDir()) / "vgm_video_capture";
  std::filesystem::create_directories(dir);
  for (int frame = 0; frame < 2; ++frame) {
    for (const char* side : {"left", "right"}) {
      GrayImage image(32, 24, 8);
      for (int v = 0; v < 24; ++v) {
        for (int u = 0; u < 32; ++u) {
          image.at(u, v) =
              static_cast<uint16_t>((u * 7 + v * 3 + frame * 50 + (side[0] == 'r') * 20) % 256);
        }
      }
      char name[64];
      std::snprintf(name, sizeof(name), "%s_%03d.png", side, frame);
      ASSERT_TRUE(WritePng((dir / name).string(), image).ok());
    }
  }
  auto camera = LoadVideoCaptureStereoCamera(
      VGM_VIDEO_CAPTURE_MODULE,
      {(dir / "left_%03d.png").string(), (dir / "right_%03d.png").string(), "images"});
  ASSERT_TRUE(camera.ok()) << camera.status().message();
  for (int frame = 0; frame < 2; ++frame) {
    auto captured = (*camera)->Capture();
    ASSERT_TRUE(captured.ok()) << captured.status().message();
    auto left = DecodePng(captured->left_png, "left");
    auto right = DecodePng(captured->right_png, "right");
    ASSERT_TRUE(left.ok() && right.ok());
    EXPECT_EQ(left->width, 32);
    EXPECT_EQ(left->at(5, 4), (5 * 7 + 4 * 3 + frame * 50) % 256);
    EXPECT_EQ(right->at(5, 4), (5 * 7 + 4 * 3 + frame * 50 + 20) % 256);
  }
  EXPECT_FALSE((*camera)->Capture().ok());  // the sequence has ended: a status, not a stale frame
}

TEST(VideoCaptureStereoCamera, RefusesASourceItCannotOpen) {
  auto camera = LoadVideoCaptureStereoCamera(
      VGM_VIDEO_CAPTURE_MODULE, {"/nonexistent/left_%03d.png", "/nonexistent/r.png", "images"});
  ASSERT_FALSE(camera.ok());
  EXPECT_NE(camera.status().message().find("/nonexistent/left_%03d.png"), std::string::npos);
}

TEST(VideoCaptureStereoCamera, RefusesAnUnknownBackend) {
  auto camera = LoadVideoCaptureStereoCamera(VGM_VIDEO_CAPTURE_MODULE, {"a", "b", "dshow"});
  ASSERT_FALSE(camera.ok());
  EXPECT_NE(camera.status().message().find("camera backend 'dshow'"), std::string::npos);
}

TEST(VideoCaptureStereoCamera, NamesAModuleItCannotLoad) {
  auto camera =
      LoadVideoCaptureStereoCamera("/nonexistent/libvgm_video_capture.so", {"a", "b", "any"});
  ASSERT_FALSE(camera.ok());
  EXPECT_NE(camera.status().message().find("cannot load the VideoCapture camera module "
                                           "/nonexistent/libvgm_video_capture.so"),
            std::string::npos);
}

}  // namespace
}  // namespace vgm

#include "vgm/imaging/image.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

namespace vgm {
namespace {

namespace fs = std::filesystem;

fs::path TempPath(const std::string& name) {
  return fs::temp_directory_path() / ("vgm_image_test_" + std::to_string(::getpid()) + "_" + name);
}

TEST(Png, RoundTripsEightAndSixteenBit) {
  for (int depth : {8, 16}) {
    GrayImage image(37, 21, depth);
    for (size_t i = 0; i < image.pixels.size(); ++i) {
      image.pixels[i] = uint16_t((i * 7919) % (size_t(image.FullScale()) + 1));
    }
    const fs::path path = TempPath(std::to_string(depth) + ".png");
    ASSERT_TRUE(WritePng(path, image).ok());
    const auto read = ReadPng(path);
    fs::remove(path);
    ASSERT_TRUE(read.ok()) << read.status().message();
    EXPECT_EQ(read->bit_depth, depth);
    EXPECT_EQ(read->width, 37);
    EXPECT_EQ(read->height, 21);
    EXPECT_EQ(read->pixels, image.pixels);
  }
}

TEST(Png, RefusesWhatIsNotAPngNamingTheFile) {
  const fs::path path = TempPath("not.png");
  std::ofstream(path) << "u,v\n1,2\n";
  const auto read = ReadPng(path);
  fs::remove(path);
  ASSERT_FALSE(read.ok());
  EXPECT_EQ(read.status().code(), StatusCode::kInvalidInput);
  EXPECT_NE(read.status().message().find(path.string()), std::string::npos);
  EXPECT_NE(read.status().message().find("not a PNG"), std::string::npos);
  EXPECT_FALSE(ReadPng(TempPath("missing.png")).ok());
}

TEST(Png, RefusesAColourImage) {
  const fs::path path = TempPath("colour.png");
  ASSERT_TRUE(cv::imwrite(path.string(), cv::Mat(8, 8, CV_8UC3, cv::Scalar(10, 20, 30))));
  const auto read = ReadPng(path);
  fs::remove(path);
  ASSERT_FALSE(read.ok());
  EXPECT_NE(read.status().message().find("grey"), std::string::npos) << read.status().message();
  EXPECT_NE(read.status().message().find("3 channels"), std::string::npos);
}

}  // namespace
}  // namespace vgm

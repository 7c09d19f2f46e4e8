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

TEST(Png, KeepsATwelveBitSensorsPrecisionInSixteenBits) {
  GrayImage image(16, 8, 16);
  image.significant_bits = 12;
  for (size_t i = 0; i < image.pixels.size(); ++i) {
    image.pixels[i] = uint16_t(std::lround(double(i * 31 % 4096) * 65535.0 / 4095.0));
  }
  const auto read = DecodePng(EncodePng(image), "twelve.png");
  ASSERT_TRUE(read.ok()) << read.status().message();
  EXPECT_EQ(read->bit_depth, 16);
  EXPECT_EQ(read->significant_bits, 12);
  EXPECT_DOUBLE_EQ(read->QuantumStep(), 1.0 / 4095);
  EXPECT_EQ(read->pixels, image.pixels);
  GrayImage plain(4, 4, 16);
  EXPECT_EQ(DecodePng(EncodePng(plain), "plain.png")->significant_bits, 0);
  EXPECT_DOUBLE_EQ(plain.QuantumStep(), 1.0 / 65535);
}

// PNG's CRC-32 (ISO 3309), for hand-made chunks.
uint32_t Crc32(const std::string& bytes) {
  uint32_t crc = 0xffffffffu;
  for (unsigned char c : bytes) {
    crc ^= c;
    for (int k = 0; k < 8; ++k) crc = (crc >> 1) ^ (0xedb88320u & (0u - (crc & 1u)));
  }
  return crc ^ 0xffffffffu;
}

TEST(Png, RefusesAnSbitBeyondTheBitDepth) {
  std::string png = EncodePng(GrayImage(4, 4, 8));
  // An sBIT chunk saying 12 significant bits, put right after IHDR (8 + 25 bytes in).
  const std::string body = std::string("sBIT") + char(12);
  const uint32_t crc = Crc32(body);
  std::string chunk = std::string("\0\0\0\1", 4) + body;
  for (int shift = 24; shift >= 0; shift -= 8) chunk += char((crc >> shift) & 0xff);
  png.insert(33, chunk);
  const auto read = DecodePng(png, "bad_sbit.png");
  ASSERT_FALSE(read.ok());
  EXPECT_NE(read.status().message().find("bad_sbit.png"), std::string::npos);
  EXPECT_NE(read.status().message().find("sBIT"), std::string::npos) << read.status().message();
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

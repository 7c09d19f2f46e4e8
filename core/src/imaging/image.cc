#include "vgm/imaging/image.h"

#include <fstream>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

namespace vgm {

namespace {

StatusOr<GrayImage> FromMat(const cv::Mat& mat, const std::string& name) {
  if (mat.empty()) return InvalidInput(name + ": cannot decode the PNG");
  if (mat.channels() != 1) {
    return InvalidInput(name + ": a grey image is required, this one has " +
                        std::to_string(mat.channels()) + " channels");
  }
  GrayImage image;
  image.width = mat.cols;
  image.height = mat.rows;
  image.pixels.resize(size_t(mat.cols) * mat.rows);
  if (mat.depth() == CV_8U) {
    image.bit_depth = 8;
    for (int v = 0; v < mat.rows; ++v) {
      const uint8_t* row = mat.ptr<uint8_t>(v);
      for (int u = 0; u < mat.cols; ++u) image.at(u, v) = row[u];
    }
  } else if (mat.depth() == CV_16U) {
    image.bit_depth = 16;
    for (int v = 0; v < mat.rows; ++v) {
      const uint16_t* row = mat.ptr<uint16_t>(v);
      for (int u = 0; u < mat.cols; ++u) image.at(u, v) = row[u];
    }
  } else {
    return InvalidInput(name + ": only 8-bit and 16-bit PNG images are supported");
  }
  return image;
}

cv::Mat ToMat(const GrayImage& image) {
  VGM_CHECK(image.pixels.size() == size_t(image.width) * image.height);
  VGM_CHECK(image.bit_depth == 8 || image.bit_depth == 16);
  cv::Mat mat(image.height, image.width, image.bit_depth == 16 ? CV_16U : CV_8U);
  for (int v = 0; v < image.height; ++v) {
    for (int u = 0; u < image.width; ++u) {
      if (image.bit_depth == 16) {
        mat.at<uint16_t>(v, u) = image.at(u, v);
      } else {
        mat.at<uint8_t>(v, u) = static_cast<uint8_t>(image.at(u, v));
      }
    }
  }
  return mat;
}

constexpr char kPngMagic[] = "\x89PNG\r\n\x1a\n";
// Fast zlib level: the images are downlink products, written often, read once.
const std::vector<int> kPngParams = {cv::IMWRITE_PNG_COMPRESSION, 1};

}  // namespace

StatusOr<GrayImage> ReadPng(const std::string& path) {
  {
    std::ifstream in(path, std::ios::binary);
    if (!in) return InvalidInput(path + ": cannot read the image file");
    char magic[8] = {};
    in.read(magic, 8);
    if (in.gcount() != 8 || std::string(magic, 8) != std::string(kPngMagic, 8)) {
      return InvalidInput(path + ": not a PNG file");
    }
  }
  cv::Mat mat;
  try {
    mat = cv::imread(path, cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception& e) {
    return InvalidInput(path + ": cannot decode the PNG: " + e.what());
  }
  return FromMat(mat, path);
}

Status WritePng(const std::string& path, const GrayImage& image) {
  const cv::Mat mat = ToMat(image);
  bool written = false;
  try {
    written = cv::imwrite(path, mat, kPngParams);
  } catch (const cv::Exception& e) {
    return Internal(path + ": cannot write the PNG: " + e.what());
  }
  if (!written) return Internal(path + ": cannot write the PNG");
  return Status::Ok();
}

std::string EncodePng(const GrayImage& image) {
  std::vector<uint8_t> bytes;
  VGM_CHECK(cv::imencode(".png", ToMat(image), bytes, kPngParams));
  return std::string(bytes.begin(), bytes.end());
}

StatusOr<GrayImage> DecodePng(const std::string& bytes, const std::string& name) {
  if (bytes.size() < 8 || bytes.compare(0, 8, std::string(kPngMagic, 8)) != 0) {
    return InvalidInput(name + ": not a PNG image");
  }
  cv::Mat mat;
  try {
    const cv::Mat raw(1, static_cast<int>(bytes.size()), CV_8U, const_cast<char*>(bytes.data()));
    mat = cv::imdecode(raw, cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception& e) {
    return InvalidInput(name + ": cannot decode the PNG: " + e.what());
  }
  return FromMat(mat, name);
}

}  // namespace vgm

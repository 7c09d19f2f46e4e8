#include "vgm/imaging/image.h"

#include <fstream>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

namespace vgm {

StatusOr<GrayImage> ReadPng(const std::string& path) {
  {
    std::ifstream in(path, std::ios::binary);
    if (!in) return InvalidInput(path + ": cannot read the image file");
    char magic[8] = {};
    in.read(magic, 8);
    if (in.gcount() != 8 || std::string(magic, 8) != "\x89PNG\r\n\x1a\n") {
      return InvalidInput(path + ": not a PNG file");
    }
  }
  cv::Mat mat;
  try {
    mat = cv::imread(path, cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception& e) {
    return InvalidInput(path + ": cannot decode the PNG: " + e.what());
  }
  if (mat.empty()) return InvalidInput(path + ": cannot decode the PNG");
  if (mat.channels() != 1) {
    return InvalidInput(path + ": a grey image is required, this one has " +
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
    return InvalidInput(path + ": only 8-bit and 16-bit PNG images are supported");
  }
  return image;
}

Status WritePng(const std::string& path, const GrayImage& image) {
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
  bool written = false;
  try {
    // Fast zlib level: the images are downlink products, written often, read once.
    written = cv::imwrite(path, mat, {cv::IMWRITE_PNG_COMPRESSION, 1});
  } catch (const cv::Exception& e) {
    return Internal(path + ": cannot write the PNG: " + e.what());
  }
  if (!written) return Internal(path + ": cannot write the PNG");
  return Status::Ok();
}

}  // namespace vgm

// Grey images as the hazcams deliver them: 8-bit or 16-bit, one channel, (u, v) = (column, row)
// with (0, 0) the centre of the top-left pixel (docs/interfaces.md §1).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "vgm/common/status.h"

namespace vgm {

struct GrayImage {
  int width = 0;
  int height = 0;
  int bit_depth = 8;  // 8 or 16
  // The sensor's precision when below bit_depth (a 12-bit camera in a 16-bit PNG, PNG's sBIT):
  // samples are scaled to the full bit_depth range as PNG requires, in steps of QuantumStep().
  // 0 when every bit is significant.
  int significant_bits = 0;
  std::vector<uint16_t> pixels;  // row-major, width * height

  GrayImage() = default;
  GrayImage(int w, int h, int depth)
      : width(w), height(h), bit_depth(depth), pixels(size_t(w) * h) {}
  uint16_t FullScale() const { return bit_depth == 16 ? 65535 : 255; }
  int SignificantBits() const { return significant_bits > 0 ? significant_bits : bit_depth; }
  // One step of the sensor's quantisation, as a fraction of full scale.
  double QuantumStep() const { return 1.0 / double((1 << SignificantBits()) - 1); }
  uint16_t at(int u, int v) const { return pixels[size_t(v) * width + u]; }
  uint16_t& at(int u, int v) { return pixels[size_t(v) * width + u]; }
};

// Reads a grey PNG (8 or 16 bit, with its sBIT precision if it has one). Anything else (colour,
// alpha, another depth, an invalid chunk such as an sBIT beyond the depth, not a PNG) is refused
// with the file and what it holds.
StatusOr<GrayImage> ReadPng(const std::string& path);
Status WritePng(const std::string& path, const GrayImage& image);
// The same in memory, for images that travel as bytes (downlink, camera services); `name`
// labels errors.
std::string EncodePng(const GrayImage& image);
StatusOr<GrayImage> DecodePng(const std::string& bytes, const std::string& name);

}  // namespace vgm

#include "vgm/imaging/image.h"

#include <png.h>

#include <cstring>
#include <fstream>
#include <sstream>

// libpng directly rather than OpenCV's imgcodecs: imgcodecs links GDAL and some 140 shared
// libraries, which every process that touches a PNG (the ground server, the CLI) would map.
// libpng reports errors by longjmp, so the functions that call it construct every C++ object
// that lives across a libpng call before setjmp.

namespace vgm {

namespace {

constexpr char kPngMagic[] = "\x89PNG\r\n\x1a\n";
// Fast zlib level: the images are downlink products, written often, read once.
constexpr int kCompressionLevel = 1;

struct Codec {
  std::string error;
  const std::string* input = nullptr;
  size_t offset = 0;
  std::string* output = nullptr;
};

[[noreturn]] void OnError(png_structp png, png_const_charp message) {
  static_cast<Codec*>(png_get_error_ptr(png))->error = message;
  png_longjmp(png, 1);
}
void OnWarning(png_structp, png_const_charp) {}

void ReadBytes(png_structp png, png_bytep out, png_size_t n) {
  Codec* codec = static_cast<Codec*>(png_get_io_ptr(png));
  if (codec->offset + n > codec->input->size()) png_error(png, "the data ends early (truncated)");
  std::memcpy(out, codec->input->data() + codec->offset, n);
  codec->offset += n;
}

void WriteBytes(png_structp png, png_bytep data, png_size_t n) {
  static_cast<Codec*>(png_get_io_ptr(png))->output->append(reinterpret_cast<char*>(data), n);
}
void Flush(png_structp) {}

int Channels(int color_type, bool transparency) {
  switch (color_type) {
    case PNG_COLOR_TYPE_GRAY:
      return transparency ? 2 : 1;
    case PNG_COLOR_TYPE_GRAY_ALPHA:
      return 2;
    case PNG_COLOR_TYPE_PALETTE:
    case PNG_COLOR_TYPE_RGB:
      return transparency ? 4 : 3;
    default:
      return 4;
  }
}

// Out of line: no std::string may be built in a frame that libpng can longjmp out of (GCC's
// -Wclobbered sees the temporary's locals at -O1).
[[gnu::noinline]] void SetChannelsError(int channels, Codec* codec) {
  codec->error = "a grey image is required, this one has " + std::to_string(channels) + " channels";
}

// False with codec->error set when the bytes are not an 8- or 16-bit (or expandable 1, 2, 4-bit)
// grey PNG.
bool Decode(const std::string& bytes, GrayImage* image, Codec* codec) {
  std::vector<uint8_t> buffer;
  std::vector<png_bytep> rows;
  codec->input = &bytes;
  png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, codec, OnError, OnWarning);
  VGM_CHECK(png != nullptr);
  png_infop info = png_create_info_struct(png);
  VGM_CHECK(info != nullptr);
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_read_struct(&png, &info, nullptr);
    return false;
  }
  png_set_read_fn(png, codec, ReadBytes);
  // What libpng would quietly drop (an invalid ancillary chunk such as an sBIT beyond the depth)
  // is refused: an image that says something impossible about itself is not measured.
  png_set_benign_errors(png, 0);
  png_read_info(png, info);
  const int color_type = png_get_color_type(png, info);
  const int channels = Channels(color_type, png_get_valid(png, info, PNG_INFO_tRNS) != 0);
  if (channels != 1) {
    SetChannelsError(channels, codec);
    png_destroy_read_struct(&png, &info, nullptr);
    return false;
  }
  int depth = png_get_bit_depth(png, info);
  if (depth < 8) {
    png_set_expand_gray_1_2_4_to_8(png);
    depth = 8;
  }
  image->significant_bits = 0;
  png_color_8p significant = nullptr;
  // libpng has checked 1 <= sBIT <= depth (an invalid one is refused above, as an error).
  if (png_get_sBIT(png, info, &significant) != 0 && significant != nullptr &&
      significant->gray < depth) {
    image->significant_bits = significant->gray;
  }
  if (depth == 16) png_set_swap(png);  // PNG is big-endian
  (void)png_set_interlace_handling(png);
  png_read_update_info(png, info);
  image->width = static_cast<int>(png_get_image_width(png, info));
  image->height = static_cast<int>(png_get_image_height(png, info));
  image->bit_depth = depth;
  const size_t row_bytes = png_get_rowbytes(png, info);
  buffer.resize(row_bytes * static_cast<size_t>(image->height));
  rows.resize(static_cast<size_t>(image->height));
  for (size_t v = 0; v < rows.size(); ++v) rows[v] = buffer.data() + v * row_bytes;
  png_read_image(png, rows.data());
  png_read_end(png, nullptr);
  png_destroy_read_struct(&png, &info, nullptr);
  image->pixels.resize(size_t(image->width) * size_t(image->height));
  for (size_t i = 0; i < image->pixels.size(); ++i) {
    if (depth == 16) {
      uint16_t value;
      std::memcpy(&value, buffer.data() + 2 * i, 2);
      image->pixels[i] = value;
    } else {
      image->pixels[i] = buffer[i];
    }
  }
  return true;
}

bool Encode(const GrayImage& image, std::string* out, Codec* codec) {
  std::vector<uint8_t> buffer(image.pixels.size() * (image.bit_depth == 16 ? 2 : 1));
  std::vector<png_bytep> rows(static_cast<size_t>(image.height));
  for (size_t i = 0; i < image.pixels.size(); ++i) {
    if (image.bit_depth == 16) {
      buffer[2 * i] = static_cast<uint8_t>(image.pixels[i] >> 8);  // big-endian
      buffer[2 * i + 1] = static_cast<uint8_t>(image.pixels[i] & 0xff);
    } else {
      buffer[i] = static_cast<uint8_t>(image.pixels[i]);
    }
  }
  const size_t row_bytes = buffer.size() / std::max<size_t>(1, rows.size());
  for (size_t v = 0; v < rows.size(); ++v) rows[v] = buffer.data() + v * row_bytes;
  codec->output = out;
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, codec, OnError, OnWarning);
  VGM_CHECK(png != nullptr);
  png_infop info = png_create_info_struct(png);
  VGM_CHECK(info != nullptr);
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    return false;
  }
  png_set_write_fn(png, codec, WriteBytes, Flush);
  png_set_compression_level(png, kCompressionLevel);
  png_set_IHDR(png, info, static_cast<png_uint_32>(image.width),
               static_cast<png_uint_32>(image.height), image.bit_depth, PNG_COLOR_TYPE_GRAY,
               PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  if (image.significant_bits > 0) {
    png_color_8 significant{};
    significant.gray = static_cast<png_byte>(image.significant_bits);
    png_set_sBIT(png, info, &significant);
  }
  png_write_info(png, info);
  png_write_image(png, rows.data());
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  return true;
}

}  // namespace

StatusOr<GrayImage> ReadPng(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return InvalidInput(path + ": cannot read the image file");
  std::stringstream bytes;
  bytes << in.rdbuf();
  const std::string data = bytes.str();
  if (data.size() < 8 || data.compare(0, 8, std::string(kPngMagic, 8)) != 0) {
    return InvalidInput(path + ": not a PNG file");
  }
  return DecodePng(data, path);
}

Status WritePng(const std::string& path, const GrayImage& image) {
  const std::string bytes = EncodePng(image);
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  out.close();
  if (!out) return Internal(path + ": cannot write the PNG");
  return Status::Ok();
}

std::string EncodePng(const GrayImage& image) {
  VGM_CHECK(image.pixels.size() == size_t(image.width) * image.height);
  VGM_CHECK(image.bit_depth == 8 || image.bit_depth == 16);
  VGM_CHECK(image.significant_bits >= 0 && image.significant_bits <= image.bit_depth);
  VGM_CHECK(image.width > 0 && image.height > 0);
  std::string out;
  Codec codec;
  VGM_CHECK(Encode(image, &out, &codec));  // only a memory failure could stop it
  return out;
}

StatusOr<GrayImage> DecodePng(const std::string& bytes, const std::string& name) {
  if (bytes.size() < 8 || bytes.compare(0, 8, std::string(kPngMagic, 8)) != 0) {
    return InvalidInput(name + ": not a PNG image");
  }
  GrayImage image;
  Codec codec;
  if (!Decode(bytes, &image, &codec)) {
    return InvalidInput(name + ": cannot decode the PNG: " + codec.error);
  }
  return image;
}

}  // namespace vgm

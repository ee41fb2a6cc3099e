#pragma once
// Image files (OpenImageIO behind one file, src/oiio/image_io.cpp): float EXR for linear data,
// 8-bit PNG for pictures (values already tone-mapped to [0, 1]). Writes are atomic.
#include <cstddef>
#include <string>
#include <vector>

namespace brdfmix {

struct Image {
  int width = 0, height = 0, channels = 0;
  std::vector<float> pixels;  ///< height * width * channels, row-major, top row first
};

/// Writes .exr (float) or .png/.jpg/.tif (8-bit, values clamped to [0, 1] by the encoder).
void write_image(const std::string& path, const Image& image);
/// The most float values read_image() decodes unless told otherwise (256 MB of floats).
constexpr std::size_t kMaxImageValues = std::size_t(1) << 26;

/// Reads any format OpenImageIO knows, as float. Only a regular file is opened (IoError for a
/// FIFO, device or folder); an image of more than max_values floats (width x height x channels,
/// read from its header) is refused with FormatError before its pixels are decoded.
Image read_image(const std::string& path, std::size_t max_values = kMaxImageValues);
/// Draws text with its baseline-left corner at (x, y), in place. font_path: a .ttf file or "" for
/// OpenImageIO's default font.
void draw_text(Image& image, int x, int y, const std::string& text, int font_size, const float rgb[3],
               const std::string& font_path);

}  // namespace brdfmix

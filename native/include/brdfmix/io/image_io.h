#pragma once
// Image files (OpenImageIO behind one file, src/io/image_io.cpp): float EXR for linear data,
// 8-bit PNG for pictures (values already tone-mapped to [0, 1]). Writes are atomic.
#include <string>
#include <vector>

namespace brdfmix {

struct Image {
  int width = 0, height = 0, channels = 0;
  std::vector<float> pixels;  ///< height * width * channels, row-major, top row first
};

/// Writes .exr (float) or .png/.jpg/.tif (8-bit, values clamped to [0, 1] by the encoder).
void write_image(const std::string& path, const Image& image);
/// Reads any format OpenImageIO knows, as float.
Image read_image(const std::string& path);
/// Draws text with its baseline-left corner at (x, y), in place. font_path: a .ttf file or "" for
/// OpenImageIO's default font.
void draw_text(Image& image, int x, int y, const std::string& text, int font_size, const float rgb[3],
               const std::string& font_path);

}  // namespace brdfmix

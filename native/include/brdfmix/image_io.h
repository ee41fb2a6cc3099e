#pragma once
// Image files (tinyexr + stb behind one file, src/oiio/image_io.cpp; why those: its opening comment):
// float EXR for linear data, 8-bit PNG for pictures (values already tone-mapped to [0, 1]). Writes
// are atomic.
#include <string>
#include <vector>

namespace brdfmix {

struct Image {
  int width = 0, height = 0, channels = 0;
  std::vector<float> pixels;  ///< height * width * channels, row-major, top row first
};

/// Writes .exr (float, ZIP-compressed) or .png/.jpg (8-bit, values clamped to [0, 1]).
void write_image(const std::string& path, const Image& image);
/// Reads .exr (single-part, scanline or tiled; half or float) and 8/16-bit .png/.jpg, as float (8/16-bit
/// values divided by 255/65535, no colour conversion).
Image read_image(const std::string& path);
/// Draws text with its baseline-left corner at (x, y), in place, blending towards rgb (channels past
/// the third towards 1). font_size: the em size in pixels. font_path: a TrueType (.ttf) file.
void draw_text(Image& image, int x, int y, const std::string& text, int font_size, const float rgb[3],
               const std::string& font_path);

}  // namespace brdfmix

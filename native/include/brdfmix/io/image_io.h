#pragma once
// Image files (tinyexr + stb behind one file, src/io/image_io.cpp; why those: its opening comment):
// float EXR for linear data, 8-bit PNG for pictures (values already tone-mapped to [0, 1]). Writes
// are atomic.
#include <cstddef>
#include <string>
#include <vector>

namespace brdfmix {

struct Image {
  int width = 0, height = 0, channels = 0;
  std::vector<float> pixels;  ///< height * width * channels, row-major, top row first
};

/// The most float values read_image() decodes unless told otherwise (256 MB of floats).
constexpr std::size_t kMaxImageValues = std::size_t(1) << 26;

/// Writes .exr (float, ZIP-compressed) or .png (8-bit, values clamped to [0, 1]).
void write_image(const std::string& path, const Image& image);
/// Reads .exr (single-part, scanline or tiled; half or float) and 8/16-bit .png, as float (8/16-bit
/// values divided by 255/65535, no colour conversion). A JPEG is refused with FormatError.
/// Only a regular file is read (IoError for a FIFO, device or folder), and an image of more than
/// max_values floats (width x height x channels, from its header) is refused with FormatError
/// before its pixels are decoded.
Image read_image(const std::string& path, std::size_t max_values = kMaxImageValues);
/// Draws text with its baseline-left corner at (x, y), in place, blending towards rgb (channels past
/// the third towards 1). font_size: the em size in pixels. font_path: a TrueType (.ttf) file.
void draw_text(Image& image, int x, int y, const std::string& text, int font_size, const float rgb[3],
               const std::string& font_path);

}  // namespace brdfmix

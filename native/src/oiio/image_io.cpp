// Image files through OpenImageIO (the only file that includes it). Writes are atomic.
#include "brdfmix/image_io.h"

#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>
#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>

#include "brdfmix/atomic_file.h"
#include "brdfmix/error.h"
#include "brdfmix/regular_file.h"

namespace brdfmix {
namespace {

std::string extension_of(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  return ext;
}

void write_buf(const OIIO::ImageBuf& buf, const std::string& path, OIIO::TypeDesc type) {
  // OIIO picks the format from the extension, so the temporary keeps it.
  write_path_atomically(path, extension_of(path), [&](const std::string& tmp) {
    if (!buf.write(tmp, type)) throw IoError("cannot write image '" + path + "': " + buf.geterror());
  });
}

// OpenEXR allocates what a header claims before OpenImageIO reports the image size: an attribute
// of "2 GB" or a data window of 2^31 lines in a file of a few hundred bytes. So the header of an
// EXR file is walked here first: every attribute must fit in the file, and the data window times
// the channel count must be within max_values. Single-part scan-line or tiled files only (what
// brdfmix writes); multi-part and deep files are refused.
void check_exr_header(const RegularFile& file, const std::string& path, std::size_t max_values) {
  const std::string head = file.read_prefix(std::size_t(1) << 20);
  auto bad = [&](const std::string& why) { throw FormatError("image '" + path + "' is not a readable EXR file: " + why); };
  auto i32 = [&](std::size_t at) {
    uint32_t v = 0;
    for (int b = 3; b >= 0; --b) v = (v << 8) | uint8_t(head[at + std::size_t(b)]);
    return int32_t(v);
  };
  if (head.size() < 8) bad("shorter than its 8-byte signature");
  const uint32_t flags = uint32_t(i32(4));
  if (flags & (0x1000u | 0x800u)) bad("multi-part and deep EXR files are not read");
  std::size_t at = 8;
  long long width = -1, height = -1, channels = -1;
  auto cstring = [&]() {
    const std::size_t end = head.find('\0', at);
    if (end == std::string::npos || end - at > 255) bad("a header name runs past the header");
    std::string out = head.substr(at, end - at);
    at = end + 1;
    return out;
  };
  while (true) {
    if (at >= head.size()) bad("the header is cut short (or longer than 1 MB)");
    if (head[at] == '\0') break;  // end of the header
    const std::string name = cstring(), type = cstring();
    if (at + 4 > head.size()) bad("the header is cut short");
    const int32_t size = i32(at);
    at += 4;
    if (size < 0 || std::size_t(size) > file.size() - std::min(file.size(), at) || at + std::size_t(size) > head.size())
      bad("header attribute '" + name + "' claims " + std::to_string(size) + " bytes; the file has " +
          std::to_string(file.size()));
    if (name == "dataWindow" && type == "box2i" && size == 16) {
      width = (long long)i32(at + 8) - i32(at) + 1;
      height = (long long)i32(at + 12) - i32(at + 4) + 1;
    } else if (name == "channels" && type == "chlist") {
      channels = 0;  // entries: name\0 then 16 bytes, ended by a NUL
      for (std::size_t c = at; c < at + std::size_t(size) && head[c] != '\0'; ++channels) {
        const std::size_t end = head.find('\0', c);
        if (end == std::string::npos || end + 17 > at + std::size_t(size)) bad("the channel list is malformed");
        c = end + 17;
      }
    }
    at += std::size_t(size);
  }
  if (width < 1 || height < 1 || channels < 1) bad("no data window or channel list");
  if (double(width) * double(height) * double(channels) > double(max_values))
    throw FormatError("image '" + path + "' is " + std::to_string(width) + " x " + std::to_string(height) + " x " +
                      std::to_string(channels) + "; the limit here is " + std::to_string(max_values) + " values");
}

}  // namespace

void write_image(const std::string& path, const Image& image) {
  if (image.width <= 0 || image.height <= 0 || image.channels <= 0 ||
      image.pixels.size() != std::size_t(image.width) * image.height * image.channels)
    throw InvalidArgument("write_image: pixel buffer does not match " + std::to_string(image.width) + " x " +
                          std::to_string(image.height) + " x " + std::to_string(image.channels));
  const std::string ext = extension_of(path);
  OIIO::ImageSpec spec(image.width, image.height, image.channels, OIIO::TypeDesc::FLOAT);
  OIIO::ImageBuf buf(spec, const_cast<float*>(image.pixels.data()));
  if (ext == ".exr") {
    write_buf(buf, path, OIIO::TypeDesc::FLOAT);
  } else if (ext == ".png" || ext == ".jpg" || ext == ".jpeg" || ext == ".tif" || ext == ".tiff") {
    write_buf(buf, path, OIIO::TypeDesc::UINT8);
  } else {
    throw InvalidArgument("unsupported image extension '" + ext + "' for '" + path + "' (use .exr or .png)");
  }
}

Image read_image(const std::string& path, std::size_t max_values) {
  {
    // OpenImageIO opens by name: refuse FIFOs and devices first, and vet an EXR header.
    const RegularFile file(path);
    const std::string magic = file.read_prefix(4);
    if (magic == std::string("\x76\x2f\x31\x01", 4)) check_exr_header(file, path, max_values);
  }
  // ImageInput, not ImageBuf: ImageBuf goes through OpenImageIO's shared ImageCache, which keeps
  // a file's first spec and pixels by name (a file rewritten in the same process would read stale).
  // The reader of the file's extension only: ImageInput::open would try every format OpenImageIO
  // knows on a damaged file (DICOM's loads a dictionary: seconds per file).
  auto in = OIIO::ImageInput::create(path);
  if (!in) throw IoError("cannot read image '" + path + "': " + OIIO::geterror());
  OIIO::ImageSpec spec;
  if (!in->open(path, spec)) throw IoError("cannot read image '" + path + "': " + in->geterror());
  if (spec.width <= 0 || spec.height <= 0 || spec.nchannels <= 0)
    throw FormatError("image '" + path + "' has an empty size");
  const double values = double(spec.width) * double(spec.height) * double(spec.nchannels);
  if (values > double(max_values))
    throw FormatError("image '" + path + "' is " + std::to_string(spec.width) + " x " + std::to_string(spec.height) +
                      " x " + std::to_string(spec.nchannels) + "; the limit here is " + std::to_string(max_values) +
                      " values");
  Image image;
  image.width = spec.width;
  image.height = spec.height;
  image.channels = spec.nchannels;
  image.pixels.resize(std::size_t(spec.width) * spec.height * spec.nchannels);
  if (!in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, image.pixels.data()))
    throw IoError("cannot decode image '" + path + "': " + in->geterror());
  return image;
}

void draw_text(Image& image, int x, int y, const std::string& text, int font_size, const float rgb[3],
               const std::string& font_path) {
  if (image.channels < 3) throw InvalidArgument("draw_text needs an RGB image");
  OIIO::ImageSpec spec(image.width, image.height, image.channels, OIIO::TypeDesc::FLOAT);
  OIIO::ImageBuf buf(spec, image.pixels.data());  // wraps, draws in place
  std::vector<float> colour(image.channels, 1.0f);
  std::copy(rgb, rgb + 3, colour.begin());
  if (!OIIO::ImageBufAlgo::render_text(buf, x, y, text, font_size, font_path, colour))
    throw IoError("cannot draw text (font '" + font_path + "'): " + buf.geterror());
}

}  // namespace brdfmix

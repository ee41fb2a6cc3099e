// Image files through OpenImageIO (the only file that includes it). Writes are atomic.
#include "brdfmix/io/image_io.h"

#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>
#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "brdfmix/base/atomic_file.h"
#include "brdfmix/base/error.h"

namespace brdfmix {
namespace {

std::string extension_of(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  return ext;
}

void write_buf(const OIIO::ImageBuf& buf, const std::string& path, OIIO::TypeDesc type) {
  // OIIO picks the format from the extension, so the temporary keeps it.
  const std::string tmp = temporary_path_beside(path) + extension_of(path);
  if (!buf.write(tmp, type)) {
    std::error_code ec;
    std::filesystem::remove(tmp, ec);
    throw IoError("cannot write image '" + path + "': " + buf.geterror());
  }
  commit_temporary(tmp, path);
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

Image read_image(const std::string& path) {
  OIIO::ImageBuf buf(path);
  if (!buf.read(0, 0, true, OIIO::TypeDesc::FLOAT))
    throw IoError("cannot read image '" + path + "': " + buf.geterror());
  const OIIO::ImageSpec& spec = buf.spec();
  Image image;
  image.width = spec.width;
  image.height = spec.height;
  image.channels = spec.nchannels;
  image.pixels.resize(std::size_t(spec.width) * spec.height * spec.nchannels);
  if (!buf.get_pixels(OIIO::ROI::All(), OIIO::TypeDesc::FLOAT, image.pixels.data()))
    throw IoError("cannot decode image '" + path + "': " + buf.geterror());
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

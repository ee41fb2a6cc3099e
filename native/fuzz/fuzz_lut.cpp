// libFuzzer harness: the LUT sidecar reader and the texture checks behind it. Input: the sidecar
// JSON, then optionally a NUL byte and the texture: width, height, channels (one byte each), then
// float32 pixels repeated to fill the image. The texture is built only within the reader's limit,
// as read_image() does.
#include <cstdint>
#include <cstring>
#include <string>

#include "brdfmix/base/error.h"
#include "brdfmix/fit/lut.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const uint8_t* nul = static_cast<const uint8_t*>(std::memchr(data, 0, size));
  const size_t text_size = nul ? size_t(nul - data) : size;
  const std::string text(reinterpret_cast<const char*>(data), text_size);
  const uint8_t* img = nul ? nul + 1 : data + size;
  const size_t img_size = size_t(data + size - img);
  auto load = [&](size_t max_values) {
    brdfmix::Image image;
    if (img_size < 3) throw brdfmix::IoError("fuzz: no texture");
    image.width = img[0];
    image.height = img[1];
    image.channels = img[2];
    const size_t values = size_t(image.width) * image.height * image.channels;
    // The reader's limit, and a smaller one of the harness's own (speed: 64K floats at most).
    if (values == 0 || values > max_values || values > (size_t(1) << 16))
      throw brdfmix::FormatError("fuzz: texture beyond the limit");
    image.pixels.resize(values);
    const size_t floats = (img_size - 3) / 4;
    for (size_t i = 0; i < values; ++i) {
      float v = 0.0f;
      if (floats) std::memcpy(&v, img + 3 + 4 * (i % floats), 4);
      image.pixels[i] = v;
    }
    return image;
  };
  try {
    brdfmix::lut_from_sidecar(text, "fuzz.json", load);
  } catch (const brdfmix::Error&) {
  }
  return 0;
}

// libFuzzer harness: the LUT texture reader (read_image: the regular-file check, the size limit,
// tinyexr / stb). read_image takes a path, so each input is written to one file in a private
// temporary folder and read from there with a limit of 2^20 values.
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include "brdfmix/base/error.h"
#include "brdfmix/io/image_io.h"

namespace {
const std::string& scratch() {
  static const std::string path = [] {
    const auto dir = std::filesystem::temp_directory_path() / ("brdfmix-fuzz-exr-" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir);
    return (dir / "lut.exr").string();
  }();
  return path;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  {
    std::ofstream out(scratch(), std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(data), std::streamsize(size));
  }
  try {
    brdfmix::read_image(scratch(), std::size_t(1) << 20);
  } catch (const brdfmix::Error&) {
  }
  return 0;
}

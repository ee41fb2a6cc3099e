// libFuzzer harness: the LUT texture reader (read_image: the regular-file check, the size limit,
// tinyexr / stb). read_image takes a path, so each input is written to one file in a private
// temporary folder and read from there with a limit of 2^20 values. The folder is on a RAM file
// system when there is one (BRDFMIX_FUZZ_TMP, else /dev/shm): rewriting the file on ext4 cost about
// 2 ms an input, most of an input's time.
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "brdfmix/base/error.h"
#include "brdfmix/io/image_io.h"

namespace {
std::filesystem::path scratch_root() {
  const char* env = std::getenv("BRDFMIX_FUZZ_TMP");
  if (env && *env) return env;
  if (::access("/dev/shm", W_OK) == 0) return "/dev/shm";
  return std::filesystem::temp_directory_path();
}

const std::string& scratch() {
  static const std::string path = [] {
    static const auto dir = scratch_root() / ("brdfmix-fuzz-exr-" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir);
    std::atexit([] {
      std::error_code ec;
      std::filesystem::remove_all(dir, ec);
    });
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

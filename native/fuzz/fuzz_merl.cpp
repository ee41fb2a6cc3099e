// libFuzzer harness: the MERL .binary reader (header and size validation, value decoding). The
// input is checked as a whole file, then read as stored float64 values decoded per channel.
#include <cmath>
#include <cstdint>
#include <cstring>

#include "brdfmix/base/error.h"
#include "brdfmix/io/merl_io.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  try {
    brdfmix::validate_merl(data, size, "fuzz.binary");
  } catch (const brdfmix::FormatError&) {
  }
  for (size_t i = 0; i + 8 <= size; i += 8) {
    double stored;
    std::memcpy(&stored, data + i, 8);
    float physical = -1.0f;
    const bool valid = brdfmix::decode_merl_value(stored, int((i / 8) % 3), physical);
    // A valid sample is a finite, non-negative float; an invalid one reads as 0.
    if (valid ? !(std::isfinite(physical) && physical >= 0.0f) : physical != 0.0f) __builtin_trap();
  }
  return 0;
}

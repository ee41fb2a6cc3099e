// libFuzzer harness: the NBRDF reader (.json architecture + .h5 weights, through brdfmix's own
// HDF5 subset reader, nbrdf_hdf5.h). Input: a 4-byte little-endian length n, then n bytes of .json, then the .h5 bytes.
#include <cstdint>
#include <string>

#include "brdfmix/base/error.h"
#include "brdfmix/io/nbrdf.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 4) return 0;
  const uint32_t n = uint32_t(data[0]) | uint32_t(data[1]) << 8 | uint32_t(data[2]) << 16 | uint32_t(data[3]) << 24;
  const size_t json_size = n < size - 4 ? n : size - 4;
  const std::string json(reinterpret_cast<const char*>(data + 4), json_size);
  const std::string h5(reinterpret_cast<const char*>(data + 4 + json_size), size - 4 - json_size);
  try {
    const brdfmix::NbrdfNetwork net = brdfmix::NbrdfNetwork::from_bytes(h5, json, "fuzz.h5", "fuzz.json");
    // A network that loads is usable: one evaluation must not fault.
    const auto out = net.evaluate({0.3}, {0.2}, {1.0});
    if (out.rgb.size() != 3) __builtin_trap();
  } catch (const brdfmix::Error&) {
  }
  return 0;
}

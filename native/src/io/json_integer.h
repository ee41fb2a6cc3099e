#pragma once
// Integers read from JSON files (NBRDF .json, LUT sidecars): private to src/, as nlohmann is not part
// of the public headers. nlohmann's get<int>() converts a floating-point number with a plain cast,
// which is undefined behaviour beyond the type's range (UBSan on a sidecar with n_lobes = 4.4e53, from
// fuzz_lut) and silently truncates 2.5 to 2; these take only a JSON integer that fits.
#include <cstdint>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "brdfmix/base/error.h"

namespace brdfmix {

/// v as Int, or FormatError "<what> must be an integer ..." / "... is out of range".
template <class Int>
Int json_integer(const nlohmann::json& v, const std::string& what) {
  static_assert(std::numeric_limits<Int>::is_integer && std::numeric_limits<Int>::is_signed, "a signed integer type");
  if (v.is_number_unsigned()) {
    const std::uint64_t u = v.get<std::uint64_t>();
    if (u <= static_cast<std::uint64_t>(std::numeric_limits<Int>::max())) return static_cast<Int>(u);
  } else if (v.is_number_integer()) {
    const std::int64_t i = v.get<std::int64_t>();
    if (i >= std::numeric_limits<Int>::min() && i <= std::numeric_limits<Int>::max()) return static_cast<Int>(i);
  } else {
    throw FormatError(what + " must be an integer, got " + (v.is_number() ? v.dump() : std::string(v.type_name())));
  }
  throw FormatError(what + " = " + v.dump() + " is out of range");
}

/// A JSON array of integers (FormatError naming the element otherwise).
template <class Int>
std::vector<Int> json_integers(const nlohmann::json& v, const std::string& what) {
  if (!v.is_array()) throw FormatError(what + " must be an array of integers, got " + std::string(v.type_name()));
  std::vector<Int> out;
  out.reserve(v.size());
  for (std::size_t i = 0; i < v.size(); ++i)
    out.push_back(json_integer<Int>(v[i], what + "[" + std::to_string(i) + "]"));
  return out;
}

}  // namespace brdfmix

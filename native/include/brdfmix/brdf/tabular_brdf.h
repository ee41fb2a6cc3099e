#pragma once
// A tabular isotropic BRDF on the MERL grid: float32 physical values (1/sr), channel-major
// [channel][theta_h][theta_d][phi_d], plus a validity mask per angular sample. An invalid sample
// (MERL stores a negative number; NaN/inf in any channel) is carried in the mask and never used as
// a number; its stored values are 0.
#include <cstdint>
#include <vector>

#include "brdfmix/brdf/merl_grid.h"

namespace brdfmix {

struct TabularBrdf {
  std::vector<float> values;   ///< #kValues, channel-major: values[c * kSamples + sample_index(...)]
  std::vector<uint8_t> valid;  ///< #kSamples, 1 = valid in all three channels

  TabularBrdf() : values(merl::kValues, 0.0f), valid(merl::kSamples, 1) {}

  float& at(int c, std::size_t sample) { return values[std::size_t(c) * merl::kSamples + sample]; }
  float at(int c, std::size_t sample) const { return values[std::size_t(c) * merl::kSamples + sample]; }

  /// Number of valid angular samples.
  std::size_t valid_count() const;

  enum class Lookup { MerlBin, Trilinear };
  /// RGB value for local directions wi, wo (unit, z = normal). MerlBin reproduces MERL's reader
  /// (floor of the warped bin coordinate); Trilinear interpolates between bin starts and skips
  /// invalid corners (renormalising the weights). Returns false when no valid sample contributes.
  bool lookup(const double wi[3], const double wo[3], Lookup mode, float rgb[3]) const;
};

}  // namespace brdfmix

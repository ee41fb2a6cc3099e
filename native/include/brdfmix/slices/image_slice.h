#pragma once
// Burley's image slice (docs/PIPELINE.md §1): the BRDF at phi_d = 90 deg over theta_h (columns,
// 0 -> 90 deg left to right) and theta_d (rows, 0 at top -> 90 deg at bottom), RGB.
// Layout of every slice here: row-major [row = theta_d][col = theta_h][channel] (HWC).
#include <cstdint>
#include <vector>

#include "brdfmix/brdf/merl_grid.h"

namespace brdfmix {

/// The phi_d = 90 deg plane of a MERL-grid table (phi_d bin 90): 90 x 90 x 3, HWC as above, with a
/// validity mask per pixel. Every source can produce it without building its full table.
struct SlicePlane {
  static constexpr int kPhiDBin = merl::kPhiD / 2;  // phi_d = 90 deg
  std::vector<float> rgb = std::vector<float>(std::size_t(merl::kThetaD) * merl::kThetaH * 3, 0.0f);
  std::vector<uint8_t> valid = std::vector<uint8_t>(std::size_t(merl::kThetaD) * merl::kThetaH, 1);
};

/// Slice resolution: native = 90 x 90 on the MERL bins (no resampling); uniform N = N x N at
/// uniform angles in [0, 90] deg (both ends included), interpolated between bins.
struct SliceSpec {
  int resolution = 0;  ///< 0 = native, otherwise N >= 2
  bool is_native() const { return resolution == 0; }
  int rows() const { return is_native() ? merl::kThetaD : resolution; }
  int cols() const { return is_native() ? merl::kThetaH : resolution; }
  std::size_t features() const { return std::size_t(rows()) * cols() * 3; }
};

struct ImageSlice {
  int rows = 0, cols = 0;
  std::vector<float> rgb;      ///< rows * cols * 3, HWC
  std::vector<uint8_t> valid;  ///< rows * cols
};

/// Builds a slice of the requested resolution from the phi_d = 90 deg plane. Uniform slices
/// interpolate bilinearly in bin coordinates (theta_h through MERL's square-root warp), using only
/// valid corners; a pixel with no valid corner is invalid. Throws InvalidArgument for N < 2 or
/// N > 4096.
ImageSlice make_image_slice(const SlicePlane& plane, const SliceSpec& spec);

}  // namespace brdfmix

#include "brdfmix/io/material.h"

namespace brdfmix {

SlicePlane slice_plane_of(const TabularBrdf& table) {
  SlicePlane plane;
  for (int td = 0; td < merl::kThetaD; ++td)
    for (int th = 0; th < merl::kThetaH; ++th) {
      const std::size_t s = merl::sample_index(th, td, SlicePlane::kPhiDBin);
      const std::size_t px = std::size_t(td) * merl::kThetaH + th;
      plane.valid[px] = table.valid[s];
      for (int c = 0; c < 3; ++c) plane.rgb[px * 3 + c] = table.valid[s] ? table.at(c, s) : 0.0f;
    }
  return plane;
}

SlicePlane Material::slice_plane() const { return slice_plane_of(table()); }

}  // namespace brdfmix

// The MERL grid constants and coordinate conversions.
#include <pybind11/stl.h>

#include <array>

#include "bindings.h"
#include "brdfmix/brdf/merl_grid.h"

namespace brdfmix {
namespace python {

void bind_grid(py::module_& m) {
  m.attr("THETA_H_BINS") = merl::kThetaH;
  m.attr("THETA_D_BINS") = merl::kThetaD;
  m.attr("PHI_D_BINS") = merl::kPhiD;
  m.attr("MERL_CHANNEL_SCALE") = py::make_tuple(merl::kChannelScale[0], merl::kChannelScale[1], merl::kChannelScale[2]);
  m.def(
      "half_diff_from_directions",
      [](std::array<double, 3> wi, std::array<double, 3> wo) {
        const auto r = merl::half_diff_from_directions(wi.data(), wo.data());
        return py::make_tuple(r.theta_h, r.phi_h, r.theta_d, r.phi_d);
      },
      py::arg("wi"), py::arg("wo"), "Rusinkiewicz angles (theta_h, phi_h, theta_d, phi_d) of unit directions.");
  m.def(
      "directions_from_half_diff",
      [](double th, double ph, double td, double pd) {
        std::array<double, 3> wi{}, wo{};
        merl::directions_from_half_diff(th, ph, td, pd, wi.data(), wo.data());
        return py::make_tuple(wi, wo);
      },
      py::arg("theta_h"), py::arg("phi_h"), py::arg("theta_d"), py::arg("phi_d"));
}

}  // namespace python
}  // namespace brdfmix

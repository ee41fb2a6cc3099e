// Neural-BRDF networks (nbrdf.h): the decoded weights, evaluation at given angles and full tabulation, for tests and
// the Python API. Each call loads the network from its file.
#include <pybind11/numpy.h>

#include <string>
#include <vector>

#include "bindings.h"
#include "brdfmix/brdf/merl_grid.h"
#include "brdfmix/io/nbrdf.h"
#include "brdfmix/io/nbrdf_kernel.h"

namespace brdfmix {
namespace python {

namespace {
using DoubleArray = py::array_t<double, py::array::c_style | py::array::forcecast>;

std::vector<double> to_vector(const DoubleArray& a) { return std::vector<double>(a.data(), a.data() + a.size()); }
}  // namespace

void bind_nbrdf(py::module_& m) {
  m.def(
      "nbrdf_kernel", [] { return std::string(nbrdf_kernel_name(nbrdf_active_kernel())); },
      "The forward-pass kernel NBRDF tabulation uses now: 'avx2' (the CPU has AVX2 + FMA) or 'portable'\n"
      "(other CPUs, or the environment variable BRDFMIX_SIMD=off).");
  m.def(
      "nbrdf_evaluate",
      [](const std::string& h5_path, const DoubleArray& theta_h, const DoubleArray& theta_d, const DoubleArray& phi_d) {
        std::vector<double> th = to_vector(theta_h), td = to_vector(theta_d), pd = to_vector(phi_d);
        NbrdfEvaluation e;
        {
          py::gil_scoped_release release;
          e = NbrdfNetwork::load(h5_path).evaluate(th, td, pd);
        }
        const py::ssize_t n = py::ssize_t(e.valid.size());
        return to_numpy(std::move(e.rgb), {n, 3});
      },
      py::arg("h5_path"), py::arg("theta_h"), py::arg("theta_d"), py::arg("phi_d"),
      "BRDF values (1/sr) of the network NAME.h5 (+ NAME.json) at angle arrays of one length (radians,\n"
      "flattened): (n, 3) float32, max(network output, 0); NaN rows where the output is not finite.");
  m.def(
      "nbrdf_weights",
      [](const std::string& h5_path) {
        NbrdfNetwork net = [&] {
          py::gil_scoped_release release;
          return NbrdfNetwork::load(h5_path);
        }();
        py::list out;
        const auto add = [&](const auto& a, std::vector<py::ssize_t> shape) {
          out.append(to_numpy(std::vector<float>(a.data(), a.data() + a.size()), std::move(shape)));
        };
        add(net.W1(), {net.W1().rows(), net.W1().cols()});
        add(net.b1(), {net.b1().size()});
        add(net.W2(), {net.W2().rows(), net.W2().cols()});
        add(net.b2(), {net.b2().size()});
        add(net.W3(), {net.W3().rows(), net.W3().cols()});
        add(net.b3(), {net.b3().size()});
        return out;
      },
      py::arg("h5_path"),
      "The weights of the network NAME.h5 (+ NAME.json) as brdfmix decodes them: [kernel 1, bias 1,\n"
      "kernel 2, bias 2, kernel 3, bias 3], float32, kernels input-major (6 x 21, 21 x 21, 21 x 3).");
  m.def(
      "nbrdf_table",
      [](const std::string& h5_path, bool return_clamped) -> py::object {
        NbrdfTable t;
        {
          py::gil_scoped_release release;
          t = NbrdfNetwork::load(h5_path).tabulate();
        }
        const std::size_t clamped = t.clamped;
        py::array_t<float> values = to_numpy(std::move(t.table.values), {3, merl::kThetaH, merl::kThetaD, merl::kPhiD});
        py::array_t<uint8_t> valid = to_numpy(std::move(t.table.valid), {merl::kThetaH, merl::kThetaD, merl::kPhiD});
        if (return_clamped) return py::make_tuple(values, valid, clamped);
        return py::make_tuple(values, valid);
      },
      py::arg("h5_path"), py::arg("return_clamped") = false,
      "The network tabulated on the MERL grid: (values (3, 90, 90, 180) float32 channel-major, clamped at 0,\n"
      "valid (90, 90, 180) uint8) [, number of samples clamped from < 0 when return_clamped].");
}

}  // namespace python
}  // namespace brdfmix

// New materials as weighted sums of tables, and the masked RMSE smoothness measure (docs/PIPELINE.md §5-§6).
#include <pybind11/eigen.h>
#include <pybind11/stl.h>

#include <string>

#include "bindings.h"
#include "brdfmix/base/error.h"
#include "brdfmix/create/blend.h"
#include "brdfmix/create/masked_rmse.h"

namespace brdfmix {
namespace python {
namespace {

using Values = TableValues;  // used in place, not copied (bindings.h)
using Mask = TableMask;
using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// A MaskedRmse method of two (values, valid) tables as a binding: the arrays checked, the GIL released.
template <typename Result>
auto of_two_tables(Result (MaskedRmse::*method)(const float*, const uint8_t*, const float*, const uint8_t*) const) {
  return [method](const MaskedRmse& r, const Values& av, const Mask& am, const Values& bv, const Mask& bm) {
    check_table_arrays(av, am, "first table");
    check_table_arrays(bv, bm, "second table");
    py::gil_scoped_release release;
    return (r.*method)(av.data(), am.data(), bv.data(), bm.data());
  };
}

struct Tables {
  std::vector<Values> values;  // keep the (possibly converted) arrays alive
  std::vector<Mask> valid;
  std::vector<const float*> vp;
  std::vector<const uint8_t*> mp;
};

Tables tables_from_lists(const py::sequence& values, const py::sequence& valid) {
  if (py::len(values) != py::len(valid))
    throw InvalidArgument("got " + std::to_string(py::len(values)) + " tables but " + std::to_string(py::len(valid)) +
                          " masks");
  Tables t;
  for (std::size_t k = 0; k < py::len(values); ++k) {
    t.values.push_back(Values::ensure(values[k]));
    t.valid.push_back(Mask::ensure(valid[k]));
    if (!t.values.back() || !t.valid.back())
      throw InvalidArgument("table " + std::to_string(k) + " is not a numeric array");
    check_table_arrays(t.values.back(), t.valid.back(), "table " + std::to_string(k));
    t.vp.push_back(t.values.back().data());
    t.mp.push_back(t.valid.back().data());
  }
  return t;
}

py::tuple gram_to_python(const CenteredGram& g) {
  const Eigen::Index K = g.G[0].rows();
  py::array_t<double> G({py::ssize_t(3), py::ssize_t(K), py::ssize_t(K)});
  auto r = G.mutable_unchecked<3>();
  for (int c = 0; c < 3; ++c)
    for (Eigen::Index i = 0; i < K; ++i)
      for (Eigen::Index j = 0; j < K; ++j) r(c, i, j) = g.G[c](i, j);
  return py::make_tuple(G, g.count);
}

CenteredGram gram_from_python(const py::array_t<double, py::array::c_style | py::array::forcecast>& G,
                              std::size_t count) {
  if (G.ndim() != 3 || G.shape(0) != 3 || G.shape(1) != G.shape(2))
    throw InvalidArgument("Gram matrices must have shape (3, K, K)");
  CenteredGram g;
  g.count = count;
  const auto r = G.unchecked<3>();
  for (int c = 0; c < 3; ++c) {
    g.G[c].resize(G.shape(1), G.shape(2));
    for (py::ssize_t i = 0; i < G.shape(1); ++i)
      for (py::ssize_t j = 0; j < G.shape(2); ++j) g.G[c](i, j) = r(c, i, j);
  }
  return g;
}

}  // namespace

void bind_blend(py::module_& m) {
  m.def(
      "blend_tables",
      [](const py::sequence& values, const py::sequence& valid, const std::vector<double>& weights) {
        Tables t = tables_from_lists(values, valid);
        std::vector<float> out(merl::kValues);
        std::vector<uint8_t> ok(merl::kSamples);
        {
          py::gil_scoped_release release;
          blend_tables(t.vp, t.mp, weights, out.data(), ok.data());
        }
        return py::make_tuple(to_numpy(std::move(out), {3, merl::kThetaH, merl::kThetaD, merl::kPhiD}),
                              to_numpy(std::move(ok), {merl::kThetaH, merl::kThetaD, merl::kPhiD}));
      },
      py::arg("values"), py::arg("valid"), py::arg("weights"),
      "Weighted sum of tables: values = list of (3, 90, 90, 180) float32, valid = list of (90, 90, 180) uint8,\n"
      "weights >= 0 summing to 1. Masks are intersected; invalid samples hold 0. -> (values, valid)");

  py::class_<MaskedRmse>(
      m, "MaskedRmse",
      "RMSE between tables over valid samples, skipping theta_i/theta_o > 80 deg, wi-wo angle < 3 deg\n"
      "(retro-reflection) and theta_d > 70 deg; per channel, averaged over RGB (docs/PIPELINE.md §6).")
      .def(py::init<double, double, double>(), py::arg("max_theta_io_deg") = 80.0, py::arg("retro_deg") = 3.0,
           py::arg("max_theta_d_deg") = 70.0)
      .def_property_readonly("mask",
                             [](const MaskedRmse& r) {
                               std::vector<uint8_t> m = r.geometric_mask();
                               return to_numpy(std::move(m), {merl::kThetaH, merl::kThetaD, merl::kPhiD});
                             })
      .def_property_readonly("count", &MaskedRmse::geometric_count)
      .def("per_channel", of_two_tables(&MaskedRmse::per_channel), py::arg("a_values"), py::arg("a_valid"),
           py::arg("b_values"), py::arg("b_valid"))
      .def("rmse", of_two_tables<double>(&MaskedRmse::rmse), py::arg("a_values"), py::arg("a_valid"),
           py::arg("b_values"), py::arg("b_valid"))
      .def(
          "gram",
          [](const MaskedRmse& r, const py::sequence& values, const py::sequence& valid) {
            Tables t = tables_from_lists(values, valid);
            CenteredGram g;
            {
              py::gil_scoped_release release;
              g = r.gram(t.vp, t.mp);
            }
            return gram_to_python(g);
          },
          py::arg("values"), py::arg("valid"),
          "(G (3, K, K), count): inner products of (T_k - T_0) per channel over the common mask of all K tables")
      .def_static(
          "consecutive_rmse",
          [](const py::array_t<double, py::array::c_style | py::array::forcecast>& G, std::size_t count,
             const RowMatrix& W) { return MaskedRmse::consecutive_rmse(gram_from_python(G, count), W); },
          py::arg("G"), py::arg("count"), py::arg("weights"),
          "RMSE between consecutive blends (rows of weights (S, K), each summing to 1) from gram(): (S-1,)");
}

}  // namespace python
}  // namespace brdfmix

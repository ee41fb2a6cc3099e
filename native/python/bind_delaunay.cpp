// d-dimensional Delaunay triangulation (brdfmix/create/delaunay_d.h): construction, simplices, location.
#include <pybind11/eigen.h>
#include <pybind11/stl.h>

#include "bindings.h"
#include "brdfmix/create/delaunay_d.h"

namespace brdfmix {
namespace python {

void bind_delaunay(py::module_& m) {
  using RowMatrixXd = DelaunayD::RowMatrixXd;
  py::class_<DelaunayD>(m, "Delaunay",
                        "Delaunay triangulation (CGAL, dD) of #N by #h points, in their affine hull when "
                        "they span fewer than h dimensions.")
      .def(py::init<const RowMatrixXd&, double>(), py::arg("points"), py::arg("rank_tolerance") = 1e-10,
           py::call_guard<py::gil_scoped_release>())
      .def_property_readonly("dimension", &DelaunayD::dimension, "affine dimension d of the points")
      .def_property_readonly("ambient_dimension", &DelaunayD::ambient_dimension)
      .def_property_readonly("n_points", &DelaunayD::num_points)
      .def_property_readonly("n_simplices", &DelaunayD::num_simplices)
      .def_property_readonly(
          "simplices",
          [](const DelaunayD& t) { return Eigen::Matrix<std::int64_t, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>(t.simplices().cast<std::int64_t>()); },
          "#S by d+1 vertex indices into the original points (rows sorted)")
      .def_property_readonly(
          "neighbors",
          [](const DelaunayD& t) { return Eigen::Matrix<std::int64_t, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>(t.neighbours().cast<std::int64_t>()); },
          "#S by d+1: simplex opposite vertex k, -1 on the hull")
      .def_property_readonly(
          "duplicates",
          [](const DelaunayD& t) {
            std::vector<std::pair<int, int>> out;
            for (const auto& d : t.duplicates()) out.emplace_back(d.index, d.kept);
            return out;
          },
          "list of (dropped index, kept index) for points that coincide with an earlier one")
      .def(
          "locate",
          [](const DelaunayD& t, const Eigen::VectorXd& q, bool project_outside) {
            const DelaunayLocation r = t.locate(q, project_outside);
            return py::make_tuple(r.simplex, Eigen::Matrix<std::int64_t, Eigen::Dynamic, 1>(r.vertices.cast<std::int64_t>()),
                                  r.barycentric, r.projection_distance);
          },
          py::arg("q"), py::arg("project_outside") = false,
          "(simplex_id, vertex_indices, barycentric, projection_distance) of the simplex containing q")
      .def(
          "locate_many",
          [](const DelaunayD& t, const RowMatrixXd& Q, bool project_outside) {
            DelaunayLocations r;
            {
              py::gil_scoped_release release;
              r = t.locate_many(Q, project_outside);
            }
            return py::make_tuple(r.simplex, Eigen::Matrix<std::int64_t, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>(r.vertices.cast<std::int64_t>()),
                                  r.barycentric, r.projection_distance);
          },
          py::arg("Q"), py::arg("project_outside") = false,
          "locate() for each row of Q: (simplex_ids #M, vertices #M by d+1, barycentric #M by d+1, "
          "projection_distance #M)");
}

}  // namespace python
}  // namespace brdfmix

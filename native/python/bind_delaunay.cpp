// d-dimensional Delaunay triangulation (brdfmix/create/delaunay_d.h): construction, simplices, location.
#include <pybind11/eigen.h>
#include <pybind11/stl.h>

#include <optional>

#include "bindings.h"
#include "brdfmix/create/delaunay_d.h"

namespace brdfmix {
namespace python {
namespace {

using RowMatrixXd = DelaunayD::RowMatrixXd;
using Int64Rows = Eigen::Matrix<std::int64_t, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using Int64Vector = Eigen::Matrix<std::int64_t, Eigen::Dynamic, 1>;

// What Delaunay and DelaunayLP share: the constructor and the point set's properties.
template <class T>
py::class_<T> bind_point_set(py::module_& m, const char* name, const char* doc) {
  py::class_<T> c(m, name, doc);
  c.def(py::init<const RowMatrixXd&, double>(), py::arg("points"), py::arg("rank_tolerance") = 1e-10,
        py::call_guard<py::gil_scoped_release>())
      .def_property_readonly("dimension", &T::dimension, "affine dimension d of the points")
      .def_property_readonly("ambient_dimension", &T::ambient_dimension)
      .def_property_readonly("n_points", &T::num_points)
      .def_property_readonly(
          "duplicates",
          [](const T& t) {
            std::vector<std::pair<int, int>> out;
            for (const auto& d : t.duplicates()) out.emplace_back(d.index, d.kept);
            return out;
          },
          "list of (dropped index, kept index) for points that coincide with an earlier one");
  return c;
}

}  // namespace

void bind_delaunay(py::module_& m) {
  bind_point_set<DelaunayD>(m, "Delaunay",
                            "Delaunay triangulation (CGAL, dD) of #N by #h points, in their affine hull when "
                            "they span fewer than h dimensions.")
      .def_property_readonly("n_simplices", &DelaunayD::num_simplices)
      .def_property_readonly(
          "simplices", [](const DelaunayD& t) { return Int64Rows(t.simplices().cast<std::int64_t>()); },
          "#S by d+1 vertex indices into the original points (rows sorted)")
      .def_property_readonly(
          "neighbors", [](const DelaunayD& t) { return Int64Rows(t.neighbours().cast<std::int64_t>()); },
          "#S by d+1: simplex opposite vertex k, -1 on the hull")
      .def(
          "locate",
          [](const DelaunayD& t, const Eigen::VectorXd& q, bool project_outside) {
            const DelaunayLocation r = t.locate(q, project_outside);
            return py::make_tuple(r.simplex, Int64Vector(r.vertices.cast<std::int64_t>()), r.barycentric,
                                  r.projection_distance);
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
            return py::make_tuple(r.simplex, Int64Rows(r.vertices.cast<std::int64_t>()), r.barycentric,
                                  r.projection_distance);
          },
          py::arg("Q"), py::arg("project_outside") = false,
          "locate() for each row of Q: (simplex_ids #M, vertices #M by d+1, barycentric #M by d+1, "
          "projection_distance #M)");

  bind_point_set<DelaunayLP>(m, "DelaunayLP",
                             "Delaunay point location without the triangulation (exact LP over the lifted "
                             "points, CGAL's QP solver): the same simplices and weights as Delaunay.")
      .def(
          "locate",
          [](const DelaunayLP& t, const Eigen::VectorXd& q, bool project_outside, std::optional<Eigen::VectorXi> hint) {
            DelaunayLocation r;
            {
              py::gil_scoped_release release;
              r = t.locate(q, project_outside, hint ? &*hint : nullptr);
            }
            return py::make_tuple(Int64Vector(r.vertices.cast<std::int64_t>()), r.barycentric, r.projection_distance);
          },
          py::arg("q"), py::arg("project_outside") = false, py::arg("hint") = py::none(),
          "(vertex_indices sorted, barycentric, projection_distance) of the Delaunay simplex containing q; "
          "hint: a previous result's vertex_indices (skips the LP when q is well inside that simplex)")
      .def(
          "locate_many",
          [](const DelaunayLP& t, const RowMatrixXd& Q, bool project_outside) {
            DelaunayLocations r;
            {
              py::gil_scoped_release release;
              r = t.locate_many(Q, project_outside);
            }
            return py::make_tuple(Int64Rows(r.vertices.cast<std::int64_t>()), r.barycentric, r.projection_distance);
          },
          py::arg("Q"), py::arg("project_outside") = false,
          "locate() for each row of Q, each hinted by the previous row: (vertices #M by d+1, "
          "barycentric #M by d+1, projection_distance #M)");
}

}  // namespace python
}  // namespace brdfmix

// Dimensionality reduction, kNN graphs and shortest paths (docs/PIPELINE.md §3, graph part of §4).
#include <pybind11/eigen.h>
#include <pybind11/functional.h>
#include <pybind11/stl.h>

#include <string>
#include <vector>

#include "bindings.h"
#include "brdfmix/base/error.h"
#include "brdfmix/reduce/classical_mds.h"
#include "brdfmix/reduce/isomap.h"
#include "brdfmix/reduce/knn_graph.h"
#include "brdfmix/reduce/lle.h"
#include "brdfmix/reduce/pca.h"
#include "brdfmix/reduce/reduction_error.h"
#include "brdfmix/reduce/reduction_sweep.h"

namespace brdfmix {
namespace python {

namespace {

using Data = Eigen::Ref<const RowMatrixXd>;
using Release = py::call_guard<py::gil_scoped_release>;

py::tuple graph_to_csr(KnnGraph&& g) {
  return py::make_tuple(to_numpy(std::move(g.indptr), {static_cast<py::ssize_t>(g.n_nodes) + 1}),
                        to_numpy(std::move(g.indices), {static_cast<py::ssize_t>(g.indices.size())}),
                        to_numpy(std::move(g.weights), {static_cast<py::ssize_t>(g.weights.size())}));
}

KnnGraph csr_to_graph(py::array_t<int, py::array::c_style | py::array::forcecast> indptr,
                      py::array_t<int, py::array::c_style | py::array::forcecast> indices,
                      py::array_t<double, py::array::c_style | py::array::forcecast> weights) {
  if (indptr.ndim() != 1 || indices.ndim() != 1 || weights.ndim() != 1)
    throw InvalidArgument("indptr, indices and weights must be 1-D arrays (scipy CSR layout)");
  const int n = static_cast<int>(indptr.size()) - 1;
  return graph_from_csr(n, std::vector<int>(indptr.data(), indptr.data() + indptr.size()),
                        std::vector<int>(indices.data(), indices.data() + indices.size()),
                        std::vector<double>(weights.data(), weights.data() + weights.size()));
}

// Wraps a Python callable as a ProgressCallback: takes the GIL, calls cb(fraction, status);
// a return of False cancels (None or anything truthy continues).
ProgressCallback wrap_progress(const py::object& cb) {
  if (cb.is_none()) return {};
  return [cb](double fraction, const std::string& status) {
    py::gil_scoped_acquire gil;
    const py::object r = cb(fraction, status);
    return r.is_none() || r.cast<bool>();
  };
}

py::dict grid_to_dict(const ReductionGrid& g) {
  py::dict d;
  d["method"] = g.method;
  d["criterion"] = g.criterion;
  d["components"] = g.components;
  d["neighbors"] = g.neighbors;
  d["error"] = RowMatrixXd(g.error);
  d["best_components"] = g.best_components;
  d["best_neighbors"] = g.best_neighbors;
  d["best_error"] = g.best_error;
  d["disconnected_neighbors"] = g.disconnected_neighbors;
  d["disconnected_cells"] = g.disconnected_cells;
  return d;
}

}  // namespace

void bind_reduction(py::module_& m) {
  m.def(
      "pca",
      [](Data X, int n_components) {
        Eigen::VectorXd var;
        RowMatrixXd Y = pca(X, n_components, &var);
        return std::make_pair(Y, var);  // converted after the GIL is taken back
      },
      py::arg("X"), py::arg("n_components"), Release(),
      "PCA scores of the rows of X (N x D): returns (scores N x n_components, explained_variance).");
  m.def(
      "classical_mds",
      [](Data X, int n_components, const std::string& dissimilarity) -> RowMatrixXd {
        if (dissimilarity == "precomputed") return classical_mds(Eigen::MatrixXd(X), n_components);
        if (dissimilarity == "euclidean") {
          check_data(X);
          return classical_mds(pairwise_distances(X), n_components);
        }
        throw InvalidArgument("dissimilarity must be 'euclidean' or 'precomputed', got '" + dissimilarity + "'");
      },
      py::arg("X"), py::arg("n_components"), py::arg("dissimilarity") = "euclidean", Release(),
      "Classical (Torgerson) MDS of data X (dissimilarity='euclidean') or of an N x N distance matrix "
      "(dissimilarity='precomputed').");
  m.def(
      "isomap",
      [](Data X, int n_components, int n_neighbors) -> RowMatrixXd { return isomap(X, n_components, n_neighbors); },
      py::arg("X"), py::arg("n_components"), py::arg("n_neighbors"), Release(),
      "Isomap embedding (symmetric kNN graph, Dijkstra geodesics, classical MDS); GeometryError if the graph is "
      "disconnected.");
  m.def(
      "lle",
      [](Data X, int n_components, int n_neighbors, double reg) {
        LleResult r = lle(X, n_components, n_neighbors, reg);
        return std::make_pair(RowMatrixXd(r.embedding), r.reconstruction_error);
      },
      py::arg("X"), py::arg("n_components"), py::arg("n_neighbors"), py::arg("reg") = 1e-3, Release(),
      "Standard LLE: returns (embedding N x n_components, reconstruction_error).");
  m.def(
      "knn_graph",
      [](Data X, int n_neighbors, bool dense) -> py::object {
        KnnGraph g;
        {
          py::gil_scoped_release release;
          g = knn_graph(X, n_neighbors);
        }
        if (!dense) return graph_to_csr(std::move(g));
        RowMatrixXd A = RowMatrixXd::Zero(g.n_nodes, g.n_nodes);  // 0 = no edge, as scipy's dense form
        for (int i = 0; i < g.n_nodes; ++i)
          for (int e = g.indptr[static_cast<std::size_t>(i)]; e < g.indptr[static_cast<std::size_t>(i) + 1]; ++e)
            A(i, g.indices[static_cast<std::size_t>(e)]) = g.weights[static_cast<std::size_t>(e)];
        return py::cast(A);
      },
      py::arg("X"), py::arg("n_neighbors"), py::arg("dense") = false,
      "Symmetric kNN graph of the rows of X. dense=False: scipy CSR arrays (indptr, indices, weights), i.e. "
      "scipy.sparse.csr_matrix((weights, indices, indptr), shape=(N, N)); dense=True: N x N edge lengths, 0 = no "
      "edge.");
  m.def(
      "connected_components",
      [](Data X, int n_neighbors) {
        std::vector<int> labels;
        int c = 0;
        {
          py::gil_scoped_release release;
          c = connected_components(knn_graph(X, n_neighbors), &labels);
        }
        return py::make_tuple(c, to_numpy(std::move(labels), {static_cast<py::ssize_t>(X.rows())}));
      },
      py::arg("X"), py::arg("n_neighbors"), "(n_components, labels) of the symmetric kNN graph of X.");
  m.def(
      "dijkstra",
      [](py::array_t<int, py::array::c_style | py::array::forcecast> indptr,
         py::array_t<int, py::array::c_style | py::array::forcecast> indices,
         py::array_t<double, py::array::c_style | py::array::forcecast> weights, int source) {
        const KnnGraph g = csr_to_graph(indptr, indices, weights);
        std::vector<double> dist;
        std::vector<int> pred;
        {
          py::gil_scoped_release release;
          dijkstra(g, source, &dist, &pred);
        }
        const auto n = static_cast<py::ssize_t>(g.n_nodes);
        return py::make_tuple(to_numpy(std::move(dist), {n}), to_numpy(std::move(pred), {n}));
      },
      py::arg("indptr"), py::arg("indices"), py::arg("weights"), py::arg("source"),
      "Single-source Dijkstra on a CSR graph: (distances with inf if unreachable, predecessors with -1).");
  m.def(
      "shortest_path",
      [](Data X, int n_neighbors, int source, int target) {
        ShortestPath p = shortest_path(knn_graph(X, n_neighbors), source, target);
        return std::make_pair(p.nodes, p.length);
      },
      py::arg("X"), py::arg("n_neighbors"), py::arg("source"), py::arg("target"), Release(),
      "Shortest path between rows source and target of X on the symmetric kNN graph: (node list, length).");
  m.def(
      "all_pairs_shortest_paths",
      [](Data X, int n_neighbors) -> RowMatrixXd { return all_pairs_shortest_paths(knn_graph(X, n_neighbors)); },
      py::arg("X"), py::arg("n_neighbors"), Release(),
      "N x N geodesic distances on the symmetric kNN graph of X; GeometryError if disconnected.");
  m.def(
      "graph_all_pairs_shortest_paths",
      [](py::array_t<int, py::array::c_style | py::array::forcecast> indptr,
         py::array_t<int, py::array::c_style | py::array::forcecast> indices,
         py::array_t<double, py::array::c_style | py::array::forcecast> weights) -> RowMatrixXd {
        const KnnGraph g = csr_to_graph(indptr, indices, weights);
        py::gil_scoped_release release;
        return all_pairs_shortest_paths(g);
      },
      py::arg("indptr"), py::arg("indices"), py::arg("weights"), "All-pairs shortest paths of a CSR graph.");
  m.def("reduction_error", &reduction_error, py::arg("X"), py::arg("Y"), py::arg("n_neighbors"), Release(),
        "||G - G~||_inf / ||G||_inf of the kNN-graph geodesics of X and of its embedding Y.");
  m.def(
      "reduction_sweep",
      [](Data X, std::vector<std::string> methods, std::pair<int, int> components, std::pair<int, int> neighbors,
         std::pair<int, int> lle_components, std::pair<int, int> lle_neighbors, double reg, py::object progress,
         std::string apsp) {
        ReductionSweepOptions opt;
        opt.apsp = std::move(apsp);
        opt.methods = std::move(methods);
        std::tie(opt.min_components, opt.max_components) = components;
        std::tie(opt.min_neighbors, opt.max_neighbors) = neighbors;
        std::tie(opt.lle_min_components, opt.lle_max_components) = lle_components;
        std::tie(opt.lle_min_neighbors, opt.lle_max_neighbors) = lle_neighbors;
        opt.reg = reg;
        const ProgressCallback cb = wrap_progress(progress);
        ReductionSweepResult r;
        {
          py::gil_scoped_release release;
          r = reduction_sweep(X, opt, cb);
        }
        py::dict out;
        for (const auto& g : r.grids) out[py::str(g.method)] = grid_to_dict(g);
        return out;
      },
      py::arg("X"), py::arg("methods") = std::vector<std::string>{"pca", "mds", "isomap", "lle"},
      py::arg("components") = std::make_pair(1, 10), py::arg("neighbors") = std::make_pair(1, 30),
      py::arg("lle_components") = std::make_pair(4, 10), py::arg("lle_neighbors") = std::make_pair(4, 10),
      py::arg("reg") = 1e-3, py::arg("progress") = py::none(), py::arg("apsp") = "auto",
      "The `auto` selection of docs/PIPELINE.md §3. Ranges are inclusive (min, max); apsp: 'auto' (Floyd-Warshall up "
      "to 700 materials, Dijkstra beyond), 'dijkstra' or 'floyd_warshall' (exact both; last bits differ). Returns "
      "{method: {components, "
      "neighbors, error (grid, NaN where disconnected), best_components, best_neighbors, best_error, "
      "disconnected_neighbors, disconnected_cells, criterion}}. progress(fraction, status) is called with the GIL "
      "held; returning False raises Cancelled.");
}

}  // namespace python
}  // namespace brdfmix

#pragma once
// Symmetric k-nearest-neighbour graph with Euclidean edge lengths, its connected components and
// shortest paths (Dijkstra). i ~ j when j is among the k nearest of i or i among the k nearest of
// j; ties in distance are broken by the smaller index, so the graph is deterministic.
#include <Eigen/Dense>
#include <string>
#include <vector>

#include "brdfmix/slices/pairwise_distances.h"

namespace brdfmix {

/// Undirected weighted graph in compressed sparse row form (both directions stored), laid out as
/// scipy.sparse.csr_matrix((weights, indices, indptr)). Neighbours of a node are sorted by index.
struct KnnGraph {
  int n_nodes = 0;
  int n_neighbors = 0;          ///< the k it was built with (0 if built otherwise); used in messages
  std::vector<int> indptr;      ///< #n_nodes+1 row offsets
  std::vector<int> indices;     ///< neighbour of each stored edge
  std::vector<double> weights;  ///< Euclidean length of each stored edge
};

/// For every point, the other points ordered by (distance, index).
/// @param[in] D  #N by #N symmetric distance (or squared distance) matrix
/// @param[in] max_neighbors  keep only the first m of each row (m = N-1 when < 1 or > N-1)
/// @return #N by #m matrix; row i lists the neighbours of i, nearest first
Eigen::MatrixXi neighbor_order(const Eigen::MatrixXd& D, int max_neighbors = 0);

/// Symmetric kNN graph from a neighbour order and the distances.
/// @param[in] order  #N by #m neighbour order (neighbor_order), m >= k
/// @param[in] D  #N by #N distances (edge weights are taken from here)
/// @param[in] n_neighbors  k, 1 <= k <= m
KnnGraph knn_graph_from_order(const Eigen::MatrixXi& order, const Eigen::MatrixXd& D, int n_neighbors);

/// Symmetric kNN graph of precomputed distances.
/// @param[in] D  #N by #N symmetric distances
/// @param[in] n_neighbors  k, 1 <= k <= N-1
KnnGraph knn_graph_from_distances(const Eigen::MatrixXd& D, int n_neighbors);

/// Symmetric kNN graph of the rows of X.
/// @param[in] X  #N by #D data (N >= 3, finite)
/// @param[in] n_neighbors  k, 1 <= k <= N-1
KnnGraph knn_graph(const Eigen::Ref<const RowMatrixXd>& X, int n_neighbors);

/// Builds a graph from scipy-style CSR arrays (validated: sizes, indices in range, weights >= 0
/// and finite). The graph is used as given (it is not symmetrised).
KnnGraph graph_from_csr(int n_nodes, std::vector<int> indptr, std::vector<int> indices, std::vector<double> weights);

/// Connected components (breadth-first search).
/// @param[in] g  graph
/// @param[out] labels  #n_nodes component of each node, numbered 0.. in order of first node
/// @return number of components
int connected_components(const KnnGraph& g, std::vector<int>* labels = nullptr);

/// Single-source Dijkstra (binary heap). Unreachable nodes get distance +inf and predecessor -1;
/// the source has predecessor -1.
/// @param[in] g  graph with non-negative weights
/// @param[in] source  0 <= source < n_nodes
/// @param[out] dist  #n_nodes shortest distances from source
/// @param[out] predecessors  #n_nodes previous node on a shortest path (may be null)
void dijkstra(const KnnGraph& g, int source, std::vector<double>* dist, std::vector<int>* predecessors = nullptr);

/// A shortest path between two nodes.
struct ShortestPath {
  std::vector<int> nodes;  ///< source, ..., target
  double length = 0.0;     ///< sum of edge weights along `nodes`
};

/// Shortest path from source to target (Dijkstra with path reconstruction). Throws GeometryError
/// naming k and the number of components when target is not reachable.
ShortestPath shortest_path(const KnnGraph& g, int source, int target);

/// How all-pairs shortest paths are computed. Both are exact; they differ only in rounding
/// (~1e-15 relative) because path lengths are summed in a different order.
enum class ApspMethod {
  kDijkstra,       ///< Dijkstra from every node (indexed 4-ary heap), O(N E log N); sources in parallel
  kFloydWarshall,  ///< dense O(N^3) with a vectorisable inner loop: faster for the small, fairly
                   ///< dense graphs of a reduction sweep (N ~ 100); single-threaded
};

/// Largest graph the automatic choice gives to Floyd-Warshall. Measured on kNN graphs (bench_apsp:
/// k = 8 and 30, thread CPU time, docs/BENCHMARKS.md): its vectorised O(N^3) loop is faster up to
/// N ~ 700 (and the thesis' N = 100 keeps the rounding docs/REPRODUCTION.md was computed with); at
/// N = 1,000 the pass no longer stays in cache and Dijkstra from every node is 1.05-1.9x faster.
constexpr int kFloydWarshallMaxNodes = 700;

/// The automatic choice: Floyd-Warshall up to kFloydWarshallMaxNodes nodes, Dijkstra beyond.
/// Depends only on the node count, so a database of a given size always takes the same path.
inline ApspMethod apsp_method_for(int n_nodes) {
  return n_nodes <= kFloydWarshallMaxNodes ? ApspMethod::kFloydWarshall : ApspMethod::kDijkstra;
}

/// All-pairs shortest-path distances. Throws GeometryError naming k and the number of
/// components when the graph is disconnected.
/// @return #n_nodes by #n_nodes; row s = distances from s (symmetric for a symmetric graph)
Eigen::MatrixXd all_pairs_shortest_paths(const KnnGraph& g, ApspMethod method = ApspMethod::kDijkstra);

/// As all_pairs_shortest_paths but returns false (and leaves G unspecified) when the graph is
/// disconnected, for sweeps that record disconnection instead of failing. Runs on the calling
/// thread only (the caller parallelises over graphs).
bool try_all_pairs_shortest_paths(const KnnGraph& g, Eigen::MatrixXd* G, ApspMethod method = ApspMethod::kDijkstra);

/// "the k=5 neighbour graph of 100 points has 3 connected components; increase n_neighbors".
std::string disconnected_message(const KnnGraph& g, int n_components, const char* what = "neighbour graph");

}  // namespace brdfmix

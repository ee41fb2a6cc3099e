#include "brdfmix/reduce/knn_graph.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <utility>

#include "brdfmix/base/error.h"
#include "brdfmix/base/parallel.h"

namespace brdfmix {

namespace {

void check_neighbors(int n_points, int n_neighbors) {
  if (n_neighbors < 1 || n_neighbors >= n_points)
    throw InvalidArgument("n_neighbors = " + std::to_string(n_neighbors) + " is out of range: with " +
                          std::to_string(n_points) + " points it must be in [1, " + std::to_string(n_points - 1) + "]");
}

void check_square_distances(const Eigen::MatrixXd& D) {
  if (D.rows() != D.cols())
    throw InvalidArgument("distance matrix must be square, got " + std::to_string(D.rows()) + " x " +
                          std::to_string(D.cols()));
  if (D.rows() < 2)
    throw InvalidArgument("distance matrix has " + std::to_string(D.rows()) + " points; at least 2 are needed");
  if (!D.allFinite()) throw InvalidArgument("distance matrix has a non-finite value (NaN or inf)");
}

void check_node(const KnnGraph& g, int v, const char* what) {
  if (v < 0 || v >= g.n_nodes)
    throw InvalidArgument(std::string(what) + " = " + std::to_string(v) + " is not a node: the graph has nodes 0.." +
                          std::to_string(g.n_nodes - 1));
}

}  // namespace

std::string disconnected_message(const KnnGraph& g, int n_components, const char* what) {
  std::string k = g.n_neighbors > 0 ? "the k=" + std::to_string(g.n_neighbors) + " " : "the ";
  return k + what + " of " + std::to_string(g.n_nodes) + " points has " + std::to_string(n_components) +
         " connected components, so some shortest-path distances are infinite; increase n_neighbors";
}

Eigen::MatrixXi neighbor_order(const Eigen::MatrixXd& D, int max_neighbors) {
  check_square_distances(D);
  const int n = static_cast<int>(D.rows());
  const int m = max_neighbors < 1 || max_neighbors > n - 1 ? n - 1 : max_neighbors;
  Eigen::MatrixXi order(n, m);
  std::vector<int> idx;
  for (int i = 0; i < n; ++i) {
    idx.clear();
    for (int j = 0; j < n; ++j)
      if (j != i) idx.push_back(j);
    const double* Di = D.col(i).data();  // D is symmetric: column i = row i, contiguous
    std::partial_sort(idx.begin(), idx.begin() + m, idx.end(),
                      [&](int a, int b) { return Di[a] < Di[b] || (Di[a] == Di[b] && a < b); });
    for (int r = 0; r < m; ++r) order(i, r) = idx[static_cast<std::size_t>(r)];
  }
  return order;
}

KnnGraph knn_graph_from_order(const Eigen::MatrixXi& order, const Eigen::MatrixXd& D, int n_neighbors) {
  const int n = static_cast<int>(order.rows());
  check_neighbors(n, n_neighbors);
  if (n_neighbors > order.cols())
    throw InvalidArgument("the neighbour order holds " + std::to_string(order.cols()) +
                          " neighbours per point, fewer than n_neighbors = " + std::to_string(n_neighbors));
  // Dense adjacency flags are cheap at the sizes we handle (N of a material database) and give
  // index-sorted rows for free.
  std::vector<char> adj(static_cast<std::size_t>(n) * n, 0);
  for (int i = 0; i < n; ++i)
    for (int r = 0; r < n_neighbors; ++r) {
      const int j = order(i, r);
      adj[static_cast<std::size_t>(i) * n + j] = adj[static_cast<std::size_t>(j) * n + i] = 1;
    }
  KnnGraph g;
  g.n_nodes = n;
  g.n_neighbors = n_neighbors;
  g.indptr.assign(static_cast<std::size_t>(n) + 1, 0);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j)
      if (adj[static_cast<std::size_t>(i) * n + j]) {
        g.indices.push_back(j);
        g.weights.push_back(D(i, j));
      }
    g.indptr[static_cast<std::size_t>(i) + 1] = static_cast<int>(g.indices.size());
  }
  return g;
}

KnnGraph knn_graph_from_distances(const Eigen::MatrixXd& D, int n_neighbors) {
  check_square_distances(D);
  check_neighbors(static_cast<int>(D.rows()), n_neighbors);
  return knn_graph_from_order(neighbor_order(D), D, n_neighbors);
}

KnnGraph knn_graph(const Eigen::Ref<const RowMatrixXd>& X, int n_neighbors) {
  check_data(X);
  check_neighbors(static_cast<int>(X.rows()), n_neighbors);
  return knn_graph_from_distances(pairwise_distances(X), n_neighbors);
}

KnnGraph graph_from_csr(int n_nodes, std::vector<int> indptr, std::vector<int> indices, std::vector<double> weights) {
  if (n_nodes < 1) throw InvalidArgument("a graph needs at least 1 node, got " + std::to_string(n_nodes));
  if (indptr.size() != static_cast<std::size_t>(n_nodes) + 1)
    throw InvalidArgument("indptr has " + std::to_string(indptr.size()) + " entries; a graph of " +
                          std::to_string(n_nodes) + " nodes needs " + std::to_string(n_nodes + 1));
  if (indices.size() != weights.size())
    throw InvalidArgument("indices has " + std::to_string(indices.size()) + " entries but weights has " +
                          std::to_string(weights.size()));
  if (indptr.front() != 0 || indptr.back() != static_cast<int>(indices.size()))
    throw InvalidArgument("indptr must start at 0 and end at the number of edges (" + std::to_string(indices.size()) +
                          ")");
  for (int i = 0; i < n_nodes; ++i)
    if (indptr[static_cast<std::size_t>(i)] > indptr[static_cast<std::size_t>(i) + 1])
      throw InvalidArgument("indptr decreases at row " + std::to_string(i));
  for (std::size_t e = 0; e < indices.size(); ++e) {
    if (indices[e] < 0 || indices[e] >= n_nodes)
      throw InvalidArgument("edge " + std::to_string(e) + " points to node " + std::to_string(indices[e]) +
                            ", outside 0.." + std::to_string(n_nodes - 1));
    if (!(weights[e] >= 0.0) || !std::isfinite(weights[e]))
      throw InvalidArgument("edge " + std::to_string(e) + " has weight " + std::to_string(weights[e]) +
                            "; Dijkstra needs finite non-negative weights");
  }
  KnnGraph g;
  g.n_nodes = n_nodes;
  g.indptr = std::move(indptr);
  g.indices = std::move(indices);
  g.weights = std::move(weights);
  return g;
}

int connected_components(const KnnGraph& g, std::vector<int>* labels) {
  std::vector<int> lab(static_cast<std::size_t>(g.n_nodes), -1);
  std::vector<int> stack;
  int c = 0;
  for (int s = 0; s < g.n_nodes; ++s) {
    if (lab[static_cast<std::size_t>(s)] >= 0) continue;
    lab[static_cast<std::size_t>(s)] = c;
    stack.assign(1, s);
    while (!stack.empty()) {
      const int u = stack.back();
      stack.pop_back();
      for (int e = g.indptr[static_cast<std::size_t>(u)]; e < g.indptr[static_cast<std::size_t>(u) + 1]; ++e) {
        const int v = g.indices[static_cast<std::size_t>(e)];
        if (lab[static_cast<std::size_t>(v)] < 0) {
          lab[static_cast<std::size_t>(v)] = c;
          stack.push_back(v);
        }
      }
    }
    ++c;
  }
  if (labels) *labels = std::move(lab);
  return c;
}

namespace {

// Dijkstra with a binary heap and lazy deletion. Ties in the heap are broken by node index
// (std::pair ordering), so predecessors are deterministic.
using HeapItem = std::pair<double, int>;

void dijkstra_into(const KnnGraph& g, int source, double* dist, int* pred, std::vector<HeapItem>& heap) {
  const double inf = std::numeric_limits<double>::infinity();
  std::fill(dist, dist + g.n_nodes, inf);
  if (pred) std::fill(pred, pred + g.n_nodes, -1);
  const std::greater<HeapItem> cmp;  // min-heap
  heap.clear();
  dist[source] = 0.0;
  heap.emplace_back(0.0, source);
  while (!heap.empty()) {
    std::pop_heap(heap.begin(), heap.end(), cmp);
    const auto [du, u] = heap.back();
    heap.pop_back();
    if (du > dist[u]) continue;
    for (int e = g.indptr[static_cast<std::size_t>(u)]; e < g.indptr[static_cast<std::size_t>(u) + 1]; ++e) {
      const int v = g.indices[static_cast<std::size_t>(e)];
      const double dv = du + g.weights[static_cast<std::size_t>(e)];
      if (dv < dist[v]) {
        dist[v] = dv;
        if (pred) pred[v] = u;
        heap.emplace_back(dv, v);
        std::push_heap(heap.begin(), heap.end(), cmp);
      }
    }
  }
}

// Distances only, for all-pairs: an indexed 4-ary heap with decrease-key (at most N entries, no
// stale ones) and the graph's arrays hoisted into locals. On the kNN graphs of a reduction sweep at
// N = 1,000 this is several times faster than the lazy binary heap above. The distances are the
// same bit for bit: each is the minimum of dist[u] + w(u, v) over the settled neighbours u, whatever
// order equal keys leave the heap in.
struct HeapWork {
  std::vector<double> key;
  std::vector<int> node, pos;
};

void dijkstra_distances(const KnnGraph& g, int source, double* dist, HeapWork& w) {
  const int n = g.n_nodes;
  const double inf = std::numeric_limits<double>::infinity();
  const int* const indptr = g.indptr.data();
  const int* const indices = g.indices.data();
  const double* const weights = g.weights.data();
  w.key.resize(static_cast<std::size_t>(n));
  w.node.resize(static_cast<std::size_t>(n));
  w.pos.resize(static_cast<std::size_t>(n));
  double* const key = w.key.data();
  int* const node = w.node.data();
  int* const pos = w.pos.data();
  std::fill(dist, dist + n, inf);
  auto sift_up = [&](int i, double k, int v) {
    while (i > 0) {
      const int p = (i - 1) >> 2;
      if (!(k < key[p])) break;
      key[i] = key[p];
      node[i] = node[p];
      pos[node[i]] = i;
      i = p;
    }
    key[i] = k;
    node[i] = v;
    pos[v] = i;
  };
  int size = 0;
  dist[source] = 0.0;
  sift_up(size++, 0.0, source);
  while (size > 0) {
    const int u = node[0];
    const double du = key[0];
    // Pop: the last entry sifts down from the root.
    --size;
    if (size > 0) {
      const double k = key[size];
      const int v = node[size];
      int i = 0;
      for (;;) {
        const int c0 = 4 * i + 1;
        if (c0 >= size) break;
        const int c1 = std::min(c0 + 4, size);
        int best = c0;
        for (int c = c0 + 1; c < c1; ++c)
          if (key[c] < key[best]) best = c;
        if (!(key[best] < k)) break;
        key[i] = key[best];
        node[i] = node[best];
        pos[node[i]] = i;
        i = best;
      }
      key[i] = k;
      node[i] = v;
      pos[v] = i;
    }
    // A settled node is never relaxed again: dist[v] <= du <= du + w.
    for (int e = indptr[u], e1 = indptr[u + 1]; e < e1; ++e) {
      const int v = indices[e];
      const double dv = du + weights[e];
      if (dv < dist[v]) {
        const bool queued = dist[v] != inf;
        dist[v] = dv;
        sift_up(queued ? pos[v] : size++, dv, v);
      }
    }
  }
}

}  // namespace

void dijkstra(const KnnGraph& g, int source, std::vector<double>* dist, std::vector<int>* predecessors) {
  check_node(g, source, "source");
  dist->resize(static_cast<std::size_t>(g.n_nodes));
  if (predecessors) predecessors->resize(static_cast<std::size_t>(g.n_nodes));
  std::vector<HeapItem> heap;
  dijkstra_into(g, source, dist->data(), predecessors ? predecessors->data() : nullptr, heap);
}

ShortestPath shortest_path(const KnnGraph& g, int source, int target) {
  check_node(g, source, "source");
  check_node(g, target, "target");
  std::vector<double> dist;
  std::vector<int> pred;
  dijkstra(g, source, &dist, &pred);
  if (!std::isfinite(dist[static_cast<std::size_t>(target)]))
    throw GeometryError("no path from node " + std::to_string(source) + " to node " + std::to_string(target) + ": " +
                        disconnected_message(g, connected_components(g)));
  ShortestPath p;
  p.length = dist[static_cast<std::size_t>(target)];
  for (int v = target; v != -1; v = pred[static_cast<std::size_t>(v)]) p.nodes.push_back(v);
  std::reverse(p.nodes.begin(), p.nodes.end());
  return p;
}

namespace {

void floyd_warshall(const KnnGraph& g, Eigen::MatrixXd* G) {
  const int n = g.n_nodes;
  const double inf = std::numeric_limits<double>::infinity();
  G->setConstant(n, n, inf);
  // Column s of the column-major matrix holds the distances from s while we work (contiguous).
  double* d = G->data();
  for (int s = 0; s < n; ++s) {
    double* ds = d + static_cast<std::size_t>(s) * n;
    ds[s] = 0.0;
    for (int e = g.indptr[static_cast<std::size_t>(s)]; e < g.indptr[static_cast<std::size_t>(s) + 1]; ++e) {
      const int v = g.indices[static_cast<std::size_t>(e)];
      ds[v] = std::min(ds[v], g.weights[static_cast<std::size_t>(e)]);
    }
  }
  if (g.n_neighbors > 0) {
    // A kNN graph is symmetric and Floyd-Warshall keeps the matrix symmetric (row and column k do
    // not change during pass k), so only the upper triangle s < j is updated: half the work. Row
    // k is gathered from the triangle into `dk` first.
    std::vector<double> dk(static_cast<std::size_t>(n));
    for (int k = 0; k < n; ++k) {
      for (int j = 0; j < n; ++j)
        dk[static_cast<std::size_t>(j)] =
            j < k ? d[static_cast<std::size_t>(j) * n + k] : d[static_cast<std::size_t>(k) * n + j];
      for (int s = 0; s < n; ++s) {
        double* ds = d + static_cast<std::size_t>(s) * n;
        const double dsk = dk[static_cast<std::size_t>(s)];
        if (dsk == inf) continue;
        const double* dkj = dk.data();
        for (int j = s + 1; j < n; ++j) ds[j] = std::min(ds[j], dsk + dkj[j]);
      }
    }
    for (int s = 0; s < n; ++s)
      for (int j = 0; j < s; ++j) d[static_cast<std::size_t>(s) * n + j] = d[static_cast<std::size_t>(j) * n + s];
    return;
  }
  for (int k = 0; k < n; ++k) {
    const double* dk = d + static_cast<std::size_t>(k) * n;
    for (int s = 0; s < n; ++s) {
      double* ds = d + static_cast<std::size_t>(s) * n;
      const double dsk = ds[k];
      if (dsk == inf) continue;
      for (int j = 0; j < n; ++j) ds[j] = std::min(ds[j], dsk + dk[j]);
    }
  }
}

bool apsp(const KnnGraph& g, Eigen::MatrixXd* G, ApspMethod method, bool parallel) {
  const int n = g.n_nodes;
  // For a symmetric graph one component <=> connected; a directed graph is caught below.
  if (connected_components(g) > 1) return false;
  if (method == ApspMethod::kFloydWarshall) {
    floyd_warshall(g, G);
  } else {
    G->resize(n, n);
    auto body = [&](std::size_t s0, std::size_t s1) {
      HeapWork work;
      for (std::size_t s = s0; s < s1; ++s)
        dijkstra_distances(g, static_cast<int>(s), G->col(static_cast<Eigen::Index>(s)).data(), work);
    };
    if (parallel)
      parallel_for(static_cast<std::size_t>(n), body, 16);
    else
      body(0, static_cast<std::size_t>(n));
  }
  G->transposeInPlace();  // row s = distances from s, also for a directed graph
  return G->allFinite();  // a directed graph can be one component yet not strongly connected
}

}  // namespace

Eigen::MatrixXd all_pairs_shortest_paths(const KnnGraph& g, ApspMethod method) {
  Eigen::MatrixXd G;
  if (!apsp(g, &G, method, true)) throw GeometryError(disconnected_message(g, connected_components(g)));
  return G;
}

bool try_all_pairs_shortest_paths(const KnnGraph& g, Eigen::MatrixXd* G, ApspMethod method) {
  return apsp(g, G, method, false);
}

}  // namespace brdfmix

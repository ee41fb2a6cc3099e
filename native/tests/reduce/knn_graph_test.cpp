#include "brdfmix/reduce/knn_graph.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <set>

#include "brdfmix/base/error.h"

using namespace brdfmix;

namespace {

RowMatrixXd random_points(int n, int d, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  RowMatrixXd X(n, d);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < d; ++j) X(i, j) = g(rng);
  return X;
}

double dist(const RowMatrixXd& X, int i, int j) { return (X.row(i) - X.row(j)).norm(); }

// Brute-force symmetric kNN adjacency straight from the definition (full sort per point).
Eigen::MatrixXd brute_adjacency(const RowMatrixXd& X, int k) {
  const int n = static_cast<int>(X.rows());
  const double inf = std::numeric_limits<double>::infinity();
  Eigen::MatrixXd A = Eigen::MatrixXd::Constant(n, n, inf);
  for (int i = 0; i < n; ++i) {
    std::vector<std::pair<double, int>> c;
    for (int j = 0; j < n; ++j)
      if (j != i) c.emplace_back(dist(X, i, j), j);
    std::sort(c.begin(), c.end());
    for (int r = 0; r < k; ++r) A(i, c[r].second) = A(c[r].second, i) = c[r].first;
  }
  return A;
}

// Floyd-Warshall on the brute-force adjacency: the oracle for Dijkstra.
Eigen::MatrixXd brute_floyd(Eigen::MatrixXd A) {
  const int n = static_cast<int>(A.rows());
  for (int i = 0; i < n; ++i) A(i, i) = 0;
  for (int m = 0; m < n; ++m)
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j) A(i, j) = std::min(A(i, j), A(i, m) + A(m, j));
  return A;
}

}  // namespace

TEST(KnnGraph, MatchesBruteForceDefinition) {
  for (int d : {2, 7, 300}) {
    const RowMatrixXd X = random_points(60, d, 11 + d);
    for (int k : {1, 3, 10, 59}) {
      const KnnGraph g = knn_graph(X, k);
      const Eigen::MatrixXd A = brute_adjacency(X, k);
      Eigen::MatrixXd B = Eigen::MatrixXd::Constant(60, 60, std::numeric_limits<double>::infinity());
      for (int i = 0; i < 60; ++i) {
        for (int e = g.indptr[i]; e < g.indptr[i + 1]; ++e) {
          if (e > g.indptr[i]) {
            EXPECT_LT(g.indices[e - 1], g.indices[e]);  // rows sorted by index
          }
          B(i, g.indices[e]) = g.weights[e];
        }
      }
      for (int i = 0; i < 60; ++i)
        for (int j = 0; j < 60; ++j) {
          ASSERT_EQ(std::isinf(A(i, j)), std::isinf(B(i, j))) << "d=" << d << " k=" << k << " edge " << i << "-" << j;
          if (!std::isinf(A(i, j))) {
            EXPECT_NEAR(A(i, j), B(i, j), 1e-10 * (1 + A(i, j)));
          }
        }
    }
  }
}

TEST(KnnGraph, TiesAreBrokenBySmallerIndex) {
  // Equally spaced points on a line: the middle points have two equidistant nearest neighbours;
  // with k = 1 each takes the lower index, so 2's neighbour is 1 (not 3), and so on.
  RowMatrixXd X(5, 1);
  X << 0, 1, 2, 3, 4;
  const KnnGraph g = knn_graph(X, 1);
  std::set<std::pair<int, int>> edges;
  for (int i = 0; i < 5; ++i)
    for (int e = g.indptr[i]; e < g.indptr[i + 1]; ++e) edges.emplace(i, g.indices[e]);
  const std::set<std::pair<int, int>> expected{{0, 1}, {1, 0}, {1, 2}, {2, 1}, {3, 2}, {2, 3}, {4, 3}, {3, 4}};
  EXPECT_EQ(edges, expected);
}

TEST(Dijkstra, AllPairsMatchesFloydWarshallBruteForce) {
  for (int k : {2, 4, 12}) {
    const RowMatrixXd X = random_points(50, 5, 100 + k);
    const Eigen::MatrixXd ref = brute_floyd(brute_adjacency(X, k));
    ASSERT_TRUE(ref.allFinite()) << "test data must be connected for k=" << k;
    const Eigen::MatrixXd G = all_pairs_shortest_paths(knn_graph(X, k));
    EXPECT_LT((G - ref).cwiseAbs().maxCoeff(), 1e-10) << "k=" << k;
    const Eigen::MatrixXd F = all_pairs_shortest_paths(knn_graph(X, k), ApspMethod::kFloydWarshall);
    EXPECT_LT((F - ref).cwiseAbs().maxCoeff(), 1e-10) << "k=" << k;
    EXPECT_LT((G - G.transpose()).cwiseAbs().maxCoeff(), 1e-12);
  }
}

// The all-pairs Dijkstra (indexed 4-ary heap) against the brute-force Floyd-Warshall oracle on
// graphs beyond the automatic switch to Dijkstra (N > kFloydWarshallMaxNodes), and on CSR graphs
// with what a kNN graph never has: zero weights, equal weights (ties in the heap) and one-way edges.
// Tolerance: path lengths summed in another order differ in the last bits, so 1e-12 relative.
TEST(Dijkstra, AllPairsMatchesBruteForceOnLargeAndAwkwardGraphs) {
  ASSERT_EQ(apsp_method_for(kFloydWarshallMaxNodes), ApspMethod::kFloydWarshall);
  ASSERT_EQ(apsp_method_for(kFloydWarshallMaxNodes + 1), ApspMethod::kDijkstra);
  ASSERT_EQ(apsp_method_for(100), ApspMethod::kFloydWarshall);  // the thesis' size keeps its rounding
  const int n = kFloydWarshallMaxNodes + 50;
  for (int k : {6}) {  // one k: the O(N^3) oracle costs about a second here
    const RowMatrixXd X = random_points(n, 4, 300 + k);
    const Eigen::MatrixXd ref = brute_floyd(brute_adjacency(X, k));
    ASSERT_TRUE(ref.allFinite()) << "test data must be connected for k=" << k;
    const Eigen::MatrixXd G = all_pairs_shortest_paths(knn_graph(X, k));
    EXPECT_LT((G - ref).cwiseAbs().maxCoeff(), 1e-12 * ref.maxCoeff()) << "k=" << k;
    EXPECT_EQ(G.diagonal().cwiseAbs().maxCoeff(), 0.0);
  }
  // A random directed graph with weights from {0, 1, 2} (many ties, zero-length cycles), strongly
  // connected through the cycle 0 -> 1 -> ... -> m-1 -> 0.
  std::mt19937_64 rng(77);
  const int m = 60;
  std::vector<std::vector<std::pair<int, double>>> out(m);
  for (int i = 0; i < m; ++i) out[i].emplace_back((i + 1) % m, static_cast<double>(rng() % 3));
  for (int e = 0; e < 4 * m; ++e) {
    const int a = static_cast<int>(rng() % m), b = static_cast<int>(rng() % m);
    out[a].emplace_back(b, static_cast<double>(rng() % 3));
  }
  std::vector<int> indptr{0}, indices;
  std::vector<double> weights;
  Eigen::MatrixXd A = Eigen::MatrixXd::Constant(m, m, std::numeric_limits<double>::infinity());
  for (int i = 0; i < m; ++i) {
    for (auto [j, w] : out[i]) {
      indices.push_back(j);
      weights.push_back(w);
      A(i, j) = std::min(A(i, j), w);
    }
    indptr.push_back(static_cast<int>(indices.size()));
  }
  const KnnGraph g = graph_from_csr(m, indptr, indices, weights);
  const Eigen::MatrixXd ref = brute_floyd(A);
  for (ApspMethod method : {ApspMethod::kDijkstra, ApspMethod::kFloydWarshall})
    EXPECT_EQ(all_pairs_shortest_paths(g, method), ref);  // small integers: exact in any order
  // Row s equals the single-source Dijkstra (the lazy binary heap) bit for bit.
  const Eigen::MatrixXd G = all_pairs_shortest_paths(knn_graph(random_points(200, 6, 9), 5));
  for (int s : {0, 57, 199}) {
    std::vector<double> d;
    dijkstra(knn_graph(random_points(200, 6, 9), 5), s, &d);
    for (int t = 0; t < 200; ++t) ASSERT_EQ(G(s, t), d[static_cast<std::size_t>(t)]) << s << " " << t;
  }
}

TEST(Dijkstra, OneWayGraphIsDisconnectedForAllPairs) {
  // 0 -> 1 -> 2 and back only from 2 to 1: one component, not strongly connected.
  const KnnGraph g = graph_from_csr(3, {0, 1, 2, 3}, {1, 2, 1}, {1.0, 1.0, 1.0});
  Eigen::MatrixXd G;
  EXPECT_FALSE(try_all_pairs_shortest_paths(g, &G, ApspMethod::kDijkstra));
  EXPECT_FALSE(try_all_pairs_shortest_paths(g, &G, ApspMethod::kFloydWarshall));
  EXPECT_THROW(all_pairs_shortest_paths(g), GeometryError);
}

TEST(Dijkstra, ShortestPathIsAValidPathOfTheOptimalLength) {
  const RowMatrixXd X = random_points(40, 3, 5);
  const KnnGraph g = knn_graph(X, 3);
  const Eigen::MatrixXd ref = brute_floyd(brute_adjacency(X, 3));
  const Eigen::MatrixXd A = brute_adjacency(X, 3);
  for (int s : {0, 7, 39})
    for (int t : {0, 13, 38}) {
      const ShortestPath p = shortest_path(g, s, t);
      ASSERT_FALSE(p.nodes.empty());
      EXPECT_EQ(p.nodes.front(), s);
      EXPECT_EQ(p.nodes.back(), t);
      double len = 0;
      for (std::size_t e = 1; e < p.nodes.size(); ++e) {
        const double w = A(p.nodes[e - 1], p.nodes[e]);
        ASSERT_TRUE(std::isfinite(w)) << "path uses a non-edge " << p.nodes[e - 1] << "-" << p.nodes[e];
        len += w;
      }
      EXPECT_NEAR(len, p.length, 1e-12);
      EXPECT_NEAR(p.length, ref(s, t), 1e-10);
    }
}

TEST(Dijkstra, UnreachableNodesAreInfinite) {
  // Two clusters far apart: with k = 2 no edge joins them.
  RowMatrixXd X(6, 2);
  X << 0, 0, 1, 0, 0, 1, 100, 100, 101, 100, 100, 101;
  const KnnGraph g = knn_graph(X, 2);
  std::vector<int> labels;
  EXPECT_EQ(connected_components(g, &labels), 2);
  EXPECT_EQ(labels, (std::vector<int>{0, 0, 0, 1, 1, 1}));
  std::vector<double> d;
  std::vector<int> pred;
  dijkstra(g, 0, &d, &pred);
  EXPECT_TRUE(std::isinf(d[4]));
  EXPECT_EQ(pred[4], -1);
  EXPECT_EQ(pred[0], -1);
  EXPECT_DOUBLE_EQ(d[1], 1.0);
}

TEST(Dijkstra, DisconnectedGraphIsReportedWithKAndComponentCount) {
  RowMatrixXd X(6, 2);
  X << 0, 0, 1, 0, 0, 1, 100, 100, 101, 100, 100, 101;
  const KnnGraph g = knn_graph(X, 2);
  try {
    all_pairs_shortest_paths(g);
    FAIL() << "expected GeometryError";
  } catch (const GeometryError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("k=2"), std::string::npos) << m;
    EXPECT_NE(m.find("2 connected components"), std::string::npos) << m;
  }
  EXPECT_THROW(shortest_path(g, 0, 5), GeometryError);
  Eigen::MatrixXd G;
  EXPECT_FALSE(try_all_pairs_shortest_paths(g, &G));
  EXPECT_FALSE(try_all_pairs_shortest_paths(g, &G, ApspMethod::kFloydWarshall));
}

TEST(KnnGraph, BadInputIsRejected) {
  const RowMatrixXd X = random_points(10, 3, 1);
  EXPECT_THROW(knn_graph(X, 0), InvalidArgument);
  EXPECT_THROW(knn_graph(X, 10), InvalidArgument);
  try {
    knn_graph(X, 10);
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("[1, 9]"), std::string::npos) << e.what();
  }
  RowMatrixXd Xn = X;
  Xn(4, 2) = std::numeric_limits<double>::quiet_NaN();
  try {
    knn_graph(Xn, 3);
    FAIL() << "expected InvalidArgument";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("row 4"), std::string::npos) << e.what();
  }
  EXPECT_THROW(knn_graph(random_points(2, 3, 1), 1), InvalidArgument);
  const KnnGraph g = knn_graph(X, 3);
  EXPECT_THROW(shortest_path(g, -1, 2), InvalidArgument);
  EXPECT_THROW(shortest_path(g, 0, 10), InvalidArgument);
  EXPECT_THROW(graph_from_csr(2, {0, 1, 2}, {1, 0}, {1.0, -1.0}), InvalidArgument);
  EXPECT_THROW(graph_from_csr(2, {0, 1, 2}, {1, 2}, {1.0, 1.0}), InvalidArgument);
  EXPECT_THROW(graph_from_csr(2, {0, 1}, {1}, {1.0}), InvalidArgument);
}

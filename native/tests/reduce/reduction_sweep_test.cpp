#include "brdfmix/reduce/reduction_sweep.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "brdfmix/base/error.h"
#include "brdfmix/reduce/isomap.h"
#include "brdfmix/reduce/lle.h"
#include "brdfmix/reduce/pca.h"
#include "brdfmix/reduce/reduction_error.h"

using namespace brdfmix;

namespace {

// A sweep cell against reduction_error: NaN exactly where reduction_error reports disconnection.
void expect_cell(double cell, const RowMatrixXd& X, const RowMatrixXd& Y, int k, double tol, const std::string& what) {
  if (std::isnan(cell)) {
    EXPECT_THROW(reduction_error(X, Y, k), GeometryError) << what;
  } else {
    EXPECT_NEAR(cell, reduction_error(X, Y, k), tol) << what;
  }
}

// Points near a 3-D subspace of R^40 plus a far cluster of 4 points: small k disconnects it.
RowMatrixXd test_data(bool with_far_cluster) {
  std::mt19937_64 rng(21);
  std::normal_distribution<double> g;
  const int n = 36, far = with_far_cluster ? 4 : 0;
  Eigen::MatrixXd Z(n + far, 3), A(3, 40);
  for (int i = 0; i < Z.size(); ++i) Z(i) = g(rng);
  for (int i = 0; i < A.size(); ++i) A(i) = g(rng);
  for (int i = n; i < n + far; ++i) Z.row(i).array() += 60.0;
  RowMatrixXd X = Z * A;
  for (int i = 0; i < X.size(); ++i) X(i) += 0.05 * g(rng);
  return X;
}

ReductionSweepOptions small_grid() {
  ReductionSweepOptions o;
  o.max_components = 5;
  o.max_neighbors = 12;
  o.lle_min_components = 2;
  o.lle_max_components = 4;
  o.lle_min_neighbors = 4;
  o.lle_max_neighbors = 8;
  return o;
}

}  // namespace

TEST(ReductionSweep, CellsEqualTheDirectComputation) {
  const RowMatrixXd X = test_data(false);
  const ReductionSweepResult r = reduction_sweep(X, small_grid());
  ASSERT_EQ(r.grids.size(), 4u);
  const ReductionGrid &p = r.grids[0], &iso = r.grids[2], &l = r.grids[3];
  EXPECT_EQ(p.method, "pca");
  for (int h : {1, 3, 5})
    for (int k : {3, 8, 12}) {
      const std::string at = " h=" + std::to_string(h) + " k=" + std::to_string(k);
      const double e = p.error(h - 1, k - 1);
      expect_cell(e, X, pca(X, h), k, 1e-12, "pca" + at);
      expect_cell(iso.error(h - 1, k - 1), X, isomap(X, h, k), k, 1e-10, "isomap" + at);
      // MDS of Euclidean distances is PCA: the same grid.
      if (!std::isnan(e)) {
        EXPECT_NEAR(r.grids[1].error(h - 1, k - 1), e, 1e-10) << at;
      }
      EXPECT_EQ(std::isnan(e), std::isnan(r.grids[1].error(h - 1, k - 1))) << at;
    }
  for (int h = 2; h <= 4; ++h)
    for (int k = 4; k <= 8; ++k)
      EXPECT_NEAR(l.error(h - 2, k - 4), lle(X, h, k).reconstruction_error, 1e-12) << "lle h=" << h << " k=" << k;
}

TEST(ReductionSweep, ChoosesTheGridMinimum) {
  const ReductionSweepResult r = reduction_sweep(test_data(false), small_grid());
  for (const auto& g : r.grids) {
    double best = INFINITY;
    for (int i = 0; i < g.error.size(); ++i)
      if (!std::isnan(g.error(i))) best = std::min(best, g.error(i));
    EXPECT_EQ(g.best_error, best) << g.method;
    const auto row = std::find(g.components.begin(), g.components.end(), g.best_components) - g.components.begin();
    const auto col = std::find(g.neighbors.begin(), g.neighbors.end(), g.best_neighbors) - g.neighbors.begin();
    EXPECT_EQ(g.error(row, col), best) << g.method;
  }
  // The data is (nearly) 3-D: PCA with 3+ components loses almost nothing.
  EXPECT_GE(r.grids[0].best_components, 3);
  EXPECT_LT(r.grids[0].best_error, 0.02);
}

TEST(ReductionSweep, DisconnectedNeighbourCountsAreNaNAndListed) {
  const RowMatrixXd X = test_data(true);
  ReductionSweepOptions o = small_grid();
  o.methods = {"pca", "isomap"};
  const ReductionSweepResult r = reduction_sweep(X, o);
  for (const auto& g : r.grids) {
    ASSERT_FALSE(g.disconnected_neighbors.empty());
    // The far cluster has 4 points: for k <= 3 nobody links to it (its points are each other's
    // nearest), so the original-space graph is disconnected exactly there.
    EXPECT_EQ(g.disconnected_neighbors, (std::vector<int>{1, 2, 3}));
    for (int k : g.disconnected_neighbors)
      for (int h = 0; h < g.error.rows(); ++h) EXPECT_TRUE(std::isnan(g.error(h, k - 1)));
    EXPECT_FALSE(std::isnan(g.best_error));
    EXPECT_GT(g.best_neighbors, 3);
  }
}

TEST(ReductionSweep, ReportsProgressAndCancels) {
  const RowMatrixXd X = test_data(false);
  std::vector<double> seen;
  reduction_sweep(X, small_grid(), [&](double f, const std::string&) {
    seen.push_back(f);
    return true;
  });
  ASSERT_GT(seen.size(), 5u);
  EXPECT_TRUE(std::is_sorted(seen.begin(), seen.end()));
  EXPECT_EQ(seen.front(), 0.0);
  EXPECT_EQ(seen.back(), 1.0);
  int calls = 0;
  EXPECT_THROW(reduction_sweep(X, small_grid(), [&](double, const std::string&) { return ++calls < 3; }), Cancelled);
  EXPECT_EQ(calls, 3);
}

// Dijkstra and Floyd-Warshall give the same grids up to rounding (1e-12 relative: path lengths
// summed in another order) and the same choices; "auto" at 40 points is Floyd-Warshall bit for bit.
TEST(ReductionSweep, ShortestPathMethodsAgree) {
  const RowMatrixXd X = test_data(true);
  ReductionSweepOptions o = small_grid();
  o.methods = {"pca", "mds", "isomap"};
  o.apsp = "floyd_warshall";
  const ReductionSweepResult f = reduction_sweep(X, o);
  o.apsp = "dijkstra";
  const ReductionSweepResult d = reduction_sweep(X, o);
  o.apsp = "auto";
  const ReductionSweepResult a = reduction_sweep(X, o);
  for (std::size_t m = 0; m < f.grids.size(); ++m) {
    const ReductionGrid &gf = f.grids[m], &gd = d.grids[m], &ga = a.grids[m];
    ASSERT_EQ(gf.error.rows(), gd.error.rows());
    for (Eigen::Index i = 0; i < gf.error.size(); ++i) {
      const double x = gf.error(i), y = gd.error(i);
      ASSERT_EQ(std::isnan(x), std::isnan(y)) << gf.method << " cell " << i;
      if (!std::isnan(x)) {
        EXPECT_NEAR(x, y, 1e-12 * x) << gf.method << " cell " << i;
      }
      EXPECT_TRUE(ga.error(i) == x || (std::isnan(x) && std::isnan(ga.error(i)))) << gf.method << " cell " << i;
    }
    EXPECT_FALSE(gf.disconnected_neighbors.empty());  // the far cluster: the test covers NaN columns
    EXPECT_EQ(gf.disconnected_neighbors, gd.disconnected_neighbors);
    EXPECT_EQ(gf.disconnected_cells, gd.disconnected_cells);
    EXPECT_EQ(gf.best_components, gd.best_components);
    EXPECT_EQ(gf.best_neighbors, gd.best_neighbors);
  }
  o.apsp = "bellman";
  EXPECT_THROW(reduction_sweep(X, o), InvalidArgument);
}

TEST(ReductionSweep, BadInputIsRejected) {
  const RowMatrixXd X = test_data(false);  // 36 points
  ReductionSweepOptions o = small_grid();
  o.max_neighbors = 36;
  EXPECT_THROW(reduction_sweep(X, o), InvalidArgument);
  o = small_grid();
  o.max_components = 36;
  EXPECT_THROW(reduction_sweep(X, o), InvalidArgument);
  o = small_grid();
  o.min_neighbors = 0;
  EXPECT_THROW(reduction_sweep(X, o), InvalidArgument);
  o = small_grid();
  o.methods = {"tsne"};
  try {
    reduction_sweep(X, o);
    FAIL();
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("tsne"), std::string::npos);
  }
  RowMatrixXd Xn = X;
  Xn(3, 3) = std::nan("");
  EXPECT_THROW(reduction_sweep(Xn, small_grid()), InvalidArgument);
}

// DelaunayLP against the full triangulation (DelaunayD, CGAL's exact dD Delaunay) as the oracle:
// the same simplex vertex sets and weights for random point sets in several dimensions, along
// sequences, on cospherical points (grids), outside the hull (projection), in lower-dimensional
// point sets, with and without hints.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <random>
#include <set>
#include <tuple>
#include <vector>

#include "brdfmix/base/error.h"
#include "brdfmix/create/delaunay_d.h"
#include "test_util.h"

using namespace brdfmix;
using RowMatrixXd = DelaunayD::RowMatrixXd;

namespace {

using brdfmix_test::random_points;

// Vertices with weight > tol, sorted, and their weights (the part of a location that is unique
// even on a face shared by several simplices).
std::vector<std::pair<int, double>> support(const DelaunayLocation& r, double tol = 1e-12) {
  std::vector<std::pair<int, double>> s;
  for (int i = 0; i < r.vertices.size(); ++i)
    if (r.barycentric[i] > tol) s.emplace_back(r.vertices[i], r.barycentric[i]);
  std::sort(s.begin(), s.end());
  return s;
}

// The 27 points of {0, 1, 2}^3: every Delaunay cell is a cube with 8 cospherical vertices.
RowMatrixXd grid_3x3x3() {
  RowMatrixXd P(27, 3);
  int r = 0;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      for (int k = 0; k < 3; ++k) P.row(r++) << i, j, k;
  return P;
}

std::vector<int> vertex_set(const DelaunayLocation& r) {
  std::vector<int> v(r.vertices.data(), r.vertices.data() + r.vertices.size());
  std::sort(v.begin(), v.end());
  return v;
}

// Same vertex set (and weights to 1e-9) when the query is interior to its simplex; the same
// non-zero weights otherwise (a face shared by several simplices).
void expect_same(const DelaunayLocation& lp, const DelaunayLocation& dt, const std::string& where) {
  const bool interior = dt.barycentric.minCoeff() > 1e-9;
  if (interior) {
    ASSERT_EQ(vertex_set(lp), vertex_set(dt)) << where;
    for (int i = 0; i < dt.vertices.size(); ++i)
      for (int j = 0; j < lp.vertices.size(); ++j)
        if (lp.vertices[j] == dt.vertices[i]) {
          EXPECT_NEAR(lp.barycentric[j], dt.barycentric[i], 1e-9) << where;
        }
  } else {
    const auto a = support(lp, 1e-9), b = support(dt, 1e-9);
    ASSERT_EQ(a.size(), b.size()) << where;
    for (std::size_t i = 0; i < a.size(); ++i) {
      EXPECT_EQ(a[i].first, b[i].first) << where;
      EXPECT_NEAR(a[i].second, b[i].second, 1e-9) << where;
    }
  }
  EXPECT_NEAR(lp.projection_distance, dt.projection_distance, 1e-9) << where;
}

struct Case {
  int n, d;
  std::uint64_t seed;
};

class DelaunayLPRandom : public ::testing::TestWithParam<Case> {};

// A 51-step sequence between two random members and between two inner points, plus random
// convex combinations: LP and triangulation agree step by step.
TEST_P(DelaunayLPRandom, SameSimplicesAndWeightsAsTheTriangulation) {
  const auto [n, d, seed] = GetParam();
  const RowMatrixXd P = random_points(n, d, seed);
  const DelaunayD dt(P);
  const DelaunayLP lp(P);
  ASSERT_EQ(lp.dimension(), d);
  std::mt19937_64 rng(seed + 1);
  std::uniform_int_distribution<int> pick(0, n - 1);
  int interior_steps = 0;
  for (int pair = 0; pair < 3; ++pair) {
    const Eigen::VectorXd a = P.row(pick(rng)).transpose();
    const Eigen::VectorXd b =
        pair == 0 ? Eigen::VectorXd(P.row(pick(rng)).transpose()) : Eigen::VectorXd(P.colwise().mean().transpose());
    RowMatrixXd Q(51, d);
    for (int s = 0; s <= 50; ++s) Q.row(s) = ((1.0 - s / 50.0) * a + (s / 50.0) * b).transpose();
    const DelaunayLocations many = lp.locate_many(Q, true);
    Eigen::VectorXi hint;
    for (int s = 0; s <= 50; ++s) {
      const DelaunayLocation want = dt.locate(Q.row(s).transpose(), true);
      const DelaunayLocation cold = lp.locate(Q.row(s).transpose(), true);
      const DelaunayLocation hinted = lp.locate(Q.row(s).transpose(), true, hint.size() ? &hint : nullptr);
      hint = hinted.vertices;
      const std::string where = "pair " + std::to_string(pair) + " step " + std::to_string(s);
      expect_same(cold, want, where + " (cold)");
      expect_same(hinted, want, where + " (hinted)");
      DelaunayLocation row;
      row.vertices = many.vertices.row(s).transpose();
      row.barycentric = many.barycentric.row(s).transpose();
      row.projection_distance = many.projection_distance[s];
      expect_same(row, want, where + " (locate_many)");
      interior_steps += want.barycentric.minCoeff() > 1e-9;
    }
  }
  EXPECT_GT(interior_steps, 60);  // most steps compare whole vertex sets, not only supports
}

INSTANTIATE_TEST_SUITE_P(Dimensions, DelaunayLPRandom,
                         ::testing::Values(Case{12, 2, 3}, Case{30, 3, 5}, Case{25, 5, 7}, Case{20, 7, 11},
                                           Case{16, 10, 13}));

// Random queries in the grid of grid_3x3x3(): the LP's location is the triangulation's wherever the
// query is strictly inside a simplex (on a face several simplices hold it). Hinted: each query starts
// from the simplex of the one before (a drag). -> how many queries were compared.
int compare_grid_queries(const DelaunayD& dt, const DelaunayLP& lp, unsigned seed, int queries, bool hinted) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 2.0);
  Eigen::VectorXi hint = lp.locate(Eigen::Vector3d(0.3, 0.2, 0.1)).vertices;
  int compared = 0;
  for (int q = 0; q < queries; ++q) {
    const Eigen::Vector3d x(u(rng), u(rng), u(rng));
    const DelaunayLocation want = dt.locate(x);
    const DelaunayLocation got = hinted ? lp.locate(x, false, &hint) : lp.locate(x);
    hint = got.vertices;
    if (want.barycentric.minCoeff() <= 1e-9) continue;
    expect_same(got, want, "query " + std::to_string(q));
    ++compared;
  }
  return compared;
}

// A 3x3x3 grid: every Delaunay cell is a cube with 8 cospherical vertices. The LP must give the
// triangulation's simplex (its symbolic perturbation) for interior queries.
TEST(DelaunayLP, CosphericalGridCellsFollowTheTriangulation) {
  const RowMatrixXd P = grid_3x3x3();
  const DelaunayD dt(P);
  const DelaunayLP lp(P);
  EXPECT_GT(compare_grid_queries(dt, lp, 42, 300, false), 250);
  // Grid vertices and cube centres (on many faces at once): the non-zero weights agree.
  for (const Eigen::Vector3d& x :
       {Eigen::Vector3d(1, 1, 1), Eigen::Vector3d(0.5, 0.5, 0.5), Eigen::Vector3d(1.5, 0.5, 1)})
    expect_same(lp.locate(x), dt.locate(x), "special point");
}

// A hint that does not contain the query (a drag that moved on, or any simplex at all): the walk
// from it, or the LP where the walk cannot decide, gives the triangulation's simplex.
TEST(DelaunayLP, HintsAnywhereGiveTheTriangulationsSimplex) {
  for (const auto& c : {std::tuple<int, int, int>{30, 3, 31}, {24, 6, 37}, {30, 10, 41}}) {
    const int n = std::get<0>(c), d = std::get<1>(c), seed = std::get<2>(c);  // locals: lambdas capture them
    const RowMatrixXd P = random_points(n, d, seed);
    const DelaunayD dt(P);
    const DelaunayLP lp(P);
    std::mt19937_64 rng(seed);
    std::gamma_distribution<double> gamma(1.0, 1.0);
    std::uniform_int_distribution<int> pick(0, n - 1);
    auto random_inside = [&] {  // a random convex combination of d + 1 points
      Eigen::VectorXd x = Eigen::VectorXd::Zero(d);
      double total = 0;
      for (int k = 0; k <= d; ++k) {
        const double w = gamma(rng);
        x += w * P.row(pick(rng)).transpose();
        total += w;
      }
      return Eigen::VectorXd(x / total);
    };
    Eigen::VectorXi hint = lp.locate(random_inside()).vertices;
    for (int q = 0; q < 60; ++q) {
      const Eigen::VectorXd x = random_inside();
      const DelaunayLocation got = lp.locate(x, false, &hint);
      expect_same(got, dt.locate(x), "d " + std::to_string(d) + " query " + std::to_string(q));
      // Near steps too (a drag): from the simplex just found to a point a little further on.
      const Eigen::VectorXd y = x + 0.05 * (random_inside() - x);
      expect_same(lp.locate(y, false, &got.vertices), dt.locate(y), "near step " + std::to_string(q));
      hint = got.vertices;
    }
  }
}

// On cospherical cells the walk defers to the LP's tie rule: hinted queries on the grid still give
// the triangulation's simplex.
TEST(DelaunayLP, HintedQueriesOnTheGridFollowTheTriangulation) {
  const RowMatrixXd P = grid_3x3x3();
  const DelaunayD dt(P);
  const DelaunayLP lp(P);
  EXPECT_GT(compare_grid_queries(dt, lp, 43, 200, true), 150);
}

TEST(DelaunayLP, OutsideTheHullIsAnErrorUnlessProjected) {
  const RowMatrixXd P = random_points(20, 4, 17);
  const DelaunayD dt(P);
  const DelaunayLP lp(P);
  const Eigen::VectorXd far = Eigen::VectorXd::Constant(4, 5.0);
  EXPECT_THROW(lp.locate(far), GeometryError);
  std::mt19937_64 rng(3);
  std::normal_distribution<double> g(0.0, 3.0);
  for (int q = 0; q < 40; ++q) {
    Eigen::VectorXd x(4);
    for (int j = 0; j < 4; ++j) x[j] = g(rng);
    expect_same(lp.locate(x, true), dt.locate(x, true), "outside query " + std::to_string(q));
  }
}

TEST(DelaunayLP, LowerDimensionalPointsLocateInTheirAffineHull) {
  // 15 points on a random 3-plane in 6-D, with a duplicate.
  const RowMatrixXd C = random_points(15, 3, 23);
  const Eigen::MatrixXd B = random_points(3, 6, 29);
  RowMatrixXd P(16, 6);
  P.topRows(15) = C * B;
  P.row(15) = P.row(4);
  const DelaunayD dt(P);
  const DelaunayLP lp(P);
  EXPECT_EQ(lp.dimension(), 3);
  ASSERT_EQ(lp.duplicates().size(), 1u);
  EXPECT_EQ(lp.duplicates()[0].index, 15);
  EXPECT_EQ(lp.duplicates()[0].kept, 4);
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int q = 0; q < 40; ++q) {
    const double t = u(rng);
    Eigen::VectorXd x = (1 - t) * P.row(q % 15).transpose() + t * P.row((q * 7 + 3) % 15).transpose();
    if (q % 4 == 0) x += 0.3 * Eigen::VectorXd::Unit(6, q % 6);  // off the affine hull
    if (q % 4 == 0) {
      EXPECT_THROW(lp.locate(x), GeometryError);
      expect_same(lp.locate(x, true), dt.locate(x, true), "off-hull query " + std::to_string(q));
    } else {
      expect_same(lp.locate(x), dt.locate(x), "query " + std::to_string(q));
    }
  }
}

TEST(DelaunayLP, BadInputIsReported) {
  EXPECT_THROW(DelaunayLP(RowMatrixXd(0, 3)), InvalidArgument);
  RowMatrixXd same = RowMatrixXd::Ones(4, 3);
  EXPECT_THROW(DelaunayLP{same}, GeometryError);
  const DelaunayLP lp(random_points(10, 3, 1));
  EXPECT_THROW(lp.locate(Eigen::VectorXd::Zero(2)), InvalidArgument);
  EXPECT_THROW(lp.locate(Eigen::VectorXd::Constant(3, std::nan(""))), InvalidArgument);
}

}  // namespace

// DelaunayD against brute-force oracles written here: containment by independent barycentric
// solves, the empty-circumsphere property, exact nearest hull points by enumerating faces.
#include "brdfmix/create/delaunay_d.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <random>
#include <set>
#include <string>
#include <vector>

#include "brdfmix/base/error.h"
#include "test_util.h"

using namespace brdfmix;
using RowMatrixXd = DelaunayD::RowMatrixXd;

namespace {

using brdfmix_test::random_points;

// Random convex combinations of random subsets of the points: inside the hull.
RowMatrixXd inside_queries(const RowMatrixXd& P, int m, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::uniform_int_distribution<int> pick(0, int(P.rows()) - 1);
  RowMatrixXd Q = RowMatrixXd::Zero(m, P.cols());
  for (int q = 0; q < m; ++q) {
    const int k = 1 + pick(rng) % 4;
    std::vector<double> w(k);
    double s = 0;
    for (double& x : w) s += (x = u(rng) + 1e-3);
    for (int i = 0; i < k; ++i) Q.row(q) += (w[i] / s) * P.row(pick(rng));
  }
  return Q;
}

// Independent containment oracle: barycentric coordinates of q (in the points' own coordinates,
// assumed full-dimensional) in the simplex with the given vertices, from the (d+1) system.
Eigen::VectorXd oracle_barycentric(const RowMatrixXd& P, const Eigen::VectorXi& v, const Eigen::VectorXd& q) {
  const int d = int(P.cols());
  Eigen::MatrixXd A(d + 1, d + 1);
  Eigen::VectorXd b(d + 1);
  for (int i = 0; i <= d; ++i) {
    A.block(0, i, d, 1) = P.row(v[i]).transpose();
    A(d, i) = 1.0;
  }
  b.head(d) = q;
  b[d] = 1.0;
  return A.fullPivLu().solve(b);
}

Eigen::VectorXd combine(const RowMatrixXd& P, const Eigen::VectorXi& v, const Eigen::VectorXd& l) {
  Eigen::VectorXd x = Eigen::VectorXd::Zero(P.cols());
  for (int i = 0; i < v.size(); ++i) x += l[i] * P.row(v[i]).transpose();
  return x;
}

// Exact nearest point of conv(P) to q by brute force: for every subset of at most d+1 points,
// project q onto its affine hull; keep projections with non-negative affine coefficients. The
// nearest hull point lies in the relative interior of such a subset's hull (Caratheodory), so the
// minimum over the feasible projections is the answer.
double brute_force_hull_distance(const RowMatrixXd& P, const Eigen::VectorXd& q) {
  const int n = int(P.rows()), d = int(P.cols());
  double best = std::numeric_limits<double>::infinity();
  std::vector<int> subset;
  std::function<void(int)> rec = [&](int start) {
    if (!subset.empty()) {
      const int k = int(subset.size());
      const Eigen::VectorXd p0 = P.row(subset[0]).transpose();
      Eigen::VectorXd coef(k);
      Eigen::VectorXd x = p0;
      if (k > 1) {
        Eigen::MatrixXd D(d, k - 1);
        for (int i = 1; i < k; ++i) D.col(i - 1) = P.row(subset[i]).transpose() - p0;
        const Eigen::VectorXd beta = D.colPivHouseholderQr().solve(q - p0);
        x = p0 + D * beta;
        coef[0] = 1 - beta.sum();
        coef.tail(k - 1) = beta;
      } else {
        coef[0] = 1;
      }
      if (coef.minCoeff() >= -1e-12) best = std::min(best, (x - q).norm());
    }
    if (int(subset.size()) == d + 1) return;
    for (int i = start; i < n; ++i) {
      subset.push_back(i);
      rec(i + 1);
      subset.pop_back();
    }
  };
  rec(0);
  return best;
}

template <typename Fn>
std::string error_message(Fn fn) {
  try {
    fn();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

}  // namespace

class DelaunayRandom : public ::testing::TestWithParam<int> {};

TEST_P(DelaunayRandom, LocatedSimplexContainsQueryAndBarycentricsReproduceIt) {
  const int d = GetParam();
  const RowMatrixXd P = random_points(d == 5 ? 30 : 50, d, 11 + d);
  const DelaunayD t(P);
  ASSERT_EQ(t.dimension(), d);
  ASSERT_EQ(t.simplices().cols(), d + 1);
  const RowMatrixXd Q = inside_queries(P, 1000, 100 + d);
  const DelaunayLocations many = t.locate_many(Q);
  for (int q = 0; q < Q.rows(); ++q) {
    const Eigen::VectorXd x = Q.row(q).transpose();
    const DelaunayLocation r = t.locate(x);
    ASSERT_GE(r.simplex, 0);
    EXPECT_EQ(r.vertices, Eigen::VectorXi(t.simplices().row(r.simplex).transpose()));
    EXPECT_GE(r.barycentric.minCoeff(), 0.0);
    EXPECT_NEAR(r.barycentric.sum(), 1.0, 1e-12);
    EXPECT_LT((combine(P, r.vertices, r.barycentric) - x).norm(), 1e-10);
    EXPECT_EQ(r.projection_distance, 0.0);
    // Independent containment check, and the brute-force scan finds the same simplex.
    EXPECT_GE(oracle_barycentric(P, r.vertices, x).minCoeff(), -1e-10);
    const DelaunayLocation scan = t.locate_by_scan(x, 1e-10);
    ASSERT_GE(scan.simplex, 0);
    if (oracle_barycentric(P, r.vertices, x).minCoeff() > 1e-9) {
      EXPECT_EQ(scan.simplex, r.simplex);
    }
    // Vectorised results equal the single ones.
    EXPECT_EQ(many.simplex[q], r.simplex);
    EXPECT_EQ((many.barycentric.row(q).transpose() - r.barycentric).norm(), 0.0);
  }
}

TEST_P(DelaunayRandom, EverySimplexHasAnEmptyCircumsphere) {
  const int d = GetParam();
  const RowMatrixXd P = random_points(d == 5 ? 14 : 30, d, 21 + d);
  const DelaunayD t(P);
  ASSERT_GT(t.num_simplices(), 0);
  for (int s = 0; s < t.num_simplices(); ++s) {
    const Eigen::VectorXi v = t.simplices().row(s).transpose();
    // Circumcentre c: 2 (p_i - p_0) . c = |p_i|^2 - |p_0|^2.
    Eigen::MatrixXd A(d, d);
    Eigen::VectorXd b(d);
    for (int i = 1; i <= d; ++i) {
      A.row(i - 1) = 2.0 * (P.row(v[i]) - P.row(v[0]));
      b[i - 1] = P.row(v[i]).squaredNorm() - P.row(v[0]).squaredNorm();
    }
    const Eigen::VectorXd c = A.fullPivLu().solve(b);
    const double R = (P.row(v[0]).transpose() - c).norm();
    for (int j = 0; j < P.rows(); ++j) {
      if (std::find(v.data(), v.data() + v.size(), j) != v.data() + v.size()) continue;
      EXPECT_GE((P.row(j).transpose() - c).norm(), R * (1 - 1e-9)) << "simplex " << s << " point " << j;
    }
  }
}

TEST_P(DelaunayRandom, SimplicesAreCanonicalAndNeighboursShareFacets) {
  const int d = GetParam();
  const RowMatrixXd P = random_points(40, d, 31 + d);
  const DelaunayD a(P), b(P);
  EXPECT_EQ(a.simplices(), b.simplices());  // deterministic
  const auto& S = a.simplices();
  const auto& N = a.neighbours();
  for (int s = 0; s < S.rows(); ++s) {
    EXPECT_TRUE(std::is_sorted(S.row(s).data(), S.row(s).data() + d + 1));
    if (s > 0) {
      EXPECT_TRUE(std::lexicographical_compare(S.row(s - 1).data(), S.row(s - 1).data() + d + 1, S.row(s).data(),
                                               S.row(s).data() + d + 1));
    }
    for (int k = 0; k <= d; ++k) {
      if (N(s, k) < 0) continue;
      std::set<int> mine, theirs;
      for (int i = 0; i <= d; ++i) {
        if (i != k) mine.insert(S(s, i));
        theirs.insert(S(N(s, k), i));
      }
      for (int x : mine) EXPECT_TRUE(theirs.count(x)) << "simplex " << s << " facet " << k;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Dims, DelaunayRandom, ::testing::Values(2, 3, 5));

TEST(Delaunay, CollinearPointsIn3dTriangulateAsSegments) {
  const Eigen::RowVector3d p0(1, 2, 3), u = Eigen::RowVector3d(1, -2, 0.5).normalized();
  const std::vector<double> ts = {0.3, -1.0, 2.5, 0.0, 1.7};
  RowMatrixXd P(ts.size(), 3);
  for (std::size_t i = 0; i < ts.size(); ++i) P.row(i) = p0 + ts[i] * u;
  const DelaunayD t(P);
  ASSERT_EQ(t.dimension(), 1);
  ASSERT_EQ(t.ambient_dimension(), 3);
  // Segments between consecutive parameters: (-1, 0), (0, 0.3), (0.3, 1.7), (1.7, 2.5).
  std::set<std::pair<int, int>> expected = {{1, 3}, {0, 3}, {0, 4}, {2, 4}};
  std::set<std::pair<int, int>> got;
  for (int s = 0; s < t.num_simplices(); ++s) got.insert({t.simplices()(s, 0), t.simplices()(s, 1)});
  EXPECT_EQ(got, expected);
  const Eigen::VectorXd q = (p0 + 1.0 * u).transpose();
  const DelaunayLocation r = t.locate(q);
  EXPECT_EQ(r.vertices, Eigen::Vector2i(0, 4));
  EXPECT_LT((combine(P, r.vertices, r.barycentric) - q).norm(), 1e-12);
  // Off the line: error by default; projection distance is the distance to the line.
  const Eigen::RowVector3d n = u.cross(Eigen::RowVector3d(0, 0, 1)).normalized();
  const Eigen::VectorXd off = q + 0.25 * n.transpose();
  EXPECT_NE(error_message([&] { t.locate(off); }).find("project_outside=True"), std::string::npos);
  EXPECT_THROW(t.locate(off), GeometryError);
  const DelaunayLocation rp = t.locate(off, true);
  EXPECT_NEAR(rp.projection_distance, 0.25, 1e-12);
  EXPECT_LT((combine(P, rp.vertices, rp.barycentric) - q).norm(), 1e-12);
  // Beyond the end of the segment and off the line.
  const Eigen::VectorXd far = (p0 + 4.0 * u + 0.5 * n).transpose();
  const DelaunayLocation rf = t.locate(far, true);
  EXPECT_NEAR(rf.projection_distance, std::hypot(1.5, 0.5), 1e-12);
  EXPECT_LT((combine(P, rf.vertices, rf.barycentric) - P.row(2).transpose()).norm(), 1e-12);
}

TEST(Delaunay, CoplanarPointsIn3dTriangulateInTheirPlane) {
  const RowMatrixXd A = random_points(20, 2, 5);
  const Eigen::RowVector3d o(0.5, -1, 2), e1 = Eigen::RowVector3d(1, 1, 0).normalized(),
                                          e2 = Eigen::RowVector3d(-1, 1, 1).normalized();
  const Eigen::RowVector3d normal = e1.cross(e2).normalized();
  const Eigen::RowVector3d f2 = (e2 - e2.dot(e1) * e1).normalized();
  RowMatrixXd P(A.rows(), 3);
  for (int i = 0; i < A.rows(); ++i) P.row(i) = o + A(i, 0) * e1 + A(i, 1) * f2;
  const DelaunayD t(P), t2(A);
  ASSERT_EQ(t.dimension(), 2);
  // Same triangulation as the 2-D points themselves (Delaunay is invariant under isometries).
  EXPECT_EQ(t.simplices(), t2.simplices());
  const RowMatrixXd Q = inside_queries(P, 300, 6);
  for (int q = 0; q < Q.rows(); ++q) {
    const Eigen::VectorXd x = Q.row(q).transpose();
    const DelaunayLocation r = t.locate(x);
    EXPECT_LT((combine(P, r.vertices, r.barycentric) - x).norm(), 1e-10);
    EXPECT_GE(r.barycentric.minCoeff(), 0.0);
    // Off the plane: error, or the perpendicular distance when projecting.
    const Eigen::VectorXd lifted = x + 0.3 * normal.transpose();
    EXPECT_THROW(t.locate(lifted), GeometryError);
    const DelaunayLocation rp = t.locate(lifted, true);
    EXPECT_NEAR(rp.projection_distance, 0.3, 1e-10);
    EXPECT_LT((combine(P, rp.vertices, rp.barycentric) - x).norm(), 1e-10);
  }
}

TEST(Delaunay, TooFewOrIdenticalPointsAreGeometryErrors) {
  RowMatrixXd one(1, 3);
  one << 1, 2, 3;
  EXPECT_THROW(DelaunayD{one}, GeometryError);
  EXPECT_NE(error_message([&] { DelaunayD t(one); }).find("needs at least 2 distinct points"), std::string::npos);
  const RowMatrixXd same = RowMatrixXd::Constant(5, 4, 0.7);
  const std::string msg = error_message([&] { DelaunayD t(same); });
  EXPECT_NE(msg.find("5 point(s) of which 1 distinct"), std::string::npos) << msg;
  EXPECT_THROW(DelaunayD{same}, GeometryError);
}

TEST(Delaunay, BadInputIsInvalidArgument) {
  EXPECT_THROW(DelaunayD{RowMatrixXd(0, 3)}, InvalidArgument);
  RowMatrixXd P = random_points(6, 2, 1);
  P(3, 1) = std::nan("");
  EXPECT_NE(error_message([&] { DelaunayD t(P); }).find("point 3 has a non-finite"), std::string::npos);
  const DelaunayD t(random_points(6, 2, 1));
  EXPECT_THROW(t.locate(Eigen::VectorXd::Zero(3)), InvalidArgument);
  EXPECT_THROW(t.locate_many(RowMatrixXd::Zero(4, 3)), InvalidArgument);
}

TEST(Delaunay, ExactDuplicatesAreDroppedAndReported) {
  const RowMatrixXd base = random_points(15, 3, 8);
  RowMatrixXd P(18, 3);
  P.topRows(15) = base;
  P.row(15) = base.row(4);
  P.row(16) = base.row(0);
  P.row(17) = base.row(4);
  const DelaunayD t(P), tb(base);
  ASSERT_EQ(t.duplicates().size(), 3u);
  EXPECT_EQ(t.duplicates()[0].index, 15);
  EXPECT_EQ(t.duplicates()[0].kept, 4);
  EXPECT_EQ(t.duplicates()[1].index, 16);
  EXPECT_EQ(t.duplicates()[1].kept, 0);
  EXPECT_EQ(t.duplicates()[2].index, 17);
  EXPECT_EQ(t.duplicates()[2].kept, 4);
  EXPECT_TRUE(tb.duplicates().empty());
  EXPECT_EQ(t.simplices(), tb.simplices());  // the kept points are the base points, same indices
}

TEST(Delaunay, OutsideTheHullIsAnErrorUnlessProjected) {
  const RowMatrixXd P = random_points(20, 2, 3);
  const DelaunayD t(P);
  const Eigen::VectorXd q = Eigen::Vector2d(10.0, 0.0);
  const std::string msg = error_message([&] { t.locate(q); });
  EXPECT_NE(msg.find("outside the hull of the creation space"), std::string::npos) << msg;
  EXPECT_NE(msg.find("project_outside=True"), std::string::npos) << msg;
  EXPECT_THROW(t.locate(q), GeometryError);
  RowMatrixXd Q = RowMatrixXd::Zero(3, 2);
  Q.row(2) = q.transpose();
  EXPECT_NE(error_message([&] { t.locate_many(Q); }).find("query row 2"), std::string::npos);
  EXPECT_EQ(t.locate_by_scan(q).simplex, -1);
}

// Projection onto the hull in 2-D: the oracle is the closed-form nearest point over all segments
// between pairs of points (every hull edge is one of them, and all lie inside the hull).
TEST(Delaunay, ProjectionIn2dMatchesNearestPointOnAllSegments) {
  const RowMatrixXd P = random_points(12, 2, 4);
  const DelaunayD t(P);
  std::mt19937_64 rng(9);
  std::uniform_real_distribution<double> ang(0, 6.283185307179586), rad(1.0, 6.0);
  int outside = 0;
  for (int q = 0; q < 400; ++q) {
    const double a = ang(rng), radius = rad(rng);
    const Eigen::Vector2d x(radius * std::cos(a), radius * std::sin(a));
    double best = std::numeric_limits<double>::infinity();
    Eigen::Vector2d best_p = Eigen::Vector2d::Zero();
    for (int i = 0; i < P.rows(); ++i)
      for (int j = i; j < P.rows(); ++j) {
        const Eigen::Vector2d A = P.row(i).transpose(), B = P.row(j).transpose();
        const double len2 = (B - A).squaredNorm();
        const double s = len2 > 0 ? std::clamp((x - A).dot(B - A) / len2, 0.0, 1.0) : 0.0;
        const Eigen::Vector2d p = A + s * (B - A);
        if ((p - x).norm() < best) best = (p - x).norm(), best_p = p;
      }
    const bool is_outside = t.locate_by_scan(x).simplex < 0;
    if (!is_outside) continue;
    ++outside;
    EXPECT_THROW(t.locate(x), GeometryError);
    const DelaunayLocation r = t.locate(x, true);
    EXPECT_NEAR(r.projection_distance, best, 1e-12);
    EXPECT_LT((combine(P, r.vertices, r.barycentric) - best_p).norm(), 1e-10);
    EXPECT_GE(r.barycentric.minCoeff(), 0.0);
    EXPECT_NEAR(r.barycentric.sum(), 1.0, 1e-12);
  }
  EXPECT_GT(outside, 200);
}

// Projection in 3-D and 4-D against the exhaustive face enumeration, plus dense sampling of the
// hull as an upper bound.
TEST(Delaunay, ProjectionIn3dAnd4dMatchesBruteForceFaceEnumeration) {
  for (int d : {3, 4}) {
    const RowMatrixXd P = random_points(d == 3 ? 12 : 9, d, 40 + d);
    const DelaunayD t(P);
    std::mt19937_64 rng(50 + d);
    std::normal_distribution<double> g(0.0, 1.0);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    const RowMatrixXd samples = inside_queries(P, 20000, 60 + d);
    int outside = 0;
    for (int q = 0; q < 150; ++q) {
      Eigen::VectorXd x(d);
      for (int j = 0; j < d; ++j) x[j] = g(rng);
      x *= (1.0 + 3.0 * u(rng)) / x.norm() * 1.5;
      if (t.locate_by_scan(x).simplex >= 0) continue;
      ++outside;
      const DelaunayLocation r = t.locate(x, true);
      const double oracle = brute_force_hull_distance(P, x);
      EXPECT_NEAR(r.projection_distance, oracle, 1e-10) << "d=" << d << " query " << q;
      const Eigen::VectorXd p = combine(P, r.vertices, r.barycentric);
      EXPECT_NEAR((p - x).norm(), r.projection_distance, 1e-10);
      const double sampled = (samples.rowwise() - x.transpose()).rowwise().norm().minCoeff();
      EXPECT_LE(r.projection_distance, sampled + 1e-12);
    }
    EXPECT_GT(outside, 50) << "d=" << d;
  }
}

// A query inside the hull of lower-dimensional points but off their affine hull in 5-D space: the
// projection distance has only the orthogonal component.
TEST(Delaunay, LowerDimensionalPointsIn5dProjectOffHullQueriesOrthogonally) {
  const RowMatrixXd A = random_points(25, 3, 12);
  Eigen::MatrixXd frame = Eigen::MatrixXd::Random(5, 5);
  const Eigen::MatrixXd Qr = Eigen::HouseholderQR<Eigen::MatrixXd>(frame).householderQ();
  const Eigen::MatrixXd B = Qr.leftCols(3);
  const Eigen::VectorXd normal = Qr.col(4);
  RowMatrixXd P = A * B.transpose();
  const DelaunayD t(P), t3(A);
  ASSERT_EQ(t.dimension(), 3);
  EXPECT_EQ(t.simplices(), t3.simplices());
  const RowMatrixXd Q = inside_queries(P, 200, 13);
  for (int q = 0; q < Q.rows(); ++q) {
    const Eigen::VectorXd x = Q.row(q).transpose();
    const DelaunayLocation r = t.locate(x);
    EXPECT_LT((combine(P, r.vertices, r.barycentric) - x).norm(), 1e-10);
    const DelaunayLocation rp = t.locate(x + 0.05 * normal, true);
    EXPECT_NEAR(rp.projection_distance, 0.05, 1e-10);
    EXPECT_EQ(rp.simplex, r.simplex);
  }
}

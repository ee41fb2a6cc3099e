#pragma once
// d-dimensional Delaunay triangulation of the creation-space points (docs/PIPELINE.md section 5), with
// point location, barycentric coordinates and optional projection onto the convex hull. The
// triangulation itself is CGAL's (native/src/create/delaunay_d.cpp is the only file that sees CGAL);
// this header is std + Eigen only, the CGAL state lives behind a pimpl.
//
// Points that span fewer than h dimensions are triangulated in their affine hull: they are
// expressed in an orthonormal basis of it (rank by SVD), and queries are mapped with the same basis.
//
// DelaunayLP answers the same locate() without building the triangulation (its size grows about
// as m^4.5 in 10-D): a linear program over the lifted points, solved exactly by CGAL's QP solver.
// It gives the same simplices and weights as DelaunayD (the tests compare them); DelaunayD stays
// the oracle and the cheaper choice for small spaces with many queries.
#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <utility>
#include <vector>

namespace brdfmix {

/// Result of DelaunayD::locate.
struct DelaunayLocation {
  /// Row of DelaunayD::simplices() containing the (projected) query.
  std::int64_t simplex = -1;
  /// #d+1 vertex indices into the ORIGINAL point list (the row simplices().row(simplex)).
  Eigen::VectorXi vertices;
  /// #d+1 barycentric coordinates matching `vertices`: >= 0, sum to 1.
  Eigen::VectorXd barycentric;
  /// Distance from the query to the point that was located: 0 when the query lies in the hull;
  /// with project_outside, the distance to the nearest hull point (including the component
  /// orthogonal to the affine hull when the points are lower-dimensional).
  double projection_distance = 0.0;
};

/// Vectorised locate results, one row per query.
struct DelaunayLocations {
  Eigen::Matrix<std::int64_t, Eigen::Dynamic, 1> simplex;                              ///< #M
  Eigen::Matrix<int, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> vertices;        ///< #M by d+1
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> barycentric;  ///< #M by d+1
  Eigen::VectorXd projection_distance;                                                 ///< #M
};

/// An input point dropped because it coincides with an earlier one.
struct DelaunayDuplicate {
  int index;  ///< the dropped point (index into the original list)
  int kept;   ///< the earlier point it coincides with (the one used as a vertex)
};

class DelaunayD {
 public:
  using RowMatrixXd = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  using RowMatrixXi = Eigen::Matrix<int, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

  /// Triangulates the points.
  /// @param[in] points  #N by #h point coordinates (h >= 1, all finite)
  /// @param[in] rank_tolerance  a singular value of the centred points counts as zero when it is
  ///   <= rank_tolerance times the largest one (sets the affine dimension d)
  /// Exact duplicate points are kept once (the first occurrence) and reported by duplicates().
  /// @throws InvalidArgument  empty matrix, h == 0, non-finite coordinate, bad tolerance
  /// @throws GeometryError  fewer than 2 distinct points, or CGAL's dimension differs from d
  explicit DelaunayD(const RowMatrixXd& points, double rank_tolerance = 1e-10);
  ~DelaunayD();
  DelaunayD(DelaunayD&&) noexcept;
  DelaunayD& operator=(DelaunayD&&) noexcept;
  DelaunayD(const DelaunayD&) = delete;
  DelaunayD& operator=(const DelaunayD&) = delete;

  /// Affine dimension d of the points (1..h); simplices have d+1 vertices.
  int dimension() const;
  /// Dimension h of the input coordinates.
  int ambient_dimension() const;
  /// Number of points given to the constructor (#N, duplicates included).
  int num_points() const;
  /// Number of d-simplices #S.
  std::int64_t num_simplices() const;
  /// #S by d+1 vertex indices into the original point list. Each row is sorted ascending and the
  /// rows are sorted lexicographically, so simplex ids do not depend on CGAL's internal order.
  const RowMatrixXi& simplices() const;
  /// #S by d+1: neighbours(s, k) is the simplex sharing the facet opposite vertex k of simplex s,
  /// or -1 when that facet lies on the convex hull.
  const RowMatrixXi& neighbours() const;
  /// Dropped duplicate points, in increasing index order.
  const std::vector<DelaunayDuplicate>& duplicates() const;

  /// Locates a query: the simplex containing it and its barycentric coordinates.
  /// Walks the triangulation from a simplex incident to the nearest vertex (deterministic: the
  /// result depends on the query only). Barycentric coordinates in [-1e-12, 0) are roundoff; they
  /// are set to 0 and the rest renormalised.
  /// @param[in] query  #h coordinates
  /// @param[in] project_outside  when the query lies outside the convex hull (or off the affine
  ///   hull of lower-dimensional points), locate its nearest hull point instead of throwing
  /// @throws InvalidArgument  wrong length or non-finite coordinate
  /// @throws GeometryError  query outside the hull and project_outside is false
  DelaunayLocation locate(const Eigen::VectorXd& query, bool project_outside = false) const;

  /// locate() for each row of Q, in parallel (parallel_for); results do not depend on threads.
  /// @param[in] queries  #M by #h
  /// @throws GeometryError  naming the first query (by row) that is outside the hull
  DelaunayLocations locate_many(const RowMatrixXd& queries, bool project_outside = false) const;

  /// The nearest point of the convex hull of the points to `query` (exact: a small active-set
  /// QP on each hull facet, pruned by facet-hyperplane distance), located as locate() would.
  /// For a query inside the hull this is the query itself (projection_distance 0).
  DelaunayLocation nearest_hull_point(const Eigen::VectorXd& query) const;

  /// Verification only (tests): like locate() without projection but by scanning every simplex;
  /// returns simplex -1 when no simplex contains the query within `tolerance` (barycentric >=
  /// -tolerance).
  DelaunayLocation locate_by_scan(const Eigen::VectorXd& query, double tolerance = 1e-12) const;

  /// The query expressed in the affine-hull frame (#d) and the distance from the query to that
  /// affine hull.
  std::pair<Eigen::VectorXd, double> to_hull_frame(const Eigen::VectorXd& query) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Delaunay point location without the triangulation. For the points y_i (in the affine-hull frame,
/// as DelaunayD) and a query x, the linear program
///     min sum_i l_i |y_i|^2   s.t.   sum_i l_i y_i = x,  sum_i l_i = 1,  l >= 0
/// (solved exactly by CGAL's QP solver, CGAL::Gmpzf arithmetic on the double input, |y_i|^2 exact)
/// has an optimal basis whose points span the Delaunay simplex containing x, and l is x's
/// barycentric coordinates in it: the lower hull of the lifted points (y_i, |y_i|^2) projects to the
/// Delaunay triangulation, and the LP finds the point of that lower hull above x. The dual solution
/// is the hyperplane of that lower facet; the points on it (exact zero reduced cost) are the
/// vertices of the Delaunay cell containing x.
///
/// Deterministic rules (this is their documentation; tests: delaunay_lp_test.cpp, test_delaunay_lp.py):
///  - cell with more than d+1 vertices (cospherical points, e.g. a grid): the cell's points are
///    triangulated by CGAL's Delaunay_triangulation, whose symbolic perturbation depends only on
///    the points' lexicographic order, so this is the subdivision DelaunayD builds for all points;
///    x is located in it (same walk/exact locate as DelaunayD).
///  - x on a face shared by several simplices: the weights are unique (zero off the face); the
///    simplex is the LP's final basis when it has d+1 points, otherwise the simplex containing x
///    pulled 1e-9 of the way towards the centroid of the points. DelaunayD may report another
///    simplex of the same face there: only the vertices with non-zero weight are guaranteed equal.
///  - x outside the hull (project_outside): the nearest hull point z (Wolfe's method on all points,
///    as DelaunayD's facet QP) located as above (pulled towards the centroid so that it is inside).
class DelaunayLP {
 public:
  using RowMatrixXd = DelaunayD::RowMatrixXd;

  /// @param[in] points, rank_tolerance  as DelaunayD (same frame, same duplicate handling)
  /// @throws InvalidArgument, GeometryError  as DelaunayD
  explicit DelaunayLP(const RowMatrixXd& points, double rank_tolerance = 1e-10);
  ~DelaunayLP();
  DelaunayLP(DelaunayLP&&) noexcept;
  DelaunayLP& operator=(DelaunayLP&&) noexcept;
  DelaunayLP(const DelaunayLP&) = delete;
  DelaunayLP& operator=(const DelaunayLP&) = delete;

  int dimension() const;
  int ambient_dimension() const;
  int num_points() const;
  const std::vector<DelaunayDuplicate>& duplicates() const;

  /// As DelaunayD::locate, with `simplex` always -1 (there are no simplex ids) and `vertices`
  /// sorted ascending. `hint`: the vertices of a previous result (a sequence's previous step):
  /// when that simplex is Delaunay (checked) and contains the query (barycentric >= -1e-12) it is
  /// the answer, without an LP. Inside it that is the only Delaunay simplex containing x, so
  /// the result is the unhinted one; on a face it shares with other simplices the weights are the
  /// same (unique) but the simplex is the hinted one.
  DelaunayLocation locate(const Eigen::VectorXd& query, bool project_outside = false,
                          const Eigen::VectorXi* hint = nullptr) const;

  /// locate() for each row of Q, each row hinted by the previous one's simplex (sequences), in
  /// parallel over contiguous chunks; results do not depend on threads.
  DelaunayLocations locate_many(const RowMatrixXd& queries, bool project_outside = false) const;

  std::pair<Eigen::VectorXd, double> to_hull_frame(const Eigen::VectorXd& query) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace brdfmix

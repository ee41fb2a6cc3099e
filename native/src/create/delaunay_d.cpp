// DelaunayD: CGAL's dD Delaunay triangulation (Epick_d, dynamic dimension: exact predicates on
// double input) behind a std + Eigen interface. CGAL builds the triangulation; its adjacency is
// copied into plain arrays with canonical simplex ids so point location (a visibility walk with
// barycentric coordinates in double) is deterministic and thread-safe. CGAL's exact locate is
// kept as the fallback when roundoff stops the walk from terminating.
//
// DelaunayLP: the same point location without the triangulation, by CGAL's exact LP solver on the
// lifted points (see delaunay_d.h). It lives in this file so that CGAL stays in one place and the
// cospherical-cell rule can use the very triangulation class DelaunayD uses; that is why the file
// is over 600 lines (the two share the frame, the messages and the row-parallel locate_many).
#include "brdfmix/create/delaunay_d.h"

#include <CGAL/Delaunay_triangulation.h>
#include <CGAL/Epick_d.h>
#include <CGAL/Gmpzf.h>
#include <CGAL/QP_functions.h>
#include <CGAL/QP_models.h>
#include <CGAL/Triangulation_data_structure.h>
#include <CGAL/Triangulation_full_cell.h>
#include <CGAL/Triangulation_vertex.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <mutex>
#include <numeric>
#include <sstream>
#include <string>
#include <tuple>

#include "brdfmix/base/error.h"
#include "brdfmix/base/parallel.h"

namespace brdfmix {
namespace {

using K = CGAL::Epick_d<CGAL::Dynamic_dimension_tag>;
using Vb = CGAL::Triangulation_vertex<K, int>;     // data: index into the original points
using Cb = CGAL::Triangulation_full_cell<K, int>;  // data: canonical simplex id, -1 infinite
using Tds = CGAL::Triangulation_data_structure<CGAL::Dynamic_dimension_tag, Vb, Cb>;
using Dt = CGAL::Delaunay_triangulation<K, Tds>;
using Point = K::Point_d;

// Barycentric coordinates below -kRoundoff are a real "outside"; within it they are roundoff.
constexpr double kRoundoff = 1e-12;

std::string fmt(double x) {
  std::ostringstream s;
  s.precision(6);
  s << x;
  return s.str();
}

// Minimum-norm point of the convex hull of the columns of P (Wolfe 1976, "Finding the nearest
// point in a polytope": an active-set method that is exact up to roundoff and finite). Returns the
// convex weights, one per column. The columns of a hull facet are affinely independent, so every
// affine sub-problem is well posed.
Eigen::VectorXd min_norm_point(const Eigen::MatrixXd& P) {
  const int m = int(P.cols());
  Eigen::VectorXd weights = Eigen::VectorXd::Zero(m);
  double max_norm2 = 0.0;
  int j0 = 0;
  for (int j = 0; j < m; ++j) {
    const double n2 = P.col(j).squaredNorm();
    max_norm2 = std::max(max_norm2, n2);
    if (n2 < P.col(j0).squaredNorm()) j0 = j;
  }
  if (m == 1 || max_norm2 == 0.0) {
    weights[j0] = 1.0;
    return weights;
  }
  std::vector<int> S{j0};
  std::vector<double> w{1.0};
  Eigen::VectorXd x = P.col(j0);
  const double z1 = 1e-14, z2 = 1e-12;
  for (int major = 0; major < 8 * m + 8; ++major) {
    // Optimality: no vertex lies beyond the plane through x orthogonal to x.
    int j = 0;
    double best = std::numeric_limits<double>::infinity();
    for (int c = 0; c < m; ++c) {
      const double v = x.dot(P.col(c));
      if (v < best) best = v, j = c;
    }
    if (x.squaredNorm() - best <= z1 * max_norm2) break;
    if (std::find(S.begin(), S.end(), j) != S.end()) break;  // roundoff: no progress possible
    S.push_back(j);
    w.push_back(0.0);
    for (int minor = 0; minor < 4 * m + 4; ++minor) {
      // Affine minimiser of the points in S: alpha = e_0 + sum_i beta_i (e_i - e_0).
      const int k = int(S.size());
      Eigen::VectorXd alpha(k);
      if (k == 1) {
        alpha[0] = 1.0;
      } else {
        Eigen::MatrixXd D(P.rows(), k - 1);
        for (int i = 1; i < k; ++i) D.col(i - 1) = P.col(S[i]) - P.col(S[0]);
        const Eigen::VectorXd beta = D.colPivHouseholderQr().solve(-P.col(S[0]));
        alpha[0] = 1.0 - beta.sum();
        alpha.tail(k - 1) = beta;
      }
      if ((alpha.array() > z2).all()) {
        for (int i = 0; i < k; ++i) w[i] = alpha[i];
        break;
      }
      // Move from w towards alpha until the first weight reaches zero, then drop that point.
      double theta = std::numeric_limits<double>::infinity();
      int drop = -1;
      for (int i = 0; i < k; ++i) {
        if (alpha[i] > z2) continue;
        const double denom = w[i] - alpha[i];
        const double t = denom > 0.0 ? w[i] / denom : 0.0;
        if (t < theta) theta = t, drop = i;
      }
      theta = std::min(theta, 1.0);
      for (int i = 0; i < k; ++i) w[i] = theta * alpha[i] + (1.0 - theta) * w[i];
      w[drop] = 0.0;
      std::vector<int> S2;
      std::vector<double> w2;
      for (int i = 0; i < k; ++i)
        if (w[i] > 0.0) S2.push_back(S[i]), w2.push_back(w[i]);
      S.swap(S2);
      w.swap(w2);
    }
    x.setZero();
    for (std::size_t i = 0; i < S.size(); ++i) x += w[i] * P.col(S[i]);
  }
  for (std::size_t i = 0; i < S.size(); ++i) weights[S[i]] = w[i];
  weights /= weights.sum();
  return weights;
}

using RowMatrixXd = DelaunayD::RowMatrixXd;

// The points in an orthonormal frame of their affine hull (shared by DelaunayD and DelaunayLP).
struct Frame {
  int h = 0, d = 0, n = 0;
  Eigen::VectorXd mean;   // #h centre of the distinct points
  Eigen::MatrixXd basis;  // #h by d orthonormal basis of their affine hull
  RowMatrixXd coords;     // #N by d point coordinates in that basis (rows contiguous for CGAL)
  double off_tolerance = 0.0;
  std::vector<DelaunayDuplicate> duplicates;
  std::vector<int> kept;  // indices of the points that are vertices

  // Validates the points, drops exact duplicates (first occurrence kept) and sets up the frame.
  Frame(const RowMatrixXd& points, double rank_tolerance) {
    n = int(points.rows());
    h = int(points.cols());
    if (n == 0 || h == 0)
      throw InvalidArgument("Delaunay: expected a #N by #h point matrix with N >= 2 and h >= 1, got " +
                            std::to_string(n) + " by " + std::to_string(h));
    if (!(rank_tolerance > 0.0 && rank_tolerance < 1.0))
      throw InvalidArgument("Delaunay: rank_tolerance must be in (0, 1), got " + fmt(rank_tolerance));
    for (int i = 0; i < n; ++i)
      if (!points.row(i).allFinite())
        throw InvalidArgument("Delaunay: point " + std::to_string(i) + " has a non-finite coordinate");

    // Exact duplicates: sort rows lexicographically (ties by index), keep each group's first index.
    std::vector<int> order(n);
    std::iota(order.begin(), order.end(), 0);
    auto row_less = [&](int a, int b) {
      for (int j = 0; j < h; ++j)
        if (points(a, j) != points(b, j)) return points(a, j) < points(b, j);
      return a < b;
    };
    std::sort(order.begin(), order.end(), row_less);
    std::vector<int> kept_of(n, -1);
    for (int t = 0; t < n; ++t) {
      const int i = order[t];
      if (t > 0 && points.row(i) == points.row(order[t - 1]))
        kept_of[i] = kept_of[order[t - 1]];
      else
        kept_of[i] = i;
    }
    for (int i = 0; i < n; ++i)
      if (kept_of[i] == i)
        kept.push_back(i);
      else
        duplicates.push_back({i, kept_of[i]});
    const int distinct = int(kept.size());
    if (distinct < 2)
      throw GeometryError("Delaunay: needs at least 2 distinct points (and d+1 to span d dimensions), got " +
                          std::to_string(n) + " point(s) of which " + std::to_string(distinct) + " distinct");

    // Affine hull: SVD of the centred distinct points.
    Eigen::MatrixXd X(distinct, h);
    for (int t = 0; t < distinct; ++t) X.row(t) = points.row(kept[t]);
    mean = X.colwise().mean().transpose();
    X.rowwise() -= mean.transpose();
    Eigen::BDCSVD<Eigen::MatrixXd> svd(X, Eigen::ComputeThinV);
    const Eigen::VectorXd sigma = svd.singularValues();
    int rank = 0;
    for (int i = 0; i < sigma.size(); ++i)
      if (sigma[i] > rank_tolerance * sigma[0]) ++rank;
    d = rank;
    basis = svd.matrixV().leftCols(rank);
    Eigen::MatrixXd centred = points;
    centred.rowwise() -= mean.transpose();
    coords = centred * basis;
    const double radius = centred.rowwise().norm().maxCoeff();
    const double residual = (centred - coords * basis.transpose()).rowwise().norm().maxCoeff();
    off_tolerance = std::max(1e-9 * radius, 4.0 * residual);
  }

  // Drops point i as a duplicate of `of` (it coincides with it in the frame).
  void drop(int i, int of) {
    duplicates.push_back({i, of});
    kept.erase(std::find(kept.begin(), kept.end(), i));
  }
  void sort_duplicates() {
    std::sort(duplicates.begin(), duplicates.end(),
              [](const DelaunayDuplicate& a, const DelaunayDuplicate& b) { return a.index < b.index; });
  }

  std::pair<Eigen::VectorXd, double> to_frame(const Eigen::VectorXd& query) const {
    if (query.size() != h)
      throw InvalidArgument("Delaunay: query has " + std::to_string(query.size()) + " coordinates, expected " +
                            std::to_string(h));
    if (!query.allFinite()) throw InvalidArgument("Delaunay: query has a non-finite coordinate");
    const Eigen::VectorXd c = query - mean;
    Eigen::VectorXd x = basis.transpose() * c;
    return {x, (c - basis * x).norm()};
  }

  // Barycentric coordinates of x (#d) in the simplex with vertices v (d+1 point indices), by
  // solving the d-by-d system of the edge vectors from vertex 0.
  template <class Vertices>
  Eigen::VectorXd barycentric_in(const Vertices& v, const Eigen::VectorXd& x) const {
    const Eigen::RowVectorXd v0 = coords.row(v[0]);
    Eigen::MatrixXd T(d, d);
    for (int j = 0; j < d; ++j) T.col(j) = (coords.row(v[j + 1]) - v0).transpose();
    const Eigen::VectorXd mu = T.partialPivLu().solve(x - v0.transpose());
    Eigen::VectorXd l(d + 1);
    l[0] = 1.0 - mu.sum();
    l.tail(d) = mu;
    return l;
  }

  std::string outside_message(double distance) const {
    return "query is outside the hull of the creation space (distance " + fmt(distance) +
           " from it); pass project_outside=True to use the nearest hull point";
  }
  std::string off_hull_message(double off) const {
    return "query is off the " + std::to_string(d) +
           "-dimensional affine hull of the creation-space points (distance " + fmt(off) +
           "), so outside the hull of the creation space; pass project_outside=True "
           "to use the nearest hull point";
  }

  // The end of both locate()s for a query off the affine hull (distance off) or outside the hull
  // (`inside` false, projected onto it at distance dist): an error unless project_outside, else r
  // with the total distance. The nearest hull point of the query is that of its projection onto
  // the affine hull (Pythagoras), so the two distances combine.
  DelaunayLocation projected(DelaunayLocation r, bool inside, double off, double dist, bool project_outside) const {
    const double total = off > off_tolerance ? std::hypot(off, dist) : dist;
    if (!project_outside) {
      if (inside) throw GeometryError(off_hull_message(off));
      throw GeometryError(outside_message(total));
    }
    r.projection_distance = total;
    return r;
  }
};

DelaunayLocation clamped_location(Eigen::VectorXd l, Eigen::VectorXi vertices) {
  for (int i = 0; i < l.size(); ++i)
    if (l[i] < 0.0) l[i] = 0.0;
  l /= l.sum();
  DelaunayLocation r;
  r.vertices = std::move(vertices);
  r.barycentric = std::move(l);
  return r;
}

// Both locate_many()s: locate_row(query, previous) for each row of `queries` (#M by h), in parallel
// chunks of `grain` rows, `previous` being the vertices of the row before in the same chunk (empty
// at a chunk's start), so results do not depend on threads. An error names its row.
template <class LocateRow>
DelaunayLocations locate_rows(const RowMatrixXd& queries, int h, int d, std::size_t grain,
                              const LocateRow& locate_row) {
  if (queries.cols() != h)
    throw InvalidArgument("Delaunay: queries must be #M by " + std::to_string(h) + ", got " +
                          std::to_string(queries.rows()) + " by " + std::to_string(queries.cols()));
  const Eigen::Index M = queries.rows();
  DelaunayLocations out;
  out.simplex.resize(M);
  out.vertices.resize(M, d + 1);
  out.barycentric.resize(M, d + 1);
  out.projection_distance.resize(M);
  parallel_for(
      std::size_t(M),
      [&](std::size_t begin, std::size_t end) {
        Eigen::VectorXi previous;
        for (std::size_t i = begin; i < end; ++i) {
          const auto row = Eigen::Index(i);
          DelaunayLocation r;
          try {
            r = locate_row(queries.row(row).transpose(), previous);
          } catch (const GeometryError& e) {
            throw GeometryError("query row " + std::to_string(i) + ": " + e.what());
          } catch (const InvalidArgument& e) {
            throw InvalidArgument("query row " + std::to_string(i) + ": " + e.what());
          }
          previous = r.vertices;
          out.simplex[row] = r.simplex;
          out.vertices.row(row) = r.vertices.transpose();
          out.barycentric.row(row) = r.barycentric.transpose();
          out.projection_distance[row] = r.projection_distance;
        }
      },
      grain);
  return out;
}

}  // namespace

struct DelaunayD::Impl : Frame {
  using Frame::Frame;
  RowMatrixXi simplices, neighbours;
  std::vector<int> vertex_simplex;  // #N: smallest simplex id incident to the point (-1 dropped)
  // Hull facets (simplex, opposite local vertex) and their unit hyperplanes (a.x + b = 0, the hull
  // on the side a.x + b >= 0), for a lower bound on the distance from a query to each facet.
  std::vector<std::pair<int, int>> hull_facets;
  Eigen::MatrixXd facet_normals;  // #F by d
  Eigen::VectorXd facet_offsets;  // #F
  std::unique_ptr<Dt> dt;
  mutable std::mutex dt_mutex;  // CGAL's locate uses a mutable random generator

  // Barycentric coordinates of x (#d) in simplex s, by solving the d-by-d system of the edge
  // vectors from vertex 0 (the (d+1) system [V; 1] l = [x; 1] with the row of ones eliminated).
  Eigen::VectorXd barycentric(int s, const Eigen::VectorXd& x) const { return barycentric_in(simplices.row(s), x); }

  DelaunayLocation make_location(int s, Eigen::VectorXd l) const {
    DelaunayLocation r = clamped_location(std::move(l), simplices.row(s).transpose());
    r.simplex = s;
    return r;
  }

  int nearest_vertex(const Eigen::VectorXd& x) const {
    int best = kept.front();
    double best_d2 = std::numeric_limits<double>::infinity();
    for (int i : kept) {
      const double d2 = (coords.row(i).transpose() - x).squaredNorm();
      if (d2 < best_d2) best_d2 = d2, best = i;
    }
    return best;
  }

  // Visibility walk: from a simplex, step through the facet with the most negative barycentric
  // coordinate. In a Delaunay triangulation this terminates (Edelsbrunner's acyclicity); the step
  // cap only catches roundoff cycles. Returns {simplex, -1} when found, {simplex, k} when leaving
  // the hull through facet k, {-1, -1} when the cap was hit.
  std::pair<int, int> walk(const Eigen::VectorXd& x, Eigen::VectorXd& l) const {
    int s = vertex_simplex[nearest_vertex(x)];
    const std::int64_t cap = std::int64_t(simplices.rows()) + 16;
    for (std::int64_t step = 0; step < cap; ++step) {
      l = barycentric(s, x);
      if (!l.allFinite()) return {-1, -1};
      int k;
      const double lmin = l.minCoeff(&k);
      if (lmin >= -kRoundoff) return {s, -1};
      const int next = neighbours(s, k);
      if (next < 0) return {s, k};
      s = next;
    }
    return {-1, -1};
  }

  // CGAL's exact locate (filtered predicates), serialised. Returns the simplex id or -1 outside.
  int exact_locate(const Eigen::VectorXd& x) const {
    std::lock_guard<std::mutex> lock(dt_mutex);
    const Point p(x.data(), x.data() + d);
    Dt::Locate_type lt;
    Dt::Face face(dt->maximal_dimension());
    Dt::Facet facet;
    const auto cell = dt->locate(p, lt, face, facet);
    if (lt == Dt::OUTSIDE_CONVEX_HULL || lt == Dt::OUTSIDE_AFFINE_HULL || dt->is_infinite(cell)) return -1;
    return cell->data();
  }

  // In-hull-frame location; returns simplex -1 when x is outside the convex hull.
  DelaunayLocation locate_in_frame(const Eigen::VectorXd& x) const {
    Eigen::VectorXd l;
    const auto [s, k] = walk(x, l);
    if (s >= 0 && k < 0) return make_location(s, l);
    if (s >= 0) return DelaunayLocation{};  // left the hull through facet k
    const int e = exact_locate(x);
    if (e < 0) return DelaunayLocation{};
    return make_location(e, barycentric(e, x));
  }

  // Exact nearest point of the hull to x (#d, in the frame): Wolfe's QP on each hull facet that x
  // sees, in order of increasing distance to the facet's hyperplane (a lower bound), stopping when
  // the bound exceeds the best distance found. Returns the location and the distance.
  std::pair<DelaunayLocation, double> nearest_on_boundary(const Eigen::VectorXd& x) const {
    // Only facets that see x can hold the nearest point: q - p* lies in the normal cone at p*,
    // so some facet through p* has q strictly on its outer side. A facet's hyperplane distance
    // bounds the distance to the facet from below.
    const int F = int(hull_facets.size());
    const Eigen::VectorXd signed_value = facet_normals * x + facet_offsets;  // < 0: x sees the facet
    const double slack = 1e-12 * (1.0 + x.norm());
    std::vector<int> order;
    for (int f = 0; f < F; ++f)
      if (signed_value[f] < slack) order.push_back(f);
    const Eigen::VectorXd bound = signed_value.cwiseAbs();
    std::sort(order.begin(), order.end(),
              [&](int a, int b) { return bound[a] < bound[b] || (bound[a] == bound[b] && a < b); });
    double best = std::numeric_limits<double>::infinity();
    int best_s = -1;
    Eigen::VectorXd best_l;
    Eigen::MatrixXd P(d, d);
    for (int f : order) {
      if (bound[f] > best) break;
      const auto [s, k] = hull_facets[f];
      for (int i = 0, c = 0; i <= d; ++i)
        if (i != k) P.col(c++) = coords.row(simplices(s, i)).transpose() - x;
      const Eigen::VectorXd w = min_norm_point(P);
      const double dist = (P * w).norm();
      if (dist < best) {
        best = dist;
        best_s = s;
        best_l = Eigen::VectorXd::Zero(d + 1);
        for (int i = 0, c = 0; i <= d; ++i)
          if (i != k) best_l[i] = w[c++];
      }
    }
    return {make_location(best_s, best_l), best};
  }
};

DelaunayD::DelaunayD(const RowMatrixXd& points, double rank_tolerance)
    : impl_(std::make_unique<Impl>(points, rank_tolerance)) {
  Impl& m = *impl_;
  // CGAL triangulation, one insertion at a time (N is small) so points that coincide after the
  // projection onto the affine hull are caught and reported like exact duplicates.
  m.dt = std::make_unique<Dt>(m.d);
  Dt::Full_cell_handle hint;
  for (int i : std::vector<int>(m.kept)) {
    const Point p(m.coords.row(i).data(), m.coords.row(i).data() + m.d);
    const auto before = m.dt->number_of_vertices();
    const auto v = m.dt->insert(p, hint);
    if (m.dt->number_of_vertices() == before) {
      m.drop(i, v->data());
    } else {
      v->data() = i;
    }
    hint = v->full_cell();
  }
  m.sort_duplicates();
  if (m.dt->current_dimension() != m.d)
    throw GeometryError("Delaunay: the " + std::to_string(m.kept.size()) + " distinct points span " +
                        std::to_string(m.d) + " dimensions by SVD but CGAL triangulated them in " +
                        std::to_string(m.dt->current_dimension()) +
                        " (nearly degenerate input); pass a larger rank_tolerance");

  // Canonical simplices: sorted vertex indices, rows sorted lexicographically.
  std::vector<std::pair<std::vector<int>, Dt::Full_cell_handle>> cells;
  for (auto c = m.dt->full_cells_begin(); c != m.dt->full_cells_end(); ++c) c->data() = -1;
  for (Dt::Full_cell_handle c = m.dt->full_cells_begin(); c != m.dt->full_cells_end(); ++c) {
    if (m.dt->is_infinite(c)) continue;
    std::vector<int> vs(m.d + 1);
    for (int i = 0; i <= m.d; ++i) vs[i] = c->vertex(i)->data();
    std::sort(vs.begin(), vs.end());
    cells.emplace_back(std::move(vs), c);
  }
  std::sort(cells.begin(), cells.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  const int S = int(cells.size());
  m.simplices.resize(S, m.d + 1);
  m.neighbours.resize(S, m.d + 1);
  for (int s = 0; s < S; ++s) {
    cells[s].second->data() = s;
    for (int i = 0; i <= m.d; ++i) m.simplices(s, i) = cells[s].first[i];
  }
  for (int s = 0; s < S; ++s) {
    const auto c = cells[s].second;
    for (int i = 0; i <= m.d; ++i) {
      const int vi = c->vertex(i)->data();
      const int k = int(std::lower_bound(cells[s].first.begin(), cells[s].first.end(), vi) - cells[s].first.begin());
      m.neighbours(s, k) = c->neighbor(i)->data();
    }
  }
  m.vertex_simplex.assign(m.n, -1);
  for (int s = 0; s < S; ++s)
    for (int i = 0; i <= m.d; ++i)
      if (m.vertex_simplex[m.simplices(s, i)] < 0) m.vertex_simplex[m.simplices(s, i)] = s;

  // Hull facets with their hyperplanes: barycentric coordinate k of simplex s is affine in x,
  // l_k(x) = a.x + b, zero on the facet and positive towards the hull.
  for (int s = 0; s < S; ++s)
    for (int k = 0; k <= m.d; ++k)
      if (m.neighbours(s, k) < 0) m.hull_facets.emplace_back(s, k);
  const int F = int(m.hull_facets.size());
  m.facet_normals.resize(F, m.d);
  m.facet_offsets.resize(F);
  for (int f = 0; f < F; ++f) {
    const auto [s, k] = m.hull_facets[f];
    const Eigen::VectorXd zero = Eigen::VectorXd::Zero(m.d);
    const double b = m.barycentric(s, zero)[k];
    Eigen::VectorXd a(m.d);
    for (int j = 0; j < m.d; ++j) a[j] = m.barycentric(s, Eigen::VectorXd::Unit(m.d, j))[k] - b;
    const double norm = a.norm();
    m.facet_normals.row(f) = (a / norm).transpose();
    m.facet_offsets[f] = b / norm;
  }
}

DelaunayD::~DelaunayD() = default;
DelaunayD::DelaunayD(DelaunayD&&) noexcept = default;
DelaunayD& DelaunayD::operator=(DelaunayD&&) noexcept = default;

int DelaunayD::dimension() const { return impl_->d; }
int DelaunayD::ambient_dimension() const { return impl_->h; }
int DelaunayD::num_points() const { return impl_->n; }
std::int64_t DelaunayD::num_simplices() const { return impl_->simplices.rows(); }
const DelaunayD::RowMatrixXi& DelaunayD::simplices() const { return impl_->simplices; }
const DelaunayD::RowMatrixXi& DelaunayD::neighbours() const { return impl_->neighbours; }
const std::vector<DelaunayDuplicate>& DelaunayD::duplicates() const { return impl_->duplicates; }

std::pair<Eigen::VectorXd, double> DelaunayD::to_hull_frame(const Eigen::VectorXd& query) const {
  return impl_->to_frame(query);
}

DelaunayLocation DelaunayD::locate(const Eigen::VectorXd& query, bool project_outside) const {
  const Impl& m = *impl_;
  const auto [x, off] = to_hull_frame(query);
  const bool off_hull = off > m.off_tolerance;
  DelaunayLocation r = m.locate_in_frame(x);
  const bool inside = r.simplex >= 0;
  if (inside && !off_hull) return r;
  double dist = 0.0;
  if (!inside) std::tie(r, dist) = m.nearest_on_boundary(x);
  return m.projected(std::move(r), inside, off, dist, project_outside);
}

DelaunayLocation DelaunayD::nearest_hull_point(const Eigen::VectorXd& query) const { return locate(query, true); }

DelaunayLocations DelaunayD::locate_many(const RowMatrixXd& queries, bool project_outside) const {
  return locate_rows(queries, impl_->h, impl_->d, 256,
                     [&](const Eigen::VectorXd& q, const Eigen::VectorXi&) { return locate(q, project_outside); });
}

DelaunayLocation DelaunayD::locate_by_scan(const Eigen::VectorXd& query, double tolerance) const {
  const Impl& m = *impl_;
  const auto [x, off] = to_hull_frame(query);
  (void)off;
  for (int s = 0; s < m.simplices.rows(); ++s) {
    const Eigen::VectorXd l = m.barycentric(s, x);
    if (l.minCoeff() >= -tolerance) return m.make_location(s, l);
  }
  return DelaunayLocation{};
}

// --------------------------------------------------------------------------------------------------
// DelaunayLP
// --------------------------------------------------------------------------------------------------
namespace {
using ET = CGAL::Gmpzf;  // exact: every double is a Gmpzf, and so are sums of their products
using Exact = CGAL::Quotient<ET>;
using LP = CGAL::Nonnegative_linear_program_from_iterators<const ET* const*, const ET*, const CGAL::Comparison_result*,
                                                           const ET*>;
// A query deeper than this inside a hinted simplex skips the LP (see DelaunayLP::locate).
constexpr double kHintMargin = 1e-9;
// How far (relative to the distance to the centroid) a query on a lower face is pulled inwards to
// pick one full simplex containing it.
constexpr double kPull = 1e-9;
}  // namespace

struct DelaunayLP::Impl : Frame {
  std::vector<int> var;                  // LP variable -> original point index (the kept points)
  std::vector<std::vector<ET>> columns;  // per variable: its d coordinates and a 1
  std::vector<const ET*> column_ptr;
  std::vector<ET> cost;  // |y_i|^2, exact
  std::vector<CGAL::Comparison_result> equal;
  Eigen::VectorXd centroid;  // #d mean of the kept points (inside the hull)
  double scale = 1.0;        // 1 + the largest coordinate magnitude (roundoff scale)

  Impl(const RowMatrixXd& points, double rank_tolerance) : Frame(points, rank_tolerance) {
    // Points that coincide only after the projection onto the affine hull are dropped as
    // DelaunayD drops them (CGAL's insert finds the earlier, identical point).
    std::map<std::vector<double>, int> seen;
    for (int i : std::vector<int>(kept)) {
      std::vector<double> key(coords.row(i).data(), coords.row(i).data() + d);
      const auto [it, fresh] = seen.emplace(std::move(key), i);
      if (!fresh) drop(i, it->second);
    }
    sort_duplicates();
    if (int(kept.size()) < d + 1)
      throw GeometryError("Delaunay: the " + std::to_string(kept.size()) + " distinct points span " +
                          std::to_string(d) + " dimensions by SVD but need " + std::to_string(d + 1) +
                          " distinct points in their frame; pass a larger rank_tolerance");
    var = kept;
    columns.resize(var.size());
    cost.resize(var.size());
    centroid = Eigen::VectorXd::Zero(d);
    for (std::size_t v = 0; v < var.size(); ++v) {
      ET c(0);
      columns[v].resize(d + 1);
      for (int j = 0; j < d; ++j) {
        const double y = coords(var[v], j);
        columns[v][j] = ET(y);
        c = c + ET(y) * ET(y);
      }
      columns[v][d] = ET(1);
      cost[v] = c;
      column_ptr.push_back(columns[v].data());
      centroid += coords.row(var[v]).transpose();
    }
    centroid /= double(var.size());
    scale = 1.0 + coords.cwiseAbs().maxCoeff();
    equal.assign(d + 1, CGAL::EQUAL);
  }

  // The Delaunay LP at x: false when x is outside the hull (infeasible). Otherwise the points of
  // the lower facet (exact zero reduced cost) as variables, and the primal weights per variable.
  bool solve(const Eigen::VectorXd& x, std::vector<int>& cell, std::vector<double>& weight) const {
    std::vector<ET> b(d + 1);
    for (int j = 0; j < d; ++j) b[j] = ET(x[j]);
    b[d] = ET(1);
    const LP lp(int(var.size()), d + 1, column_ptr.data(), b.data(), equal.data(), cost.data());
    const auto sol = CGAL::solve_nonnegative_linear_program(lp, ET());
    if (sol.is_infeasible()) return false;
    if (!sol.is_optimal())
      throw GeometryError("Delaunay LP: CGAL's solver ended without an optimum (status " +
                          std::to_string(int(sol.status())) + ")");
    const std::vector<Exact> dual(sol.optimality_certificate_begin(), sol.optimality_certificate_end());
    cell.clear();
    for (std::size_t v = 0; v < var.size(); ++v) {
      Exact r(cost[v]);
      for (int j = 0; j <= d; ++j) r += dual[j] * columns[v][j];  // c_v + dual . A_v >= 0
      if (CGAL::is_zero(r)) cell.push_back(int(v));
    }
    weight.assign(var.size(), 0.0);
    auto value = sol.variable_values_begin();
    for (std::size_t v = 0; v < var.size(); ++v, ++value) weight[v] = CGAL::to_double(*value);
    return true;
  }

  Eigen::VectorXi sorted_vertices(std::vector<int> v) const {
    std::sort(v.begin(), v.end());
    return Eigen::Map<const Eigen::VectorXi>(v.data(), Eigen::Index(v.size()));
  }

  // Whether the simplex with these vertices (point indices) is one of the Delaunay triangulation's
  // (no point strictly inside its circumsphere, tested in double with a relative margin): guards
  // the hint, which callers pass back from an earlier result.
  bool is_delaunay(const Eigen::VectorXi& v) const {
    for (int i = 0; i <= d; ++i)
      if (v[i] < 0 || v[i] >= n || std::find(var.begin(), var.end(), v[i]) == var.end()) return false;
    Eigen::VectorXd ab;
    if (!lifted_plane(v, ab)) return false;
    const double margin = 1e-9 * scale * scale;
    for (int p : var)
      if (lifted_residual(p, ab) < -margin) return false;
    return true;
  }

  // The lifted hyperplane |y|^2 = a.y + b through the simplex's vertices, as ab = (a, b): the
  // circumsphere test of both Delaunay checks. False when the vertices are affinely dependent.
  bool lifted_plane(const Eigen::VectorXi& v, Eigen::VectorXd& ab) const {
    Eigen::MatrixXd A(d + 1, d + 1);
    Eigen::VectorXd rhs(d + 1);
    for (int i = 0; i <= d; ++i) {
      A.row(i).head(d) = coords.row(v[i]);
      A(i, d) = 1.0;
      rhs[i] = coords.row(v[i]).squaredNorm();
    }
    Eigen::FullPivLU<Eigen::MatrixXd> lu(A);
    if (lu.rank() < d + 1) return false;
    ab = lu.solve(rhs);
    return true;
  }

  // Point p's height above the lifted hyperplane ab: < 0 inside the circumsphere, > 0 outside.
  double lifted_residual(int p, const Eigen::VectorXd& ab) const {
    return coords.row(p).squaredNorm() - coords.row(p).dot(ab.head(d)) - ab[d];
  }

  bool affinely_independent(const std::vector<int>& vertices) const {
    Eigen::MatrixXd E(d, d);
    for (int j = 0; j < d; ++j) E.col(j) = (coords.row(vertices[j + 1]) - coords.row(vertices[0])).transpose();
    Eigen::FullPivLU<Eigen::MatrixXd> lu(E);
    return lu.rank() == d;
  }

  // The simplex of a cospherical cell containing x: CGAL's Delaunay triangulation of the cell's
  // points (symbolic perturbation by lexicographic order, as DelaunayD's of all the points).
  // Empty when the cell's points span fewer than d dimensions.
  std::vector<int> cell_simplex(const std::vector<int>& cell_points, const Eigen::VectorXd& x) const {
    std::vector<int> pts(cell_points);
    std::sort(pts.begin(), pts.end());
    Dt dt(d);
    for (int i : pts) {
      const Point p(coords.row(i).data(), coords.row(i).data() + d);
      dt.insert(p)->data() = i;
    }
    if (dt.current_dimension() != d) return {};
    const Point p(x.data(), x.data() + d);
    Dt::Locate_type lt;
    Dt::Face face(dt.maximal_dimension());
    Dt::Facet facet;
    auto c = dt.locate(p, lt, face, facet);
    if (lt == Dt::OUTSIDE_CONVEX_HULL || lt == Dt::OUTSIDE_AFFINE_HULL || dt.is_infinite(c)) {
      // On the cell's boundary by roundoff of x: the finite cell nearest to x instead.
      double best = std::numeric_limits<double>::infinity();
      for (auto f = dt.full_cells_begin(); f != dt.full_cells_end(); ++f) {
        if (dt.is_infinite(f)) continue;
        std::vector<int> v(d + 1);
        for (int i = 0; i <= d; ++i) v[i] = f->vertex(i)->data();
        const double m = -barycentric_in(v, x).minCoeff();
        if (m < best) best = m, c = f;
      }
    }
    std::vector<int> v(d + 1);
    for (int i = 0; i <= d; ++i) v[i] = c->vertex(i)->data();
    std::sort(v.begin(), v.end());
    return v;
  }

  // Whether every kept point off the simplex v lies strictly outside its circumsphere (by the margin
  // is_delaunay allows inside): no cospherical tie, so v is the triangulation's simplex whatever the
  // tie rule, and the double test cannot be wrong (its error is far below the margin).
  bool is_strictly_delaunay(const Eigen::VectorXi& v) const {
    Eigen::VectorXd ab;
    if (!lifted_plane(v, ab)) return false;
    const double margin = 1e-9 * scale * scale;
    for (int p : var) {
      if (std::find(v.data(), v.data() + v.size(), p) != v.data() + v.size()) continue;
      if (!(lifted_residual(p, ab) > margin)) return false;
    }
    return true;
  }

  // Walks from the Delaunay simplex `start` towards x (x outside it): across the facet opposite the
  // most negative barycentric coordinate to the neighbour there, the facet's pencil of spheres
  // pushed across it until it meets its first point. Returns a location only when x ends strictly
  // inside a strictly Delaunay simplex (then that simplex is the only one containing x, and the LP
  // would give it too); empty on a tie, the hull boundary, a face or too many steps: the LP decides.
  DelaunayLocation walk(const Eigen::VectorXi& start, const Eigen::VectorXd& x) const {
    Eigen::VectorXi S = start;
    for (int step = 0; step < 4 * (d + 1); ++step) {
      const Eigen::VectorXd l = barycentric_in(S, x);
      if (!l.allFinite()) return DelaunayLocation{};
      Eigen::Index out;
      const double lmin = l.minCoeff(&out);
      if (lmin >= kHintMargin) {
        if (step == 0 || !is_strictly_delaunay(S)) return DelaunayLocation{};
        return clamped_location(l, S);
      }
      if (lmin > -kHintMargin) return DelaunayLocation{};  // on a face: the LP's tie rule
      // The facet F = S without vertex `out`; its sphere pencil: centre c0 + lambda n.
      std::vector<int> F;
      for (int i = 0; i <= d; ++i)
        if (i != out) F.push_back(S[i]);
      const Eigen::VectorXd f0 = coords.row(F[0]).transpose();
      Eigen::MatrixXd E(d, d - 1);
      for (int j = 1; j < d; ++j) E.col(j - 1) = coords.row(F[j]).transpose() - f0;
      Eigen::VectorXd n;
      Eigen::VectorXd c0 = f0;
      if (d > 1) {
        const Eigen::MatrixXd G = E.transpose() * E;
        const Eigen::VectorXd mu = G.fullPivLu().solve(0.5 * G.diagonal());
        c0 += E * mu;
        Eigen::HouseholderQR<Eigen::MatrixXd> qr(E);
        n = Eigen::MatrixXd(qr.householderQ()).col(d - 1);
      } else {
        n = Eigen::VectorXd::Ones(1);
      }
      const Eigen::VectorXd s_out = coords.row(S[out]).transpose();
      if (n.dot(s_out - f0) > 0) n = -n;  // n points away from the vertex left behind
      const double spread = scale;
      int best = -1;
      double best_lambda = std::numeric_limits<double>::infinity(), second = best_lambda;
      for (int p : var) {
        const Eigen::VectorXd y = coords.row(p).transpose();
        const double side = n.dot(y - f0);
        if (!(side > 1e-9 * spread)) continue;  // not strictly beyond F (F's own points included)
        // |c - y|^2 = |c - f0|^2 with c = c0 + lambda n.
        const double lambda = (f0.squaredNorm() - y.squaredNorm() - 2.0 * c0.dot(f0 - y)) / (2.0 * n.dot(f0 - y));
        if (lambda < best_lambda) {
          second = best_lambda;
          best_lambda = lambda;
          best = p;
        } else if (lambda < second) {
          second = lambda;
        }
      }
      if (best < 0) return DelaunayLocation{};  // F is on the hull: x is outside or on it
      if (second - best_lambda <= 1e-9 * (std::abs(best_lambda) + spread)) return DelaunayLocation{};  // a tie
      F.push_back(best);
      std::sort(F.begin(), F.end());
      S = Eigen::Map<const Eigen::VectorXi>(F.data(), Eigen::Index(F.size()));
    }
    return DelaunayLocation{};
  }

  // Location of x (#d, in the frame) or an empty location (no vertices) when x is outside the hull.
  DelaunayLocation locate_in_frame(const Eigen::VectorXd& x, const Eigen::VectorXi* hint, int pulls = 0) const {
    if (hint && hint->size() == d + 1 && is_delaunay(*hint)) {
      const Eigen::VectorXd l = barycentric_in(*hint, x);
      // Deep inside: the only Delaunay simplex containing x. On its boundary (a face shared with
      // other simplices, e.g. a sequence along a hull edge): one of those containing x, with the
      // same (unique) weights as any other.
      if (l.allFinite() && l.minCoeff() >= -kRoundoff) return clamped_location(l, *hint);
      // Outside it: walk to x's simplex (a drag or a sequence crosses into a neighbour), the LP only
      // when the walk cannot decide.
      DelaunayLocation r = walk(*hint, x);
      if (r.vertices.size() > 0) return r;
    }
    std::vector<int> cell;
    std::vector<double> weight;
    if (!solve(x, cell, weight)) return DelaunayLocation{};
    std::vector<int> vertices;
    for (int v : cell) vertices.push_back(var[v]);
    if (int(vertices.size()) == d + 1 && affinely_independent(vertices)) {
      // The Delaunay simplex; its weights are the LP's (exact, rounded once).
      std::vector<std::pair<int, double>> vw;
      for (int v : cell) vw.emplace_back(var[v], weight[v]);
      std::sort(vw.begin(), vw.end());
      Eigen::VectorXi vs(d + 1);
      Eigen::VectorXd l(d + 1);
      for (int i = 0; i <= d; ++i) vs[i] = vw[i].first, l[i] = vw[i].second;
      return clamped_location(l, vs);
    }
    if (int(vertices.size()) > d + 1) {
      const std::vector<int> simplex = cell_simplex(vertices, x);
      if (!simplex.empty()) return clamped_location(barycentric_in(simplex, x), sorted_vertices(simplex));
    }
    // x on a lower-dimensional face and the LP's dual touches only that face: pull x inwards.
    if (pulls >= 3) throw GeometryError("Delaunay LP: no full simplex found around the query (degenerate input)");
    const Eigen::VectorXd inner = x + std::pow(1e3, pulls) * kPull * (centroid - x);
    DelaunayLocation r = locate_in_frame(inner, nullptr, pulls + 1);
    if (r.vertices.size() == 0) return r;
    return clamped_location(barycentric_in(r.vertices, x), r.vertices);
  }

  // Nearest hull point of x (Wolfe's method on all points) located as an inside point, and the
  // distance to it.
  std::pair<DelaunayLocation, double> nearest_hull_point(const Eigen::VectorXd& x) const {
    Eigen::MatrixXd P(d, Eigen::Index(var.size()));
    for (std::size_t v = 0; v < var.size(); ++v) P.col(Eigen::Index(v)) = coords.row(var[v]).transpose() - x;
    const Eigen::VectorXd w = min_norm_point(P);
    const Eigen::VectorXd z = x + P * w;
    // z lies on the hull boundary up to roundoff: locate it pulled inwards, weigh z in that simplex.
    for (int pulls = 0; pulls < 3; ++pulls) {
      const Eigen::VectorXd inner = z + std::pow(1e3, pulls) * kPull * (centroid - z);
      DelaunayLocation r = locate_in_frame(inner, nullptr, 1);
      if (r.vertices.size() == 0) continue;
      return {clamped_location(barycentric_in(r.vertices, z), r.vertices), (P * w).norm()};
    }
    throw GeometryError("Delaunay LP: the nearest hull point could not be located (degenerate input)");
  }
};

DelaunayLP::DelaunayLP(const RowMatrixXd& points, double rank_tolerance)
    : impl_(std::make_unique<Impl>(points, rank_tolerance)) {}
DelaunayLP::~DelaunayLP() = default;
DelaunayLP::DelaunayLP(DelaunayLP&&) noexcept = default;
DelaunayLP& DelaunayLP::operator=(DelaunayLP&&) noexcept = default;

int DelaunayLP::dimension() const { return impl_->d; }
int DelaunayLP::ambient_dimension() const { return impl_->h; }
int DelaunayLP::num_points() const { return impl_->n; }
const std::vector<DelaunayDuplicate>& DelaunayLP::duplicates() const { return impl_->duplicates; }

std::pair<Eigen::VectorXd, double> DelaunayLP::to_hull_frame(const Eigen::VectorXd& query) const {
  return impl_->to_frame(query);
}

DelaunayLocation DelaunayLP::locate(const Eigen::VectorXd& query, bool project_outside,
                                    const Eigen::VectorXi* hint) const {
  const Impl& m = *impl_;
  const auto [x, off] = m.to_frame(query);
  const bool off_hull = off > m.off_tolerance;
  DelaunayLocation r = m.locate_in_frame(x, hint);
  const bool inside = r.vertices.size() > 0;
  if (inside && !off_hull) return r;
  double dist = 0.0;
  if (!inside) {
    std::tie(r, dist) = m.nearest_hull_point(x);
    // Within roundoff of the hull (a query on a hull facet computed in double) is inside, as
    // DelaunayD's walk accepts barycentric coordinates down to -1e-12.
    if (dist <= kRoundoff * m.scale) {
      dist = 0.0;
      if (!off_hull) return r;
    }
  }
  return m.projected(std::move(r), inside, off, dist, project_outside);
}

DelaunayLocations DelaunayLP::locate_many(const RowMatrixXd& queries, bool project_outside) const {
  // Each row hinted by the previous one (a sequence's steps); small chunks, as an LP is costly.
  return locate_rows(queries, impl_->h, impl_->d, 8, [&](const Eigen::VectorXd& q, const Eigen::VectorXi& previous) {
    return locate(q, project_outside, previous.size() ? &previous : nullptr);
  });
}

}  // namespace brdfmix

// DelaunayD: CGAL's dD Delaunay triangulation (Epick_d, dynamic dimension: exact predicates on
// double input) behind a std + Eigen interface. CGAL builds the triangulation; its adjacency is
// copied into plain arrays with canonical simplex ids so point location (a visibility walk with
// barycentric coordinates in double) is deterministic and thread-safe. CGAL's exact locate is
// kept as the fallback when roundoff stops the walk from terminating.
#include "brdfmix/create/delaunay_d.h"

#include <CGAL/Delaunay_triangulation.h>
#include <CGAL/Epick_d.h>
#include <CGAL/Triangulation_data_structure.h>
#include <CGAL/Triangulation_full_cell.h>
#include <CGAL/Triangulation_vertex.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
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
using Vb = CGAL::Triangulation_vertex<K, int>;       // data: index into the original points
using Cb = CGAL::Triangulation_full_cell<K, int>;    // data: canonical simplex id, -1 infinite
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

}  // namespace

struct DelaunayD::Impl {
  int h = 0, d = 0, n = 0;
  Eigen::VectorXd mean;    // #h centre of the distinct points
  Eigen::MatrixXd basis;   // #h by d orthonormal basis of their affine hull
  RowMatrixXd coords;      // #N by d point coordinates in that basis (rows contiguous for CGAL)
  double off_tolerance = 0.0;
  RowMatrixXi simplices, neighbours;
  std::vector<DelaunayDuplicate> duplicates;
  std::vector<int> kept;            // indices of the points that are vertices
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
  Eigen::VectorXd barycentric(int s, const Eigen::VectorXd& x) const {
    const Eigen::RowVectorXd v0 = coords.row(simplices(s, 0));
    Eigen::MatrixXd T(d, d);
    for (int j = 0; j < d; ++j) T.col(j) = (coords.row(simplices(s, j + 1)) - v0).transpose();
    const Eigen::VectorXd mu = T.partialPivLu().solve(x - v0.transpose());
    Eigen::VectorXd l(d + 1);
    l[0] = 1.0 - mu.sum();
    l.tail(d) = mu;
    return l;
  }

  DelaunayLocation make_location(int s, Eigen::VectorXd l) const {
    for (int i = 0; i <= d; ++i)
      if (l[i] < 0.0) l[i] = 0.0;
    l /= l.sum();
    DelaunayLocation r;
    r.simplex = s;
    r.vertices = simplices.row(s).transpose();
    r.barycentric = std::move(l);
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
    std::sort(order.begin(), order.end(), [&](int a, int b) {
      return bound[a] < bound[b] || (bound[a] == bound[b] && a < b);
    });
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

  std::string outside_message(double distance) const {
    return "query is outside the hull of the creation space (distance " + fmt(distance) +
           " from it); pass project_outside=True to use the nearest hull point";
  }
};

DelaunayD::DelaunayD(const RowMatrixXd& points, double rank_tolerance) : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.n = int(points.rows());
  m.h = int(points.cols());
  if (m.n == 0 || m.h == 0)
    throw InvalidArgument("Delaunay: expected a #N by #h point matrix with N >= 2 and h >= 1, got " +
                          std::to_string(m.n) + " by " + std::to_string(m.h));
  if (!(rank_tolerance > 0.0 && rank_tolerance < 1.0))
    throw InvalidArgument("Delaunay: rank_tolerance must be in (0, 1), got " + fmt(rank_tolerance));
  for (int i = 0; i < m.n; ++i)
    if (!points.row(i).allFinite())
      throw InvalidArgument("Delaunay: point " + std::to_string(i) + " has a non-finite coordinate");

  // Exact duplicates: sort rows lexicographically (ties by index), keep each group's first index.
  std::vector<int> order(m.n);
  std::iota(order.begin(), order.end(), 0);
  auto row_less = [&](int a, int b) {
    for (int j = 0; j < m.h; ++j)
      if (points(a, j) != points(b, j)) return points(a, j) < points(b, j);
    return a < b;
  };
  std::sort(order.begin(), order.end(), row_less);
  std::vector<int> kept_of(m.n, -1);
  for (int t = 0; t < m.n; ++t) {
    const int i = order[t];
    if (t > 0 && points.row(i) == points.row(order[t - 1]))
      kept_of[i] = kept_of[order[t - 1]];
    else
      kept_of[i] = i;
  }
  for (int i = 0; i < m.n; ++i)
    if (kept_of[i] == i) m.kept.push_back(i);
    else m.duplicates.push_back({i, kept_of[i]});
  const int distinct = int(m.kept.size());
  if (distinct < 2)
    throw GeometryError("Delaunay: needs at least 2 distinct points (and d+1 to span d dimensions), got " +
                        std::to_string(m.n) + " point(s) of which " + std::to_string(distinct) + " distinct");

  // Affine hull: SVD of the centred distinct points.
  Eigen::MatrixXd X(distinct, m.h);
  for (int t = 0; t < distinct; ++t) X.row(t) = points.row(m.kept[t]);
  m.mean = X.colwise().mean().transpose();
  X.rowwise() -= m.mean.transpose();
  Eigen::BDCSVD<Eigen::MatrixXd> svd(X, Eigen::ComputeThinV);
  const Eigen::VectorXd sigma = svd.singularValues();
  int rank = 0;
  for (int i = 0; i < sigma.size(); ++i)
    if (sigma[i] > rank_tolerance * sigma[0]) ++rank;
  m.d = rank;
  m.basis = svd.matrixV().leftCols(rank);
  Eigen::MatrixXd centred = points;
  centred.rowwise() -= m.mean.transpose();
  m.coords = centred * m.basis;
  const double radius = centred.rowwise().norm().maxCoeff();
  const double residual = (centred - m.coords * m.basis.transpose()).rowwise().norm().maxCoeff();
  m.off_tolerance = std::max(1e-9 * radius, 4.0 * residual);

  // CGAL triangulation, one insertion at a time (N is small) so points that coincide after the
  // projection onto the affine hull are caught and reported like exact duplicates.
  m.dt = std::make_unique<Dt>(m.d);
  Dt::Full_cell_handle hint;
  for (int i : std::vector<int>(m.kept)) {
    const Point p(m.coords.row(i).data(), m.coords.row(i).data() + m.d);
    const auto before = m.dt->number_of_vertices();
    const auto v = m.dt->insert(p, hint);
    if (m.dt->number_of_vertices() == before) {
      m.duplicates.push_back({i, v->data()});
      m.kept.erase(std::find(m.kept.begin(), m.kept.end(), i));
    } else {
      v->data() = i;
    }
    hint = v->full_cell();
  }
  std::sort(m.duplicates.begin(), m.duplicates.end(),
            [](const DelaunayDuplicate& a, const DelaunayDuplicate& b) { return a.index < b.index; });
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
  const Impl& m = *impl_;
  if (query.size() != m.h)
    throw InvalidArgument("Delaunay: query has " + std::to_string(query.size()) + " coordinates, expected " +
                          std::to_string(m.h));
  if (!query.allFinite()) throw InvalidArgument("Delaunay: query has a non-finite coordinate");
  const Eigen::VectorXd c = query - m.mean;
  Eigen::VectorXd x = m.basis.transpose() * c;
  return {x, (c - m.basis * x).norm()};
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
  // The nearest hull point of the query is that of its projection onto the affine hull
  // (Pythagoras), so the two distances combine.
  const double total = off_hull ? std::hypot(off, dist) : dist;
  if (!project_outside) {
    if (inside)
      throw GeometryError("query is off the " + std::to_string(m.d) +
                          "-dimensional affine hull of the creation-space points (distance " + fmt(off) +
                          "), so outside the hull of the creation space; pass project_outside=True "
                          "to use the nearest hull point");
    throw GeometryError(m.outside_message(total));
  }
  r.projection_distance = total;
  return r;
}

DelaunayLocation DelaunayD::nearest_hull_point(const Eigen::VectorXd& query) const {
  return locate(query, true);
}

DelaunayLocations DelaunayD::locate_many(const RowMatrixXd& queries, bool project_outside) const {
  const Impl& m = *impl_;
  if (queries.cols() != m.h)
    throw InvalidArgument("Delaunay: queries must be #M by " + std::to_string(m.h) + ", got " +
                          std::to_string(queries.rows()) + " by " + std::to_string(queries.cols()));
  const Eigen::Index M = queries.rows();
  DelaunayLocations out;
  out.simplex.resize(M);
  out.vertices.resize(M, m.d + 1);
  out.barycentric.resize(M, m.d + 1);
  out.projection_distance.resize(M);
  parallel_for(
      std::size_t(M),
      [&](std::size_t begin, std::size_t end) {
        for (std::size_t i = begin; i < end; ++i) {
          DelaunayLocation r;
          try {
            r = locate(queries.row(Eigen::Index(i)).transpose(), project_outside);
          } catch (const GeometryError& e) {
            throw GeometryError("query row " + std::to_string(i) + ": " + e.what());
          } catch (const InvalidArgument& e) {
            throw InvalidArgument("query row " + std::to_string(i) + ": " + e.what());
          }
          out.simplex[Eigen::Index(i)] = r.simplex;
          out.vertices.row(Eigen::Index(i)) = r.vertices.transpose();
          out.barycentric.row(Eigen::Index(i)) = r.barycentric.transpose();
          out.projection_distance[Eigen::Index(i)] = r.projection_distance;
        }
      },
      256);
  return out;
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

}  // namespace brdfmix

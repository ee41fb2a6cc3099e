#include "brdfmix/reduce/reduction_sweep.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "brdfmix/base/error.h"
#include "brdfmix/base/parallel.h"
#include "brdfmix/reduce/classical_mds.h"
#include "brdfmix/reduce/knn_graph.h"
#include "brdfmix/reduce/lle.h"
#include "brdfmix/reduce/reduction_error.h"

namespace brdfmix {

namespace {

const double kNaN = std::numeric_limits<double>::quiet_NaN();

void check_range(const char* name, int lo, int hi, int n_points) {
  if (lo < 1 || hi < lo || hi >= n_points)
    throw InvalidArgument(std::string(name) + " range [" + std::to_string(lo) + ", " + std::to_string(hi) +
                          "] is invalid: with " + std::to_string(n_points) +
                          " points it must satisfy 1 <= min <= max <= " + std::to_string(n_points - 1));
}

std::vector<int> iota_range(int lo, int hi) {
  std::vector<int> v;
  for (int x = lo; x <= hi; ++x) v.push_back(x);
  return v;
}

// Visits 0..n-1 as 0, n-1, 1, n-2, ...: parallel_for hands out contiguous chunks, and the cost of
// a cell grows with k, so interleaving cheap and dear cells balances the threads.
std::vector<int> interleaved(int n) {
  std::vector<int> v;
  for (int a = 0, b = n - 1; a <= b; ++a, --b) {
    v.push_back(a);
    if (b != a) v.push_back(b);
  }
  return v;
}

void choose_min(ReductionGrid* g) {
  g->best_error = kNaN;
  for (Eigen::Index r = 0; r < g->error.rows(); ++r)
    for (Eigen::Index c = 0; c < g->error.cols(); ++c) {
      const double e = g->error(r, c);
      if (std::isnan(e)) continue;
      // Strict < while scanning rows (h) then columns (k) keeps the first minimum: fewer
      // components first, then fewer neighbours.
      if (std::isnan(g->best_error) || e < g->best_error) {
        g->best_error = e;
        g->best_components = g->components[static_cast<std::size_t>(r)];
        g->best_neighbors = g->neighbors[static_cast<std::size_t>(c)];
      }
    }
}

// Euclidean distances of the first h columns of Y.
Eigen::MatrixXd prefix_distances(const Eigen::MatrixXd& Y, int h) {
  const Eigen::Index n = Y.rows();
  Eigen::MatrixXd D(n, n);
  for (Eigen::Index j = 0; j < n; ++j)
    for (Eigen::Index i = 0; i < n; ++i) D(i, j) = (Y.row(i).head(h) - Y.row(j).head(h)).norm();
  return D;
}

ApspMethod parse_apsp(const std::string& name, int n_points) {
  if (name == "auto") return apsp_method_for(n_points);
  if (name == "dijkstra") return ApspMethod::kDijkstra;
  if (name == "floyd_warshall") return ApspMethod::kFloydWarshall;
  throw InvalidArgument("unknown shortest-path method '" + name + "'; expected auto, dijkstra or floyd_warshall");
}

double cell_error(const Eigen::MatrixXd& G, const Eigen::MatrixXi& order, const Eigen::MatrixXd& D, int k,
                  ApspMethod apsp) {
  Eigen::MatrixXd Gt;
  if (!try_all_pairs_shortest_paths(knn_graph_from_order(order, D, k), &Gt, apsp)) return kNaN;
  return relative_inf_norm_error(G, Gt);
}

}  // namespace

ReductionSweepResult reduction_sweep(const Eigen::Ref<const RowMatrixXd>& X, const ReductionSweepOptions& opt,
                                     const ProgressCallback& progress) {
  check_data(X);
  const int n = static_cast<int>(X.rows());
  bool any_distance = false, any_lle = false;
  for (const auto& m : opt.methods) {
    if (m == "pca" || m == "mds" || m == "isomap")
      any_distance = true;
    else if (m == "lle")
      any_lle = true;
    else
      throw InvalidArgument("unknown reduction method '" + m + "'; expected pca, mds, isomap or lle");
  }
  if (any_distance) {
    check_range("components", opt.min_components, opt.max_components, n);
    check_range("neighbors", opt.min_neighbors, opt.max_neighbors, n);
  }
  if (any_lle) {
    check_range("lle components", opt.lle_min_components, opt.lle_max_components, n);
    check_range("lle neighbors", opt.lle_min_neighbors, opt.lle_max_neighbors, n);
    if (!(opt.reg > 0) || !std::isfinite(opt.reg))
      throw InvalidArgument("reg = " + std::to_string(opt.reg) + " must be a positive number");
  }
  const ApspMethod apsp = parse_apsp(opt.apsp, n);
  // Work units for progress: original APSPs + one per grid cell + LLE per k.
  const std::vector<int> hs = iota_range(opt.min_components, opt.max_components);
  const std::vector<int> ks = iota_range(opt.min_neighbors, opt.max_neighbors);
  const int H = static_cast<int>(hs.size()), K = static_cast<int>(ks.size()), hmax = opt.max_components;
  double done = 0.0, total = 1.0;
  for (const auto& m : opt.methods) total += m == "lle" ? 1.0 : static_cast<double>(H * K);
  if (any_distance) total += K;
  auto step = [&](double units, const std::string& status) {
    done += units;
    report_progress(progress, std::min(1.0, done / total), status);
  };

  report_progress(progress, 0.0, "Gram matrix");
  const Eigen::MatrixXd Kc = centered_gram(X);
  const Eigen::MatrixXd D2 = squared_distances_from_gram(Kc);
  const Eigen::MatrixXd D = D2.cwiseSqrt();
  const Eigen::MatrixXi order = neighbor_order(D, std::max(opt.max_neighbors, opt.lle_max_neighbors));
  step(1.0, "distances");

  // Original-space geodesics, once per k.
  std::vector<Eigen::MatrixXd> G(static_cast<std::size_t>(K));
  std::vector<char> connected(static_cast<std::size_t>(K), 0);
  std::vector<int> disconnected;
  if (any_distance) {
    const std::vector<int> perm = interleaved(K);
    parallel_for(
        static_cast<std::size_t>(K),
        [&](std::size_t a, std::size_t b) {
          for (std::size_t t = a; t < b; ++t) {
            const auto c = static_cast<std::size_t>(perm[t]);
            connected[c] = try_all_pairs_shortest_paths(knn_graph_from_order(order, D, ks[c]), &G[c], apsp) ? 1 : 0;
          }
        },
        1);
    for (int c = 0; c < K; ++c)
      if (!connected[static_cast<std::size_t>(c)]) disconnected.push_back(ks[static_cast<std::size_t>(c)]);
    step(K, "original-space geodesics");
  }

  ReductionSweepResult result;
  for (const auto& method : opt.methods) {
    ReductionGrid grid;
    grid.method = method;
    if (method == "lle") {
      grid.criterion = "reconstruction_error";
      grid.components = iota_range(opt.lle_min_components, opt.lle_max_components);
      grid.neighbors = iota_range(opt.lle_min_neighbors, opt.lle_max_neighbors);
      const int LH = static_cast<int>(grid.components.size()), LK = static_cast<int>(grid.neighbors.size());
      grid.error.resize(LH, LK);
      // Neighbours are nearest first, so the local Gram matrices for every k are leading blocks
      // of those for the largest k.
      const auto grams = local_grams(Kc, order, opt.lle_max_neighbors);
      parallel_for(
          static_cast<std::size_t>(LK),
          [&](std::size_t a, std::size_t b) {
            for (std::size_t c = a; c < b; ++c) {
              const Eigen::MatrixXd M = lle_matrix(grams, order, grid.neighbors[c], opt.reg);
              Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(M, Eigen::EigenvaluesOnly);
              for (int r = 0; r < LH; ++r)
                grid.error(r, static_cast<Eigen::Index>(c)) =
                    es.eigenvalues().segment(1, grid.components[static_cast<std::size_t>(r)]).sum();
            }
          },
          1);
      choose_min(&grid);
      step(1.0, "lle");
      result.grids.push_back(std::move(grid));
      continue;
    }
    grid.criterion = "distance_error";
    grid.components = hs;
    grid.neighbors = ks;
    grid.disconnected_neighbors = disconnected;
    grid.error = Eigen::MatrixXd::Constant(H, K, kNaN);
    std::vector<char> reduced_disconnected(static_cast<std::size_t>(H * K), 0);
    const std::vector<int> kperm = interleaved(K);
    if (method == "pca" || method == "mds") {
      // One decomposition; the h-dimensional embedding is its first h columns.
      const Eigen::MatrixXd B = method == "pca" ? Kc : double_center(D2);
      const Eigen::MatrixXd Y = embedding_from_eigen(symmetric_eigen_descending(B), hmax);
      for (int r = 0; r < H; ++r) {
        const Eigen::MatrixXd Dh = prefix_distances(Y, hs[static_cast<std::size_t>(r)]);
        const Eigen::MatrixXi order_h = neighbor_order(Dh, opt.max_neighbors);
        parallel_for(
            static_cast<std::size_t>(K),
            [&](std::size_t a, std::size_t b) {
              for (std::size_t t = a; t < b; ++t) {
                const auto c = static_cast<std::size_t>(kperm[t]);
                if (!connected[c]) continue;
                const double e = cell_error(G[c], order_h, Dh, ks[c], apsp);
                grid.error(r, static_cast<Eigen::Index>(c)) = e;
                if (std::isnan(e)) reduced_disconnected[static_cast<std::size_t>(r * K) + c] = 1;
              }
            },
            1);
        step(K, method + " h=" + std::to_string(hs[static_cast<std::size_t>(r)]));
      }
    } else {  // isomap: the embedding depends on k
      for (int t0 = 0; t0 < K; ++t0) {
        const auto c = static_cast<std::size_t>(t0);
        if (connected[c]) {
          const Eigen::MatrixXd Y =
              embedding_from_eigen(symmetric_eigen_descending(double_center(G[c].cwiseAbs2())), hmax);
          parallel_for(
              static_cast<std::size_t>(H),
              [&](std::size_t a, std::size_t b) {
                for (std::size_t r = a; r < b; ++r) {
                  const Eigen::MatrixXd Dh = prefix_distances(Y, hs[r]);
                  const double e = cell_error(G[c], neighbor_order(Dh, ks[c]), Dh, ks[c], apsp);
                  grid.error(static_cast<Eigen::Index>(r), t0) = e;
                  if (std::isnan(e)) reduced_disconnected[r * static_cast<std::size_t>(K) + c] = 1;
                }
              },
              1);
        }
        step(H, "isomap k=" + std::to_string(ks[c]));
      }
    }
    for (int r = 0; r < H; ++r)
      for (int c = 0; c < K; ++c)
        if (reduced_disconnected[static_cast<std::size_t>(r * K + c)])
          grid.disconnected_cells.emplace_back(hs[static_cast<std::size_t>(r)], ks[static_cast<std::size_t>(c)]);
    choose_min(&grid);
    result.grids.push_back(std::move(grid));
  }
  report_progress(progress, 1.0, "done");
  return result;
}

}  // namespace brdfmix

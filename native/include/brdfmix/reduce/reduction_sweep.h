#pragma once
// The `auto` parameter selection of docs/PIPELINE.md §3. PCA, classical MDS and Isomap: the
// distance-preservation error (reduction_error.h) over a grid of components h x neighbours k;
// LLE: its reconstruction error over h x k. The minimum of each grid is the choice; the full grids
// are returned. A k whose original-space graph is disconnected gives NaN cells and is listed.
//
// Cost: the data is read once (centred Gram matrix); PCA and MDS are one eigen-decomposition each
// (the h-dimensional embedding is the first h columns), Isomap one APSP + eigen-decomposition per
// k, the original-space APSP once per k; grid cells run in parallel (each APSP on one thread).
#include <Eigen/Dense>
#include <string>
#include <utility>
#include <vector>

#include "brdfmix/base/progress.h"
#include "brdfmix/slices/pairwise_distances.h"

namespace brdfmix {

/// Grid ranges (inclusive) and methods. Defaults are the thesis' grid.
struct ReductionSweepOptions {
  std::vector<std::string> methods{"pca", "mds", "isomap", "lle"};
  int min_components = 1, max_components = 10;
  int min_neighbors = 1, max_neighbors = 30;
  int lle_min_components = 4, lle_max_components = 10;
  int lle_min_neighbors = 4, lle_max_neighbors = 10;
  double reg = 1e-3;  ///< LLE regularisation
  /// All-pairs shortest paths of the kNN graphs: "auto" (apsp_method_for(N): Floyd-Warshall up to
  /// 700 materials, Dijkstra beyond), "dijkstra" or "floyd_warshall". Exact either way; the
  /// errors differ only in the last bits.
  std::string apsp = "auto";
};

/// One method's grid and its choice.
struct ReductionGrid {
  std::string method;           ///< "pca", "mds", "isomap" or "lle"
  std::string criterion;        ///< "distance_error" or "reconstruction_error"
  std::vector<int> components;  ///< #H values of h (grid rows)
  std::vector<int> neighbors;   ///< #K values of k (grid columns)
  Eigen::MatrixXd error;        ///< #H by #K; NaN where a kNN graph is disconnected
  int best_components = 0;      ///< argmin (ties: fewer components, then fewer neighbours)
  int best_neighbors = 0;
  double best_error = 0.0;                              ///< NaN if every cell is NaN (then best_* are 0)
  std::vector<int> disconnected_neighbors;              ///< k whose original-space graph is disconnected
  std::vector<std::pair<int, int>> disconnected_cells;  ///< (h, k) whose reduced-space graph is disconnected
};

struct ReductionSweepResult {
  std::vector<ReductionGrid> grids;  ///< in the order of options.methods
};

/// Runs the sweep. Throws InvalidArgument for bad data or ranges (max_components and the
/// neighbour ranges must be < N), Cancelled when `progress` returns false.
/// @param[in] X  #N by #D data (N >= 3, finite)
ReductionSweepResult reduction_sweep(const Eigen::Ref<const RowMatrixXd>& X, const ReductionSweepOptions& options = {},
                                     const ProgressCallback& progress = {});

}  // namespace brdfmix

#include "brdfmix/fit/nnls.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "brdfmix/base/error.h"

namespace brdfmix {
namespace {

// Unconstrained least-squares solution restricted to the passive set P (others zero).
Eigen::VectorXd solve_passive(const Eigen::MatrixXd& G, const Eigen::VectorXd& r, const std::vector<bool>& passive) {
  const int n = int(r.size());
  std::vector<int> idx;
  for (int j = 0; j < n; ++j)
    if (passive[j]) idx.push_back(j);
  Eigen::VectorXd z = Eigen::VectorXd::Zero(n);
  if (idx.empty()) return z;
  const int p = int(idx.size());
  Eigen::MatrixXd Gp(p, p);
  Eigen::VectorXd rp(p);
  for (int a = 0; a < p; ++a) {
    rp[a] = r[idx[a]];
    for (int b = 0; b < p; ++b) Gp(a, b) = G(idx[a], idx[b]);
  }
  // LDLT with pivoting copes with rank-deficient Gram matrices (a column of zeros).
  const Eigen::VectorXd zp = Gp.ldlt().solve(rp);
  for (int a = 0; a < p; ++a) z[idx[a]] = std::isfinite(zp[a]) ? zp[a] : 0.0;
  return z;
}

}  // namespace

Eigen::VectorXd nnls_normal(const Eigen::MatrixXd& G, const Eigen::VectorXd& r) {
  const int n = int(r.size());
  if (G.rows() != n || G.cols() != n)
    throw InvalidArgument("nnls: Gram matrix is " + std::to_string(G.rows()) + "x" + std::to_string(G.cols()) +
                          " but r has " + std::to_string(n) + " entries");
  if (!G.allFinite() || !r.allFinite()) throw InvalidArgument("nnls: Gram matrix or right-hand side is not finite");
  Eigen::VectorXd x = Eigen::VectorXd::Zero(n);
  if (n == 0) return x;
  std::vector<bool> passive(std::size_t(n), false);
  const double scale = std::max({r.cwiseAbs().maxCoeff(), G.diagonal().cwiseAbs().maxCoeff(), 1e-300});
  const double tol = 1e-13 * scale;
  for (int outer = 0; outer < 3 * n + 10; ++outer) {
    const Eigen::VectorXd w = r - G * x;  // negative gradient of the objective / 2
    int best = -1;
    double wmax = tol;
    for (int j = 0; j < n; ++j)
      if (!passive[j] && w[j] > wmax) {
        wmax = w[j];
        best = j;
      }
    if (best < 0) break;  // KKT: every active variable has non-positive gradient
    passive[best] = true;
    for (int inner = 0; inner < 3 * n + 10; ++inner) {
      const Eigen::VectorXd z = solve_passive(G, r, passive);
      bool feasible = true;
      for (int j = 0; j < n; ++j)
        if (passive[j] && z[j] <= 0) feasible = false;
      if (feasible) {
        x = z;
        break;
      }
      // Step from x towards z as far as feasibility allows, then drop the variables that hit zero.
      double step = 1.0;
      for (int j = 0; j < n; ++j)
        if (passive[j] && z[j] <= 0) step = std::min(step, x[j] / (x[j] - z[j]));
      x += step * (z - x);
      for (int j = 0; j < n; ++j)
        if (passive[j] && x[j] <= tol * 1e-3) {
          passive[j] = false;
          x[j] = 0;
        }
    }
  }
  return x.cwiseMax(0.0);
}

Eigen::VectorXd nnls(const Eigen::MatrixXd& A, const Eigen::VectorXd& b) {
  if (A.rows() != b.size())
    throw InvalidArgument("nnls: A has " + std::to_string(A.rows()) + " rows but b has " + std::to_string(b.size()));
  return nnls_normal(A.transpose() * A, A.transpose() * b);
}

}  // namespace brdfmix

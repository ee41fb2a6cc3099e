#include "brdfmix/fit/small_qp.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "brdfmix/base/error.h"

namespace brdfmix {

Eigen::VectorXd solve_small_qp(const Eigen::MatrixXd& H_in, const Eigen::VectorXd& r_in, const Eigen::MatrixXd& A,
                               const Eigen::VectorXd& b, std::vector<int>* active_set, int max_iterations) {
  const int n = int(r_in.size()), m = int(b.size());
  if (H_in.rows() != n || H_in.cols() != n || A.rows() != m || A.cols() != n)
    throw InvalidArgument("solve_small_qp: sizes disagree");
  if (!H_in.allFinite() || !r_in.allFinite() || !A.allFinite() || !b.allFinite())
    throw InvalidArgument("solve_small_qp: a value is not finite");
  Eigen::MatrixXd H = H_in;
  Eigen::VectorXd r = r_in;
  double mean_diag = 0;
  for (int i = 0; i < n; ++i) mean_diag += std::max(H(i, i), 0.0) / n;
  std::vector<char> held(std::size_t(n), 0);
  for (int i = 0; i < n; ++i) {
    if (H(i, i) <= 0) {  // a zero column (its row is zero as well): hold the variable at 0
      held[i] = 1;
      H.row(i).setZero();
      H.col(i).setZero();
      H(i, i) = 1;
      r[i] = 0;
    } else {
      H(i, i) += 1e-12 * mean_diag;
    }
  }
  // H^-1, block by block where H is block diagonal (the lobe fit's channels are independent blocks).
  Eigen::MatrixXd Hi = Eigen::MatrixXd::Zero(n, n);
  for (int begin = 0; begin < n;) {
    int end = begin + 1;
    for (int i = begin; i < end; ++i)
      for (int j = n - 1; j >= end; --j)
        if (H(i, j) != 0) {
          end = j + 1;
          break;
        }
    const int size = end - begin;
    Hi.block(begin, begin, size, size) =
        H.block(begin, begin, size, size).llt().solve(Eigen::MatrixXd::Identity(size, size));
    begin = end;
  }
  Eigen::VectorXd x = Hi * r;  // the unconstrained minimum
  // The constraint normals as sparse rows (a held variable's column ignored), and H^-1 A^T: every
  // product the iterations need is a gather or a sparse dot of these.
  // Compressed rows: constraint i's nonzeros are [start[i], start[i + 1]) of col / val.
  std::vector<int> start(std::size_t(m) + 1, 0), col;
  std::vector<double> val;
  for (int i = 0; i < m; ++i) {
    for (int j = 0; j < n; ++j)
      if (A(i, j) != 0 && !held[j]) {
        col.push_back(j);
        val.push_back(A(i, j));
      }
    start[i + 1] = int(col.size());
  }
  Eigen::MatrixXd HiA = Eigen::MatrixXd::Zero(n, m);
  for (int i = 0; i < m; ++i)
    for (int e = start[i]; e < start[i + 1]; ++e) HiA.col(i) += val[e] * Hi.col(col[e]);
  auto dot_row = [&](int i, const Eigen::VectorXd& v) {
    double d = 0;
    for (int e = start[i]; e < start[i + 1]; ++e) d += val[e] * v[col[e]];
    return d;
  };
  auto dot_row_col = [&](int i, int c) {
    double d = 0;
    for (int e = start[i]; e < start[i + 1]; ++e) d += val[e] * HiA(col[e], c);
    return d;
  };
  auto row_norm1 = [&](int i) {
    double d = 0;
    for (int e = start[i]; e < start[i + 1]; ++e) d += std::abs(val[e]);
    return d;
  };
  std::vector<int> active;  // constraints with multipliers u (>= 0), normals linearly independent
  std::vector<double> u;
  std::vector<char> is_active(std::size_t(m), 0);
  const double x_tolerance = 1e-12;
  auto slack = [&](int i) { return dot_row(i, x) - b[i]; };
  auto tolerance = [&](int i) {
    return x_tolerance * (1 + std::abs(b[i]) + row_norm1(i) * x.lpNorm<Eigen::Infinity>());
  };
  int iterations = 0;
  Eigen::MatrixXd S;
  Eigen::VectorXd rhs, rr, z;
  // The guessed active set: its equality-constrained minimum, kept when it is feasible and its
  // multipliers are >= 0 (then it is the optimum: the KKT conditions hold).
  if (active_set && !active_set->empty()) {
    const std::vector<int>& guess = *active_set;
    const int q = int(guess.size());
    bool usable = true;
    for (int i : guess) usable = usable && i >= 0 && i < m && start[i + 1] > start[i];
    if (usable) {
      S.resize(q, q);
      rhs.resize(q);
      for (int j = 0; j < q; ++j) {
        rhs[j] = b[guess[j]] - dot_row(guess[j], x);
        for (int l = 0; l <= j; ++l) S(j, l) = S(l, j) = dot_row_col(guess[j], guess[l]);
      }
      const Eigen::LDLT<Eigen::MatrixXd> ldlt(S);
      if (ldlt.info() == Eigen::Success && ldlt.rcond() > 1e-10) {
        const Eigen::VectorXd mult = ldlt.solve(rhs);
        Eigen::VectorXd xg = x;
        for (int j = 0; j < q; ++j) xg += mult[j] * HiA.col(guess[j]);
        bool kkt = mult.minCoeff() >= -1e-10 * std::max(1.0, mult.lpNorm<Eigen::Infinity>());
        for (int i = 0; i < m && kkt; ++i) {
          const double sl = dot_row(i, xg) - b[i];
          kkt = sl >= -x_tolerance * (1 + std::abs(b[i]) + row_norm1(i) * xg.lpNorm<Eigen::Infinity>());
        }
        if (kkt) {
          for (int i = 0; i < n; ++i)
            if (held[i]) xg[i] = 0;
          return xg;
        }
      }
    }
  }
  while (iterations < max_iterations) {
    // The most violated constraint (the lowest index on a tie).
    int p = -1;
    double worst = 0;
    for (int i = 0; i < m; ++i) {
      if (is_active[i]) continue;
      const double sl = slack(i);
      if (sl < -tolerance(i) && sl < worst) {
        worst = sl;
        p = i;
      }
    }
    if (p < 0) break;
    double up = 0;  // the multiplier of p while it enters
    const double np_hi_np = dot_row_col(p, p);
    for (;;) {
      if (++iterations > max_iterations) break;
      // Primal direction z (H^-1 n_p projected on the active normals' H-orthogonal complement) and
      // the multipliers' rate rr: (N^T H^-1 N) rr = N^T H^-1 n_p, z = H^-1 (n_p - N rr).
      const int q = int(active.size());
      z = HiA.col(p);
      if (q > 0) {
        S.resize(q, q);
        rhs.resize(q);
        for (int j = 0; j < q; ++j) {
          rhs[j] = dot_row_col(active[j], p);
          for (int l = 0; l <= j; ++l) S(j, l) = S(l, j) = dot_row_col(active[j], active[l]);
        }
        rr = S.ldlt().solve(rhs);
        for (int j = 0; j < q; ++j) z -= rr[j] * HiA.col(active[j]);
      }
      const double zn = dot_row(p, z);
      // Partial step: the first active multiplier to reach 0.
      double t1 = std::numeric_limits<double>::infinity();
      int k = -1;
      for (int j = 0; j < q; ++j)
        if (rr[j] > 0 && u[j] / rr[j] < t1) {
          t1 = u[j] / rr[j];
          k = j;
        }
      const bool dependent = !(zn > 1e-14 * np_hi_np);  // n_p lies in the active normals' span
      const double t2 = dependent ? std::numeric_limits<double>::infinity() : -slack(p) / zn;
      const double t = std::min(t1, t2);
      if (!std::isfinite(t))
        throw InvalidArgument("solve_small_qp: the constraints have no common point (constraint " + std::to_string(p) +
                              " cannot be met)");
      if (!dependent) x += t * z;
      for (int j = 0; j < q; ++j) u[j] -= t * rr[j];
      up += t;
      if (t == t2) {  // full step: p joins the active set
        active.push_back(p);
        u.push_back(up);
        is_active[p] = 1;
        break;
      }
      // Partial step: constraint k leaves, and p is tried again.
      is_active[active[k]] = 0;
      active.erase(active.begin() + k);
      u.erase(u.begin() + k);
    }
  }
  for (int i = 0; i < n; ++i)
    if (held[i]) x[i] = 0;
  if (active_set) *active_set = active;
  return x;
}

}  // namespace brdfmix

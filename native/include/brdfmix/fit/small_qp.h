#pragma once
// A dense strictly convex quadratic programme with linear inequality constraints, for the small
// coupled colour solves of the lobe fit (lobe_fit.cpp: the Blender-renderable Fresnel terms couple a
// node's three channels). Goldfarb & Idnani's dual active-set method (Math. Programming 27, 1983):
// from the unconstrained minimum it adds the most violated constraint at a time and keeps the
// multipliers non-negative, so degenerate vertices (many constraints active at 0) cannot make it
// cycle as a primal method can. Deterministic: the same input gives the same bits.
#include <Eigen/Core>
#include <vector>

namespace brdfmix {

/// argmin_x 0.5 x^T H x - r^T x subject to A x >= b (up to rounding: each constraint holds to
/// 1e-12 x (1 + |b_i| + |A_i|_1 |x|_inf)).
/// @param[in] H   #n by #n symmetric positive semi-definite; a variable whose diagonal entry is 0 (a
///                column that never helps) is held at 0; a ridge of 1e-12 x the mean diagonal makes
///                the rest strictly convex
/// @param[in] r   #n
/// @param[in] A   #m by #n constraint normals
/// @param[in] b   #m
/// @param[in,out] active_set  null, or a guess of the constraints active at the optimum (e.g. the
///                previous call's of a sequence of similar problems): when its equality-constrained
///                minimum meets the KKT conditions it is returned at once. On return, the active set.
/// @param[in] max_iterations  constraint additions and removals before giving up (the last iterate
///                is returned: then some constraint may be violated)
/// Throws InvalidArgument if the sizes disagree, a value is not finite or the constraints have no
/// common point.
Eigen::VectorXd solve_small_qp(const Eigen::MatrixXd& H, const Eigen::VectorXd& r, const Eigen::MatrixXd& A,
                               const Eigen::VectorXd& b, std::vector<int>* active_set = nullptr,
                               int max_iterations = 500);

}  // namespace brdfmix

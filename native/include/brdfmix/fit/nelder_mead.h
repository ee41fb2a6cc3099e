#pragma once
// Nelder-Mead simplex minimisation of a function of a few variables, every point clamped to a box
// [lo, hi]^n (reflection, expansion, inside/outside contraction, shrink towards the best vertex;
// the standard coefficients 1, 2, 1/2, 1/2). Deterministic (no randomness). The lobe fit
// (lobe_fit.cpp) searches its roughnesses with it, in log alpha.
#include <functional>
#include <vector>

namespace brdfmix {

struct NelderMeadOptions {
  double step = 0.1;               ///< initial simplex: x0 plus `step` along each axis (minus at hi)
  double lo = -1e300, hi = 1e300;  ///< the box every vertex is clamped to
  double x_tolerance = 1e-4;       ///< stop when the simplex spans less than this in every coordinate
  double f_tolerance = 1e-10;      ///< ... or its values agree to this, relative to the best (> 0)
  int max_evaluations = 400;       ///< stop after this many evaluations of f (checked once per step)
};

/// The best vertex found, starting from x0 (clamped into the box).
std::vector<double> nelder_mead(const std::function<double(const std::vector<double>&)>& f, std::vector<double> x0,
                                const NelderMeadOptions& options);

}  // namespace brdfmix

#include "brdfmix/fit/nelder_mead.h"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace brdfmix {

std::vector<double> nelder_mead(const std::function<double(const std::vector<double>&)>& f, std::vector<double> x0,
                                const NelderMeadOptions& options) {
  const int n = int(x0.size());
  const double lo = options.lo, hi = options.hi, step = options.step;
  auto clamp_point = [&](std::vector<double> x) {
    for (double& v : x) v = std::clamp(v, lo, hi);
    return x;
  };
  std::vector<std::vector<double>> pts(n + 1, clamp_point(x0));
  for (int i = 0; i < n; ++i) {
    pts[i + 1][i] += (pts[i + 1][i] + step <= hi) ? step : -step;
    pts[i + 1] = clamp_point(pts[i + 1]);
  }
  std::vector<double> fv(n + 1);
  int evals = 0;
  for (int i = 0; i <= n; ++i, ++evals) fv[i] = f(pts[i]);
  while (evals < options.max_evaluations) {
    std::vector<int> order(n + 1);
    std::iota(order.begin(), order.end(), 0);
    std::sort(order.begin(), order.end(), [&](int a, int b) { return fv[a] < fv[b]; });
    std::vector<std::vector<double>> sp(n + 1);
    std::vector<double> sf(n + 1);
    for (int i = 0; i <= n; ++i) {
      sp[i] = pts[order[i]];
      sf[i] = fv[order[i]];
    }
    pts = sp;
    fv = sf;
    double size = 0;
    for (int i = 1; i <= n; ++i)
      for (int d = 0; d < n; ++d) size = std::max(size, std::abs(pts[i][d] - pts[0][d]));
    if (size < options.x_tolerance) break;
    if (fv[0] > 0 && fv[n] - fv[0] <= options.f_tolerance * fv[0]) break;
    std::vector<double> centroid(n, 0.0);
    for (int i = 0; i < n; ++i)
      for (int d = 0; d < n; ++d) centroid[d] += pts[i][d] / n;
    auto along = [&](double t) {
      std::vector<double> x(n);
      for (int d = 0; d < n; ++d) x[d] = centroid[d] + t * (pts[n][d] - centroid[d]);
      return clamp_point(x);
    };
    const auto xr = along(-1.0);
    const double fr = f(xr);
    ++evals;
    if (fr < fv[0]) {
      const auto xe = along(-2.0);
      const double fe = f(xe);
      ++evals;
      if (fe < fr) {
        pts[n] = xe;
        fv[n] = fe;
      } else {
        pts[n] = xr;
        fv[n] = fr;
      }
    } else if (fr < fv[n - 1]) {
      pts[n] = xr;
      fv[n] = fr;
    } else {
      const bool outside = fr < fv[n];
      const auto xc = along(outside ? -0.5 : 0.5);
      const double fc = f(xc);
      ++evals;
      if (fc < (outside ? fr : fv[n])) {
        pts[n] = xc;
        fv[n] = fc;
      } else {  // shrink towards the best vertex
        for (int i = 1; i <= n; ++i) {
          for (int d = 0; d < n; ++d) pts[i][d] = pts[0][d] + 0.5 * (pts[i][d] - pts[0][d]);
          fv[i] = f(pts[i]);
          ++evals;
        }
      }
    }
  }
  const int best = int(std::min_element(fv.begin(), fv.end()) - fv.begin());
  return pts[best];
}

}  // namespace brdfmix

#include "brdfmix/fit/lobe_fit.h"

#include <Eigen/Core>
#include <algorithm>
#include <cstdint>
#include <cstring>
#include <cmath>
#include <functional>
#include <limits>
#include <numeric>
#include <string>

#include "brdfmix/base/error.h"
#include "brdfmix/brdf/merl_grid.h"
#include "brdfmix/fit/nnls.h"
#include "brdfmix/base/parallel.h"

namespace brdfmix {
namespace {

constexpr double kPi = merl::kPi;

void check_set(const FitSamples& s, const char* what) {
  if (!s.set) throw InvalidArgument(std::string(what) + ": FitSamples has no sample set");
  if (s.values.size() != s.set->size() * 3 || s.valid.size() != s.set->size())
    throw InvalidArgument(std::string(what) + ": FitSamples holds " + std::to_string(s.valid.size()) + " samples and " +
                          std::to_string(s.values.size()) + " values; its sample set has " +
                          std::to_string(s.set->size()) + " samples (x3 values)");
}

// Cube root for x >= 0: exponent-bit initial guess (a few percent), then two Halley steps (cubic
// convergence, relative error ~1e-13); cheaper than std::cbrt in the colour solve's inner loop.
inline double fast_cbrt(double x) {
  if (x <= 0) return 0.0;
  uint64_t bits;
  std::memcpy(&bits, &x, sizeof bits);
  bits = bits / 3 + (uint64_t(0x2A9F7893) << 32);
  double y;
  std::memcpy(&y, &bits, sizeof y);
  for (int i = 0; i < 2; ++i) {
    const double y3 = y * y * y;
    y = y * (y3 + 2 * x) / (2 * y3 + x);
  }
  return y;
}

// The objective's mapping g and its slope g' (ErrorMapping); delta only matters for Log.
inline double map_value(ErrorMapping m, double x, double delta) {
  switch (m) {
    case ErrorMapping::CubeRoot: return fast_cbrt(x);
    case ErrorMapping::Log: return std::log(std::max(x, 0.0) + delta);
    case ErrorMapping::Linear: break;
  }
  return x;
}
// 1 / g'(x) (gx = g(x)).
inline double map_inverse_slope(ErrorMapping m, double x, double gx, double delta) {
  switch (m) {
    case ErrorMapping::CubeRoot: return 3.0 * gx * gx;
    case ErrorMapping::Log: return x + delta;
    case ErrorMapping::Linear: break;
  }
  return 1.0;
}

// Everything one fit needs per sample, computed once per fit.
struct Prepared {
  ErrorMapping mapping = ErrorMapping::CubeRoot;
  const FitSampleSet* set = nullptr;
  int n_terms = 1;                          // K + 1
  std::vector<int> bin_of;                  // #N
  std::vector<double> cos_i;                // #N
  std::vector<double> y, gy;                // #N*3: f cos_i and its mapped value g(f cos_i) (0 where invalid)
  std::vector<uint8_t> valid;               // #N
  std::vector<std::pair<int, int>> groups;  // sample ranges sharing one set of colours
  std::vector<double> floor;                // #groups*3: smallest model value used in the linearisation
  std::vector<double> delta;                // #groups*3: the Log mapping's offset
};

Prepared prepare(const FitSamples& samples, int n_lobes, bool view_dependent, ErrorMapping mapping) {
  const FitSampleSet& set = *samples.set;
  Prepared p;
  p.mapping = mapping;
  p.set = &set;
  p.n_terms = n_lobes + 1;
  const std::size_t n = set.size();
  p.bin_of.resize(n);
  p.cos_i.resize(n);
  p.y.assign(n * 3, 0.0);
  p.gy.assign(n * 3, 0.0);
  p.valid = samples.valid;
  for (int b = 0; b < set.n_bins; ++b)
    for (int s = set.bin_begin[b]; s < set.bin_begin[b + 1]; ++s) p.bin_of[s] = b;
  for (std::size_t s = 0; s < n; ++s) {
    p.cos_i[s] = set.wi[3 * s + 2];
    if (!p.valid[s]) continue;
    for (int c = 0; c < 3; ++c) {
      const double v = double(samples.values[3 * s + c]);
      if (!std::isfinite(v) || v < 0)
        throw InvalidArgument("fit_lobes: sample " + std::to_string(s) + " channel " + std::to_string(c) + " is " +
                              std::to_string(v) + "; BRDF values must be finite and >= 0 (mark bad samples invalid)");
      p.y[3 * s + c] = v * p.cos_i[s];
    }
  }
  if (view_dependent) {
    for (int b = 0; b < set.n_bins; ++b) p.groups.emplace_back(set.bin_begin[b], set.bin_begin[b + 1]);
  } else {
    p.groups.emplace_back(0, int(n));
  }
  p.floor.assign(p.groups.size() * 3, 1e-12);
  p.delta.assign(p.groups.size() * 3, 1e-12);
  for (std::size_t g = 0; g < p.groups.size(); ++g) {
    double sum[3] = {0, 0, 0};
    int count = 0;
    for (int s = p.groups[g].first; s < p.groups[g].second; ++s) {
      if (!p.valid[s]) continue;
      ++count;
      for (int c = 0; c < 3; ++c) sum[c] += p.y[3 * s + c];
    }
    // The cube root's slope is infinite at 0: linearise no closer to 0 than a small fraction of
    // the group's mean value (affects the weights of the early iterations, not the fixed point).
    for (int c = 0; c < 3; ++c)
      if (count > 0) {
        p.floor[3 * g + c] = std::max(1e-4 * sum[c] / count, 1e-12);
        p.delta[3 * g + c] = std::max(1e-3 * sum[c] / count, 1e-12);
      }
    for (int s = p.groups[g].first; s < p.groups[g].second; ++s)
      if (p.valid[s])
        for (int c = 0; c < 3; ++c) p.gy[3 * s + c] = map_value(mapping, p.y[3 * s + c], p.delta[3 * g + c]);
  }
  return p;
}

// basis[s * T + t] = cos_i * (term t's BRDF without colour) at sample s. Fewer alphas than lobes
// (the greedy search placing lobe k + 1 of K): the missing lobes' columns are zero, so their colours
// come out zero and the fit is that of the lobes placed so far.
void fill_basis(const Prepared& p, const std::vector<double>& alphas, SmithG smith, std::vector<double>& basis) {
  const FitSampleSet& set = *p.set;
  const int T = p.n_terms;
  const int n_placed = std::min(int(alphas.size()), T - 1);
  basis.resize(set.size() * T);
  parallel_for(
      set.size(),
      [&](std::size_t begin, std::size_t end) {
        for (std::size_t s = begin; s < end; ++s) {
          const double ci = p.cos_i[s], co = set.wo[3 * p.bin_of[s] + 2], ch = set.cos_h[s];
          basis[s * T] = ci / kPi;
          for (int k = 0; k + 1 < T; ++k)
            basis[s * T + 1 + k] = k < n_placed ? ci * ggx_brdf(alphas[k], ci, co, ch, smith) : 0.0;
        }
      },
      4096);
}

// One pass over a group's samples for channel c at colours x (#T): returns the objective there and,
// when G / r are given, the normal equations of the mapping g linearised at x (Gauss-Newton). With
// linear_start, instead the g'(f)^2-weighted linear problem (linearised at the measurement).
double group_pass(const Prepared& p, const std::vector<double>& basis, int g, int c, const double* x,
                  Eigen::MatrixXd* G, Eigen::VectorXd* r, bool linear_start) {
  const int T = p.n_terms;
  const ErrorMapping mapping = p.mapping;
  const double eps = p.floor[3 * g + c], delta = p.delta[3 * g + c], ceps = map_value(mapping, eps, delta);
  double e = 0;
  double gl[5][5] = {}, rl[5] = {};  // fixed-size accumulators (T <= 5)
  for (int s = p.groups[g].first; s < p.groups[g].second; ++s) {
    if (!p.valid[s]) continue;
    const double* b = &basis[std::size_t(s) * T];
    const double w = p.set->weight[s], gy = p.gy[3 * s + c];
    double m0, cm, target;
    if (x) {
      double m = 0;
      for (int t = 0; t < T; ++t) m += b[t] * x[t];
      const double gm = map_value(mapping, m, delta);
      e += w * (gm - gy) * (gm - gy);
      if (!G) continue;
      m0 = m > eps ? m : eps;
      cm = m > eps ? gm : ceps;
      target = 0;  // set below
    } else {
      if (!G) continue;
      m0 = std::max(p.y[3 * s + c], eps);
      cm = std::max(gy, ceps);
      target = p.y[3 * s + c];
    }
    const double inverse_slope = map_inverse_slope(mapping, m0, cm, delta);
    const double slope = 1.0 / inverse_slope;
    if (!linear_start) target = m0 + (gy - cm) * inverse_slope;
    const double v = w * slope * slope;
    for (int i = 0; i < T; ++i) {
      const double vb = v * b[i];
      rl[i] += vb * target;
      for (int j = 0; j <= i; ++j) gl[i][j] += vb * b[j];
    }
  }
  if (G) {
    G->resize(T, T);
    r->resize(T);
    for (int i = 0; i < T; ++i) {
      (*r)[i] = rl[i];
      for (int j = 0; j <= i; ++j) (*G)(i, j) = (*G)(j, i) = gl[i][j];
    }
  }
  return e;
}

// Projected Gauss-Newton for one group and channel; returns the objective, colours in x_out (#T).
double solve_group_channel(const Prepared& p, const std::vector<double>& basis, int g, int c, int iterations,
                           double* x_out) {
  const int T = p.n_terms;
  Eigen::MatrixXd G(T, T);
  Eigen::VectorXd r(T), xn(T), xt(T);
  bool any = false;
  for (int s = p.groups[g].first; s < p.groups[g].second && !any; ++s) any = p.valid[s];
  if (!any) {
    for (int t = 0; t < T; ++t) x_out[t] = 0;
    return 0;
  }
  group_pass(p, basis, g, c, nullptr, &G, &r, true);
  Eigen::VectorXd x = nnls_normal(G, r);
  // Objective at x and the linearisation there, in one pass.
  double e = group_pass(p, basis, g, c, x.data(), &G, &r, false);
  for (int it = 0; it < iterations && e > 0; ++it) {
    xn = nnls_normal(G, r);
    Eigen::MatrixXd Gn(T, T);
    Eigen::VectorXd rn(T);
    const bool last = it + 1 == iterations;  // the last pass needs the objective only
    double en = group_pass(p, basis, g, c, xn.data(), last ? nullptr : &Gn, last ? nullptr : &rn, false);
    if (!(en < e)) {  // backtrack along the segment (convex combinations stay non-negative)
      bool improved = false;
      double step = 0.5;
      for (int ls = 0; ls < 5; ++ls, step *= 0.5) {
        xt = x + step * (xn - x);
        en = group_pass(p, basis, g, c, xt.data(), nullptr, nullptr, false);
        if (en < e) {
          improved = true;
          break;
        }
      }
      if (!improved) break;
      xn = xt;
      if (!last) en = group_pass(p, basis, g, c, xn.data(), &Gn, &rn, false);
    }
    const double gain = (e - en) / e;
    x = xn;
    e = en;
    if (last || gain < 1e-12) break;
    G = Gn;
    r = rn;
  }
  for (int t = 0; t < T; ++t) x_out[t] = x[t];
  return e;
}

// Colours of every group for the given basis: colours[(g * 3 + c) * T + t]; returns the objective.
double solve_colours(const Prepared& p, const std::vector<double>& basis, int iterations, std::vector<double>& colours) {
  const int T = p.n_terms;
  const int n_jobs = int(p.groups.size()) * 3;
  colours.assign(std::size_t(n_jobs) * T, 0.0);
  std::vector<double> e(n_jobs, 0.0);
  parallel_for(
      std::size_t(n_jobs),
      [&](std::size_t begin, std::size_t end) {
        for (std::size_t j = begin; j < end; ++j)
          e[j] = solve_group_channel(p, basis, int(j / 3), int(j % 3), iterations, &colours[j * T]);
      },
      1);
  return std::accumulate(e.begin(), e.end(), 0.0);
}

std::vector<double> sorted_clamped(std::vector<double> alphas) {
  for (double& a : alphas) a = std::clamp(a, kMinAlpha, kMaxAlpha);
  std::sort(alphas.begin(), alphas.end());
  return alphas;
}

// Nelder-Mead in log alpha (coordinates clamped to the allowed range).
std::vector<double> nelder_mead(const std::function<double(const std::vector<double>&)>& f, std::vector<double> x0,
                                double step, double tolerance, double f_tolerance, int max_evaluations) {
  const int n = int(x0.size());
  const double lo = std::log(kMinAlpha), hi = std::log(kMaxAlpha);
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
  while (evals < max_evaluations) {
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
    if (size < tolerance) break;
    if (fv[0] > 0 && fv[n] - fv[0] <= f_tolerance * fv[0]) break;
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

}  // namespace

std::shared_ptr<const FitSampleSet> make_fit_sample_set(int n_bins, int n_theta_h, int n_phi_h) {
  if (n_bins < 1 || n_theta_h < 4 || n_phi_h < 2)
    throw InvalidArgument("make_fit_sample_set: need n_bins >= 1, n_theta_h >= 4, n_phi_h >= 2; got " +
                          std::to_string(n_bins) + ", " + std::to_string(n_theta_h) + ", " + std::to_string(n_phi_h));
  auto set = std::make_shared<FitSampleSet>();
  set->n_bins = n_bins;
  set->n_theta_h = n_theta_h;
  set->n_phi_h = n_phi_h;
  set->bin_begin.push_back(0);
  for (int b = 0; b < n_bins; ++b) {
    const double co = lobe_bin_centre(b, n_bins), so = std::sqrt(std::max(0.0, 1 - co * co));
    const double wo[3] = {so, 0, co};
    set->wo.insert(set->wo.end(), wo, wo + 3);
    for (int j = 0; j < n_theta_h; ++j) {
      const double u = (j + 0.5) / n_theta_h;
      const double th = u * u * (kPi / 2), dth = kPi * u / n_theta_h;
      for (int l = 0; l < n_phi_h; ++l) {
        const double ph = (l + 0.5) / n_phi_h * kPi, dph = kPi / n_phi_h;
        const double h[3] = {std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph), std::cos(th)};
        const double d = wo[0] * h[0] + wo[1] * h[1] + wo[2] * h[2];
        if (d <= 0) continue;
        const double wi[3] = {2 * d * h[0] - wo[0], 2 * d * h[1] - wo[1], 2 * d * h[2] - wo[2]};
        if (wi[2] <= 1e-9) continue;
        set->wi.insert(set->wi.end(), wi, wi + 3);
        set->cos_h.push_back(h[2]);
        // d(omega_i) = 4 (wo.h) d(omega_h); x2 for the mirrored phi_h half.
        set->weight.push_back(2.0 * 4.0 * d * std::sin(th) * dth * dph);
      }
    }
    set->bin_begin.push_back(int(set->weight.size()));
  }
  return set;
}

FitSamples sample_for_fit(const TabularBrdf& brdf, std::shared_ptr<const FitSampleSet> set) {
  if (!set) throw InvalidArgument("sample_for_fit: no sample set");
  if (brdf.values.size() != merl::kValues || brdf.valid.size() != merl::kSamples)
    throw InvalidArgument("sample_for_fit: table has " + std::to_string(brdf.values.size()) + " values and " +
                          std::to_string(brdf.valid.size()) + " mask entries; expected " +
                          std::to_string(merl::kValues) + " and " + std::to_string(merl::kSamples));
  for (int c = 0; c < 3; ++c)
    for (std::size_t s = 0; s < merl::kSamples; ++s) {
      if (!brdf.valid[s]) continue;
      const float v = brdf.at(c, s);
      if (!std::isfinite(v) || v < 0)
        throw InvalidArgument("sample_for_fit: table value at channel " + std::to_string(c) + ", sample " +
                              std::to_string(s) + " is " + std::to_string(v) +
                              " but marked valid; BRDF values must be finite and >= 0 (mark it invalid)");
    }
  FitSamples out;
  out.set = set;
  const std::size_t n = set->size();
  out.values.assign(n * 3, 0.0f);
  out.valid.assign(n, 0);
  parallel_for(n, [&](std::size_t begin, std::size_t end) {
    for (std::size_t s = begin; s < end; ++s) {
      int b = 0;
      while (set->bin_begin[b + 1] <= int(s)) ++b;
      float rgb[3];
      if (brdf.lookup(&set->wi[3 * s], &set->wo[3 * b], TabularBrdf::Lookup::Trilinear, rgb)) {
        out.valid[s] = 1;
        for (int c = 0; c < 3; ++c) out.values[3 * s + c] = rgb[c];
      }
    }
  });
  return out;
}

FitSamples sample_for_fit(const BrdfEvaluator& brdf, std::shared_ptr<const FitSampleSet> set) {
  if (!set) throw InvalidArgument("sample_for_fit: no sample set");
  FitSamples out;
  out.set = set;
  const std::size_t n = set->size();
  out.values.assign(n * 3, 0.0f);
  out.valid.assign(n, 0);
  for (int b = 0; b < set->n_bins; ++b)
    for (int s = set->bin_begin[b]; s < set->bin_begin[b + 1]; ++s) {
      double rgb[3];
      if (!brdf.eval(&set->wi[3 * s], &set->wo[3 * b], rgb)) continue;
      out.valid[s] = 1;
      for (int c = 0; c < 3; ++c) out.values[3 * s + c] = float(rgb[c]);
    }
  return out;
}

FitSamples combine_fit_samples(const std::vector<const FitSamples*>& members, const std::vector<double>& weights) {
  if (members.empty()) throw InvalidArgument("combine_fit_samples: no members given");
  if (members.size() != weights.size())
    throw InvalidArgument("combine_fit_samples: " + std::to_string(members.size()) + " members but " +
                          std::to_string(weights.size()) + " weights");
  double total = 0;
  for (std::size_t i = 0; i < members.size(); ++i) {
    if (!members[i]) throw InvalidArgument("combine_fit_samples: member " + std::to_string(i) + " is null");
    check_set(*members[i], "combine_fit_samples");
    const FitSampleSet &a = *members[i]->set, &b = *members[0]->set;
    if (a.n_bins != b.n_bins || a.n_theta_h != b.n_theta_h || a.n_phi_h != b.n_phi_h || a.size() != b.size())
      throw InvalidArgument("combine_fit_samples: member " + std::to_string(i) + " uses a different sample set");
    if (!std::isfinite(weights[i]) || weights[i] < 0)
      throw InvalidArgument("combine_fit_samples: weight " + std::to_string(i) + " = " + std::to_string(weights[i]) +
                            " must be finite and >= 0");
    total += weights[i];
  }
  if (total <= 0) throw InvalidArgument("combine_fit_samples: all weights are zero");
  FitSamples out;
  out.set = members[0]->set;
  const std::size_t n = out.set->size();
  std::vector<double> acc(n * 3, 0.0);
  out.valid.assign(n, 1);
  for (std::size_t i = 0; i < members.size(); ++i) {
    if (weights[i] == 0) continue;
    const FitSamples& m = *members[i];
    for (std::size_t s = 0; s < n; ++s) {
      out.valid[s] &= m.valid[s];
      for (int c = 0; c < 3; ++c) acc[3 * s + c] += weights[i] * double(m.values[3 * s + c]);
    }
  }
  out.values.resize(n * 3);
  for (std::size_t s = 0; s < n; ++s)
    for (int c = 0; c < 3; ++c) out.values[3 * s + c] = out.valid[s] ? float(acc[3 * s + c]) : 0.0f;
  return out;
}

std::vector<double> lobe_albedo(const LobeModel& model, const FitSampleSet& set) {
  if (model.n_bins != set.n_bins)
    throw InvalidArgument("lobe_albedo: model has " + std::to_string(model.n_bins) + " bins, sample set " +
                          std::to_string(set.n_bins));
  std::vector<double> a(std::size_t(set.n_bins) * 3, 0.0);
  for (int b = 0; b < set.n_bins; ++b)
    for (int s = set.bin_begin[b]; s < set.bin_begin[b + 1]; ++s) {
      double rgb[3];
      model.eval(&set.wi[3 * s], &set.wo[3 * b], rgb);
      for (int c = 0; c < 3; ++c) a[3 * b + c] += set.weight[s] * set.wi[3 * s + 2] * rgb[c];
    }
  return a;
}

double lobe_objective(const LobeModel& model, const FitSamples& samples, std::vector<double>* per_bin_error,
                      double* relative_error) {
  check_set(samples, "lobe_objective");
  const FitSampleSet& set = *samples.set;
  if (model.n_bins != set.n_bins)
    throw InvalidArgument("lobe_objective: model has " + std::to_string(model.n_bins) + " bins, samples " +
                          std::to_string(set.n_bins));
  double total = 0, total_ref = 0;
  if (per_bin_error) per_bin_error->assign(std::size_t(set.n_bins), std::numeric_limits<double>::quiet_NaN());
  for (int b = 0; b < set.n_bins; ++b) {
    double e = 0, ref = 0;
    bool any = false;
    for (int s = set.bin_begin[b]; s < set.bin_begin[b + 1]; ++s) {
      if (!samples.valid[s]) continue;
      any = true;
      const double ci = set.wi[3 * s + 2];
      double rgb[3];
      model.eval(&set.wi[3 * s], &set.wo[3 * b], rgb);
      for (int c = 0; c < 3; ++c) {
        const double gm = std::cbrt(std::max(rgb[c] * ci, 0.0));
        const double gy = std::cbrt(std::max(double(samples.values[3 * s + c]) * ci, 0.0));
        e += set.weight[s] * (gm - gy) * (gm - gy);
        ref += set.weight[s] * gy * gy;
      }
    }
    total += e;
    total_ref += ref;
    if (per_bin_error && any) (*per_bin_error)[b] = ref > 0 ? std::sqrt(e / ref) : (e > 0 ? 1.0 : 0.0);
  }
  if (relative_error) *relative_error = total_ref > 0 ? std::sqrt(total / total_ref) : 0.0;
  return total;
}

FitResult fit_lobes(const FitSamples& samples, const FitOptions& options, const ProgressCallback& progress) {
  check_set(samples, "fit_lobes");
  const int K = options.n_lobes;
  if (K < 0 || K > 4) throw InvalidArgument("fit_lobes: n_lobes must be in 0..4, got " + std::to_string(K));
  if (!options.initial_alphas.empty() && int(options.initial_alphas.size()) != K)
    throw InvalidArgument("fit_lobes: initial_alphas has " + std::to_string(options.initial_alphas.size()) +
                          " values for " + std::to_string(K) + " lobes");
  for (double a : options.initial_alphas)
    if (!std::isfinite(a) || a <= 0) throw InvalidArgument("fit_lobes: initial alpha " + std::to_string(a) + " must be > 0");
  if (options.n_alpha_grid < 2) throw InvalidArgument("fit_lobes: n_alpha_grid must be >= 2");
  const FitSampleSet& set = *samples.set;
  const Prepared p = prepare(samples, K, options.view_dependent, options.mapping);

  std::size_t n_valid = 0;
  double energy = 0;
  for (std::size_t s = 0; s < set.size(); ++s)
    if (p.valid[s]) {
      ++n_valid;
      energy += p.y[3 * s] + p.y[3 * s + 1] + p.y[3 * s + 2];
    }
  if (n_valid == 0)
    throw InvalidArgument("fit_lobes: none of the " + std::to_string(set.size()) +
                          " fit samples is valid; the table's valid mask excludes every direction used by the fit");
  if (!(energy > 0))
    throw InvalidArgument("fit_lobes: the BRDF is zero on all " + std::to_string(n_valid) +
                          " valid fit samples; a black material has no lobes to fit");

  FitResult result;
  std::vector<double> basis, colours;
  int evaluations = 0;
  auto objective = [&](const std::vector<double>& log_alphas) {
    std::vector<double> alphas(log_alphas.size());
    for (std::size_t k = 0; k < alphas.size(); ++k) alphas[k] = std::exp(log_alphas[k]);
    fill_basis(p, sorted_clamped(alphas), options.smith, basis);
    ++evaluations;
    return solve_colours(p, basis, options.gauss_newton_iterations, colours);
  };

  std::vector<double> log_alphas;
  if (K > 0) {
    if (!options.initial_alphas.empty()) {
      for (double a : sorted_clamped(options.initial_alphas)) log_alphas.push_back(std::log(a));
      report_progress(progress, 0.1, "refining lobe roughness from the previous fit");
      // max_evaluations == 0: keep the given alphas and only re-solve the colours (fastest preview).
      if (options.max_evaluations > 0)
        log_alphas = nelder_mead(objective, log_alphas, 0.05, options.alpha_tolerance, options.objective_tolerance,
                                 options.max_evaluations);
    } else {
      // Greedy: add one lobe at a time, its alpha the best of a log-spaced grid.
      const double lo = std::log(kMinAlpha), hi = std::log(kMaxAlpha);
      double first_lobe = lo;
      for (int k = 0; k < K; ++k) {
        double best = std::numeric_limits<double>::infinity(), best_a = lo;
        for (int i = 0; i < options.n_alpha_grid; ++i) {
          const double la = lo + (hi - lo) * i / (options.n_alpha_grid - 1);
          auto trial = log_alphas;
          trial.push_back(la);
          const double e = objective(trial);
          if (e < best) {
            best = e;
            best_a = la;
          }
        }
        log_alphas.push_back(best_a);
        if (k == 0) first_lobe = best_a;
        report_progress(progress, 0.1 + 0.4 * (k + 1) / K, "lobe " + std::to_string(k + 1) + " placed");
      }
      // One coordinate sweep: re-place each lobe on the grid with the others fixed (the greedy
      // order can trap the first lobe in a poor basin once the second exists).
      const double spacing = (hi - lo) / (options.n_alpha_grid - 1);
      if (K > 1) {
        double current = objective(log_alphas);
        for (int k = 0; k < K; ++k) {
          for (int i = 0; i < options.n_alpha_grid; ++i) {
            auto trial = log_alphas;
            trial[k] = lo + spacing * i;
            if (trial[k] == log_alphas[k]) continue;
            const double e = objective(trial);
            if (e < current) {
              current = e;
              log_alphas = trial;
            }
          }
        }
        report_progress(progress, 0.6, "lobes re-placed");
      }
      // Two starts for the refinement: the greedy placement, and the single-lobe optimum split into K
      // lobes a factor 2 apart (close lobes that together shape one highlight are a basin the
      // greedy grid cannot reach). Keep the better.
      std::vector<std::vector<double>> starts{log_alphas};
      if (K > 1) {
        std::vector<double> split;
        for (int k = 0; k < K; ++k) split.push_back(first_lobe + std::log(2.0) * (k - 0.5 * (K - 1)));
        starts.push_back(split);
      }
      double best_e = std::numeric_limits<double>::infinity();
      for (const auto& start : starts) {
        auto la = nelder_mead(objective, start, 0.5 * spacing, options.alpha_tolerance, options.objective_tolerance, options.max_evaluations);
        const double e = objective(la);
        if (e < best_e) {
          best_e = e;
          log_alphas = la;
        }
      }
    }
  }
  report_progress(progress, 0.9, "solving colours");

  // Final colours at the chosen (sorted) alphas, with more Gauss-Newton iterations.
  std::vector<double> alphas;
  for (double la : log_alphas) alphas.push_back(std::exp(la));
  alphas = sorted_clamped(alphas);
  fill_basis(p, alphas, options.smith, basis);
  solve_colours(p, basis, options.final_gauss_newton_iterations, colours);
  result.evaluations = evaluations;

  LobeModel model(K, set.n_bins, options.smith);
  model.alphas = alphas;
  const int T = K + 1;
  std::vector<int> bin_has(std::size_t(set.n_bins), 0);
  for (int b = 0; b < set.n_bins; ++b)
    for (int s = set.bin_begin[b]; s < set.bin_begin[b + 1]; ++s) bin_has[b] |= p.valid[s];
  for (int b = 0; b < set.n_bins; ++b) {
    const int g = options.view_dependent ? b : 0;
    for (int t = 0; t < T; ++t)
      for (int c = 0; c < 3; ++c) model.term(t, b)[c] = colours[(std::size_t(g) * 3 + c) * T + t];
  }
  // Nodes without a valid sample: copy the nearest node that has one.
  for (int b = 0; b < set.n_bins; ++b) {
    if (bin_has[b]) continue;
    result.filled_bins.push_back(b);
    if (!options.view_dependent) continue;
    int src = -1;
    for (int d = 1; d < set.n_bins && src < 0; ++d) {
      if (b - d >= 0 && bin_has[b - d]) src = b - d;
      else if (b + d < set.n_bins && bin_has[b + d]) src = b + d;
    }
    for (int t = 0; t < T; ++t)
      for (int c = 0; c < 3; ++c) model.term(t, b)[c] = model.term(t, src)[c];
  }

  // Energy: the model's directional albedo may not exceed 1 (or the measurement, where that does).
  result.measured_albedo.assign(std::size_t(set.n_bins) * 3, 0.0);
  for (int b = 0; b < set.n_bins; ++b)
    for (int s = set.bin_begin[b]; s < set.bin_begin[b + 1]; ++s)
      if (p.valid[s])
        for (int c = 0; c < 3; ++c) result.measured_albedo[3 * b + c] += set.weight[s] * p.y[3 * s + c];
  result.albedo_factors.assign(std::size_t(set.n_bins) * 3, 1.0);
  if (options.match_albedo) {
    // Model albedo over the same valid samples as the measured one, so a partly masked node is
    // compared like with like.
    std::vector<double> valid_albedo(std::size_t(set.n_bins) * 3, 0.0);
    for (int b = 0; b < set.n_bins; ++b)
      for (int s = set.bin_begin[b]; s < set.bin_begin[b + 1]; ++s) {
        if (!p.valid[s]) continue;
        double rgb[3];
        model.eval(&set.wi[3 * s], &set.wo[3 * b], rgb);
        for (int c = 0; c < 3; ++c) valid_albedo[3 * b + c] += set.weight[s] * p.cos_i[s] * rgb[c];
      }
    // The constant-colour fit keeps one colour per term: one factor per channel from the albedo
    // summed over all nodes.
    std::vector<double> have(valid_albedo), want(result.measured_albedo);
    if (!options.view_dependent)
      for (int b = 1; b < set.n_bins; ++b)
        for (int c = 0; c < 3; ++c) {
          have[c] += have[3 * b + c];
          want[c] += want[3 * b + c];
        }
    for (int b = 0; b < set.n_bins; ++b) {
      if (!bin_has[b]) continue;
      const int src = options.view_dependent ? b : 0;
      for (int c = 0; c < 3; ++c) {
        if (!(have[3 * src + c] > 0) || !(want[3 * src + c] > 0)) continue;
        const double f = want[3 * src + c] / have[3 * src + c];
        result.albedo_factors[3 * b + c] = f;
        for (int t = 0; t < T; ++t) model.term(t, b)[c] *= f;
      }
    }
    // Nodes without valid samples copy their (now rescaled) nearest neighbour again.
    for (int b : result.filled_bins) {
      if (!options.view_dependent) break;
      int src = -1;
      for (int d = 1; d < set.n_bins && src < 0; ++d) {
        if (b - d >= 0 && bin_has[b - d]) src = b - d;
        else if (b + d < set.n_bins && bin_has[b + d]) src = b + d;
      }
      for (int t = 0; t < T; ++t)
        for (int c = 0; c < 3; ++c) model.term(t, b)[c] = model.term(t, src)[c];
    }
  }
  std::vector<double> albedo = lobe_albedo(model, set);
  for (int b = 0; b < set.n_bins; ++b) {
    double factor = 1.0;
    bool above = false;
    for (int c = 0; c < 3; ++c) {
      const double meas = result.measured_albedo[3 * b + c];
      if (meas > 1) above = true;
      const double limit = std::max(1.0, meas);
      if (albedo[3 * b + c] > limit) {
        const double f = limit / albedo[3 * b + c];
        factor = std::min(factor, f);
        for (int t = 0; t < T; ++t) model.term(t, b)[c] *= f;
      }
    }
    if (above) result.measured_albedo_above_one.push_back(b);
    if (factor < 1.0) {
      result.capped_bins.push_back(b);
      result.cap_factors.push_back(factor);
    }
  }
  result.model_albedo = lobe_albedo(model, set);
  result.model = std::move(model);
  result.objective = lobe_objective(result.model, samples, &result.per_bin_error, &result.relative_error);
  report_progress(progress, 1.0, "fit done");
  return result;
}

FitResult fit_lobes(const TabularBrdf& brdf, const FitOptions& options, int n_bins, const ProgressCallback& progress) {
  return fit_lobes(sample_for_fit(brdf, make_fit_sample_set(n_bins)), options, progress);
}

}  // namespace brdfmix

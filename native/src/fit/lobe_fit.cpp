// The lobe fit (lobe_fit.h): the colour solve (projected Gauss-Newton per node and channel, or per
// node with the channels together for the renderable Fresnel terms), the alpha search and the stages
// of fit_lobes after it. Over 600 lines because the colour solve's inner
// loops and the stages share one prepared sample set (Prepared) that no other file needs.
#include "brdfmix/fit/lobe_fit.h"

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <functional>
#include <limits>
#include <numeric>
#include <string>
#include <type_traits>
#include <utility>

#include "brdfmix/base/error.h"
#include "brdfmix/base/parallel.h"
#include "brdfmix/brdf/merl_grid.h"
#include "brdfmix/fit/nelder_mead.h"
#include "brdfmix/fit/nnls.h"
#include "brdfmix/fit/small_qp.h"

namespace brdfmix {
namespace {

constexpr double kPi = merl::kPi;

// Cube root for x >= 0: exponent-bit initial guess (a few percent), then two Halley steps (cubic
// convergence, relative error ~1e-13); cheaper than std::cbrt in the colour solve's inner loop. The
// two parts are separate so cube_root_pass_3 can run the steps on several lanes at once.
inline double cbrt_initial_guess(double x) {
  uint64_t bits;
  std::memcpy(&bits, &x, sizeof bits);
  bits = bits / 3 + (uint64_t(0x2A9F7893) << 32);
  double y;
  std::memcpy(&y, &bits, sizeof y);
  return y;
}
inline double cbrt_halley_step(double y, double x) {
  const double y3 = y * y * y;
  return y * (y3 + 2 * x) / (2 * y3 + x);
}
inline double fast_cbrt(double x) {
  if (x <= 0) return 0.0;
  double y = cbrt_initial_guess(x);
  for (int i = 0; i < 2; ++i) y = cbrt_halley_step(y, x);
  return y;
}

// The objective's mapping g and its slope g' (ErrorMapping); delta only matters for Log.
inline double map_value(ErrorMapping m, double x, double delta) {
  switch (m) {
    case ErrorMapping::CubeRoot:
      return fast_cbrt(x);
    case ErrorMapping::Log:
      return std::log(std::max(x, 0.0) + delta);
    case ErrorMapping::Linear:
      break;
  }
  return x;
}
// 1 / g'(x) (gx = g(x)).
inline double map_inverse_slope(ErrorMapping m, double x, double gx, double delta) {
  switch (m) {
    case ErrorMapping::CubeRoot:
      return 3.0 * gx * gx;
    case ErrorMapping::Log:
      return x + delta;
    case ErrorMapping::Linear:
      break;
  }
  return 1.0;
}

// Everything one fit needs per sample, computed once per fit.
struct Prepared {
  ErrorMapping mapping = ErrorMapping::CubeRoot;
  const FitSampleSet* set = nullptr;
  int n_terms = 1;  // K + 1, + sheen, retro and K Fresnel terms when fitted
  bool sheen = false, retro = false;
  double fresnel_ior = 0;
  double fresnel_max = 0;        // > 0: upper bound on the Fresnel terms' colours (the last K columns)
  bool renderable = false;       // FitOptions::fresnel_renderable with Fresnel terms: a joint solve per group
  Eigen::MatrixXd renderable_A;  // its constraints on a group's colours x[c * T + t]: A x >= b
  Eigen::VectorXd renderable_b;
  double split_ratio = 0;                // FitOptions::fresnel_exportable: r = F0 / (1 - F0) of c_k >= r c_fk, else 0
  int n_lobes = 0;                       // K
  std::vector<int> bin_of;               // #N
  std::vector<double> cos_i;             // #N
  std::vector<double> y, gy;             // #N*3: f cos_i and its mapped value g(f cos_i) (0 where invalid)
  std::vector<uint8_t> valid;            // #N
  std::vector<double> objective_weight;  // #N: the objective's w_s (x FitOptions::theta_d_weight_power's m_s)
  std::vector<std::pair<int, int>> groups;  // sample ranges sharing one set of colours
  std::vector<double> floor;                // #groups*3: smallest model value used in the linearisation
  std::vector<double> delta;                // #groups*3: the Log mapping's offset
};

// What one Principled closure per lobe can render (FitOptions::fresnel_renderable), on a group's colours
// x[c * T + t] (T terms, the last K the Fresnel ones): every colour >= 0, each Fresnel colour <= 1 and
// c_k,c + c_fk,c >= c_fk,c' for every pair of channels (c_k,c >= max c_fk - c_fk,c: the plain lobe carries
// the F0 part w - c_f of the closure, w = max c_f its mix factor); with split_ratio r > 0 also
// c_k,c >= r c_fk,c (FitOptions::fresnel_exportable). The feasible set is convex.
void renderable_constraints(int T, int K, double split_ratio, Eigen::MatrixXd& A, Eigen::VectorXd& b) {
  const int F = T - K, n = 3 * T;
  A = Eigen::MatrixXd::Zero(3 * T + 3 * K + 6 * K + (split_ratio > 0 ? 3 * K : 0), n);
  b = Eigen::VectorXd::Zero(A.rows());
  int row = 0;
  for (int i = 0; i < n; ++i) A(row++, i) = 1;
  for (int k = 0; k < K; ++k)
    for (int c = 0; c < 3; ++c) {
      A(row, c * T + F + k) = -1;
      b[row++] = -1;
      for (int c2 = 0; c2 < 3; ++c2) {
        if (c2 == c) continue;
        A(row, c * T + 1 + k) = 1;
        A(row, c * T + F + k) = 1;
        A(row++, c2 * T + F + k) = -1;
      }
      if (split_ratio > 0) {
        A(row, c * T + 1 + k) = 1;
        A(row++, c * T + F + k) = -split_ratio;
      }
    }
}

// x (a group's colours, x[c * T + t]) satisfies renderable_constraints exactly.
bool is_renderable(const Eigen::VectorXd& x, int T, int K, double split_ratio) {
  const int F = T - K;
  for (int i = 0; i < x.size(); ++i)
    if (!(x[i] >= 0)) return false;
  for (int k = 0; k < K; ++k) {
    const double w = std::max({x[F + k], x[T + F + k], x[2 * T + F + k]});
    if (w > 1) return false;
    for (int c = 0; c < 3; ++c)
      if (x[c * T + 1 + k] + x[c * T + F + k] < w || x[c * T + 1 + k] < split_ratio * x[c * T + F + k]) return false;
  }
  return true;
}

Prepared prepare(const FitSamples& samples, int n_lobes, const FitOptions& options) {
  const FitSampleSet& set = *samples.set;
  const bool view_dependent = options.view_dependent;
  const ErrorMapping mapping = options.mapping;
  Prepared p;
  p.mapping = mapping;
  p.set = &set;
  p.sheen = options.sheen;
  p.retro = options.retro;
  p.fresnel_ior = options.fresnel_ior;
  p.fresnel_max = options.fresnel_ior > 0 ? options.fresnel_max : 0.0;
  p.n_terms = n_lobes + 1 + (p.sheen ? 1 : 0) + (p.retro ? 1 : 0) + (p.fresnel_ior > 0 ? n_lobes : 0);
  p.n_lobes = n_lobes;
  p.renderable = options.fresnel_renderable && p.fresnel_ior > 0 && n_lobes > 0;
  if (p.renderable && options.fresnel_exportable) {
    const double f0 = cycles_fresnel_dielectric(1.0, p.fresnel_ior);
    p.split_ratio = f0 / (1.0 - f0);
  }
  if (p.renderable) renderable_constraints(p.n_terms, n_lobes, p.split_ratio, p.renderable_A, p.renderable_b);
  const std::size_t n = set.size();
  p.bin_of.resize(n);
  p.cos_i.resize(n);
  p.y.assign(n * 3, 0.0);
  p.gy.assign(n * 3, 0.0);
  p.valid = samples.valid;
  for (int b = 0; b < set.n_bins; ++b)
    for (int s = set.bin_begin[b]; s < set.bin_begin[b + 1]; ++s) p.bin_of[s] = b;
  p.objective_weight = set.weight;
  if (options.theta_d_weight_power > 0)
    for (std::size_t s = 0; s < n; ++s) {
      const double* wi = &set.wi[3 * s];
      const double* wo = &set.wo[3 * p.bin_of[s]];
      const double h[3] = {wi[0] + wo[0], wi[1] + wo[1], wi[2] + wo[2]};
      const double len = std::sqrt(h[0] * h[0] + h[1] * h[1] + h[2] * h[2]);
      const double cos_d = std::clamp((wi[0] * h[0] + wi[1] * h[1] + wi[2] * h[2]) / len, 0.0, 1.0);
      const double sin_2d = 2 * cos_d * std::sqrt(1 - cos_d * cos_d);
      p.objective_weight[s] *=
          std::pow(std::clamp(sin_2d, options.theta_d_weight_floor, 1.0), -options.theta_d_weight_power);
    }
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
// come out zero and the fit is that of the lobes placed so far. The sheen column (last, when the fit
// has one) is zero while sheen_sigma is 0 (the alpha search). The retro and Fresnel columns take
// part in the alpha search (the Fresnel ones of placed lobes only).
void fill_basis(const Prepared& p, const std::vector<double>& alphas, double sheen_sigma, SmithG smith,
                std::vector<double>& basis) {
  const FitSampleSet& set = *p.set;
  const int T = p.n_terms, K = p.n_lobes;
  const int n_placed = std::min(int(alphas.size()), K);
  basis.resize(set.size() * T);
  parallel_for(
      set.size(),
      [&](std::size_t begin, std::size_t end) {
        for (std::size_t s = begin; s < end; ++s) {
          const double ci = p.cos_i[s], co = set.wo[3 * p.bin_of[s] + 2], ch = set.cos_h[s];
          basis[s * T] = ci / kPi;
          for (int k = 0; k < K; ++k)
            basis[s * T + 1 + k] = k < n_placed ? ci * ggx_brdf(alphas[k], ci, co, ch, smith) : 0.0;
          int t = K + 1;
          const double* wi = &set.wi[3 * s];
          const double* wo = &set.wo[3 * p.bin_of[s]];
          if (p.sheen) basis[s * T + t++] = sheen_sigma > 0 ? ci * velvet_brdf(sheen_sigma, wi, wo) : 0.0;
          if (p.retro) basis[s * T + t++] = ci * oren_nayar_brdf(1.0, wi, wo);
          if (p.fresnel_ior > 0) {
            double h[3] = {wi[0] + wo[0], wi[1] + wo[1], wi[2] + wo[2]};
            const double len = std::sqrt(h[0] * h[0] + h[1] * h[1] + h[2] * h[2]);
            const double cos_d = len > 0 ? (wi[0] * h[0] + wi[1] * h[1] + wi[2] * h[2]) / len : 1.0;
            const double sw = fresnel_weight(cos_d, p.fresnel_ior);
            for (int k = 0; k < K; ++k) basis[s * T + t++] = basis[s * T + 1 + k] * sw;
          }
        }
      },
      4096);
}

// T as a compile-time constant for the term counts fits use (K <= 4 lobes: the plain model and with
// Fresnel terms, with or without sheen / retro; 0 = read p.n_terms at run time otherwise): calls
// f(std::integral_constant<int, T>()).
template <typename F>
decltype(auto) with_term_count(int n_terms, F&& f) {
  switch (n_terms) {
    case 2:
      return f(std::integral_constant<int, 2>());
    case 3:
      return f(std::integral_constant<int, 3>());
    case 4:
      return f(std::integral_constant<int, 4>());
    case 5:
      return f(std::integral_constant<int, 5>());
    case 6:
      return f(std::integral_constant<int, 6>());
    case 7:
      return f(std::integral_constant<int, 7>());
    case 8:
      return f(std::integral_constant<int, 8>());
    case 9:
      return f(std::integral_constant<int, 9>());
    default:
      return f(std::integral_constant<int, 0>());
  }
}

// objective_pass_n's sweep for the three channels together at colours x with the cube root (the
// renderable Fresnel solve's every step): the channels as 4 lanes (the last one idle), so the model
// values, the Halley steps of fast_cbrt and the linearisation are vector operations. Lane by lane the
// same operations as fast_cbrt and the scalar sweep: the same bits.
inline void cube_root_pass_3(const Prepared& p, const std::vector<double>& basis, int T, int g, const double* eps,
                             const double* ceps, const double* x, double* ec, std::vector<double>* lin) {
  constexpr int kLanes = 4;
  const int begin = p.groups[g].first, end = p.groups[g].second;
  double xt[kMaxLobeTerms][kLanes] = {}, acc[kLanes] = {}, eps_l[kLanes] = {1, 1, 1, 1}, ceps_l[kLanes] = {1, 1, 1, 1};
  for (int k = 0; k < 3; ++k) {
    for (int t = 0; t < T; ++t) xt[t][k] = x[k * T + t];
    eps_l[k] = eps[k];
    ceps_l[k] = ceps[k];
  }
  for (int s = begin; s < end; ++s) {
    if (!p.valid[s]) continue;
    const double* b = &basis[std::size_t(s) * T];
    const double w = p.objective_weight[s];
    const double gy[kLanes] = {p.gy[3 * s], p.gy[3 * s + 1], p.gy[3 * s + 2], 0.0};
    double m[kLanes] = {}, y[kLanes], xm[kLanes], gm[kLanes];
    for (int t = 0; t < T; ++t)
      for (int k = 0; k < kLanes; ++k) m[k] += b[t] * xt[t][k];
    for (int k = 0; k < kLanes; ++k) {  // fast_cbrt, lane by lane
      xm[k] = m[k] <= 0 ? 1.0 : m[k];
      y[k] = cbrt_initial_guess(xm[k]);
    }
    for (int i = 0; i < 2; ++i)
      for (int k = 0; k < kLanes; ++k) y[k] = cbrt_halley_step(y[k], xm[k]);
    for (int k = 0; k < kLanes; ++k) {
      gm[k] = m[k] <= 0 ? 0.0 : y[k];
      acc[k] += w * (gm[k] - gy[k]) * (gm[k] - gy[k]);
    }
    if (!lin) continue;
    double weight[kLanes], target[kLanes];
    for (int k = 0; k < kLanes; ++k) {
      const double m0 = m[k] > eps_l[k] ? m[k] : eps_l[k];
      const double cm = m[k] > eps_l[k] ? gm[k] : ceps_l[k];
      const double inverse_slope = 3.0 * cm * cm;  // map_inverse_slope's cube root
      const double slope = 1.0 / inverse_slope;
      target[k] = m0 + (gy[k] - cm) * inverse_slope;
      weight[k] = w * slope * slope;
    }
    double* out = &(*lin)[std::size_t(s - begin) * 3 * 2];
    for (int k = 0; k < 3; ++k) {
      out[2 * k] = weight[k];
      out[2 * k + 1] = target[k];
    }
  }
  for (int k = 0; k < 3; ++k) ec[k] = acc[k];
}

// One sweep over a group's samples for channels c0 .. c0 + NC - 1 at colours x (#NC*T, channel c's at
// x + (c - c0) * T): each channel's objective there in e[] and, when lin is given, each valid sample's
// Gauss-Newton weight and target of the mapping g linearised at x (normal_equations_n sums them).
// With linear_start (x null), instead the g'(f)^2-weighted linear problem (linearised at the
// measurement). TT > 0 is T known at compile time (unrolled loops), 0 reads p.n_terms; NC = 3
// shares each sample's loads between the channels the renderable solve couples. Every channel's
// sums run over the samples in order whatever TT and NC: the bits of one channel at a time.
template <int TT, int NC>
void objective_pass_n(const Prepared& p, const std::vector<double>& basis, int g, int c0, const double* x, double* e,
                      std::vector<double>* lin, bool linear_start) {
  const int T = TT > 0 ? TT : p.n_terms;
  const ErrorMapping mapping = p.mapping;
  const int begin = p.groups[g].first, end = p.groups[g].second;
  double eps[NC], delta[NC], ceps[NC], ec[NC];
  for (int k = 0; k < NC; ++k) {
    eps[k] = p.floor[3 * g + c0 + k];
    delta[k] = p.delta[3 * g + c0 + k];
    ceps[k] = map_value(mapping, eps[k], delta[k]);
    ec[k] = 0;
  }
  if (lin) lin->resize(std::size_t(end - begin) * NC * 2);
  if constexpr (NC == 3) {
    if (x && mapping == ErrorMapping::CubeRoot) {
      cube_root_pass_3(p, basis, T, g, eps, ceps, x, ec, lin);
      for (int k = 0; k < NC; ++k) e[k] = ec[k];
      return;
    }
  }
  for (int s = begin; s < end; ++s) {
    if (!p.valid[s]) continue;
    const double* b = &basis[std::size_t(s) * T];
    const double w = p.objective_weight[s];
    for (int k = 0; k < NC; ++k) {
      const int c = c0 + k;
      const double gy = p.gy[3 * s + c];
      double m0, cm, target;
      if (x) {
        const double* xc = x + k * T;
        double m = 0;
        for (int t = 0; t < T; ++t) m += b[t] * xc[t];
        const double gm = map_value(mapping, m, delta[k]);
        ec[k] += w * (gm - gy) * (gm - gy);
        if (!lin) continue;
        m0 = m > eps[k] ? m : eps[k];
        cm = m > eps[k] ? gm : ceps[k];
        target = 0;  // set below
      } else {
        if (!lin) continue;
        m0 = std::max(p.y[3 * s + c], eps[k]);
        cm = std::max(gy, ceps[k]);
        target = p.y[3 * s + c];
      }
      const double inverse_slope = map_inverse_slope(mapping, m0, cm, delta[k]);
      const double slope = 1.0 / inverse_slope;
      if (!linear_start) target = m0 + (gy - cm) * inverse_slope;
      double* out = &(*lin)[(std::size_t(s - begin) * NC + k) * 2];
      out[0] = w * slope * slope;
      out[1] = target;
    }
  }
  for (int k = 0; k < NC; ++k) e[k] = ec[k];
}

// Row i of the three channels' normal equations (G[k](i, j <= i) and r[k][i]) from objective_pass_n's
// linearisation. One row at a time keeps its accumulators in registers (the channels as lanes, padded
// to 4 so each product is one vector operation; the extra lane sums zeros), which halves the time of
// summing all of them in one sweep, through memory. Every sum still runs over the samples in order, as
// one channel at a time would: the same bits. I >= 0: row I, its length known at compile time;
// I = -1: row i, read at run time.
template <int I>
void normal_row_3(const Prepared& p, const std::vector<double>& basis, int T, int i, int g,
                  const std::vector<double>& lin, Eigen::MatrixXd* G, Eigen::VectorXd* r) {
  constexpr int kLanes = 4, kLength = I >= 0 ? I + 1 : kMaxLobeTerms;
  const int length = I >= 0 ? I + 1 : i + 1;
  const int begin = p.groups[g].first, end = p.groups[g].second;
  double acc[kLength][kLanes] = {}, racc[kLanes] = {};
  for (int s = begin; s < end; ++s) {
    if (!p.valid[s]) continue;
    const double* b = &basis[std::size_t(s) * T];
    const double* in = &lin[std::size_t(s - begin) * 3 * 2];
    const double vb[kLanes] = {in[0] * b[i], in[2] * b[i], in[4] * b[i], 0.0};
    const double target[kLanes] = {in[1], in[3], in[5], 0.0};
    for (int k = 0; k < kLanes; ++k) racc[k] += vb[k] * target[k];
    for (int j = 0; j < length; ++j)
      for (int k = 0; k < kLanes; ++k) acc[j][k] += vb[k] * b[j];
  }
  for (int k = 0; k < 3; ++k) {
    r[k][i] = racc[k];
    for (int j = 0; j < length; ++j) G[k](i, j) = G[k](j, i) = acc[j][k];
  }
}

template <int... I>
void normal_rows_3(const Prepared& p, const std::vector<double>& basis, int T, int g, const std::vector<double>& lin,
                   Eigen::MatrixXd* G, Eigen::VectorXd* r, std::integer_sequence<int, I...>) {
  (normal_row_3<I>(p, basis, T, I, g, lin, G, r), ...);
}

// The normal equations G[k], r[k] (#T) of each channel from objective_pass_n's linearisation. One
// channel (NC = 1) sums every entry in one sweep: its few accumulators fit in registers already.
template <int TT, int NC>
void normal_equations_n(const Prepared& p, const std::vector<double>& basis, int g, const std::vector<double>& lin,
                        Eigen::MatrixXd* G, Eigen::VectorXd* r) {
  const int T = TT > 0 ? TT : p.n_terms;
  for (int k = 0; k < NC; ++k) {
    G[k].resize(T, T);
    r[k].resize(T);
  }
  if constexpr (NC == 1) {
    const int begin = p.groups[g].first, end = p.groups[g].second;
    double gl[kMaxLobeTerms][kMaxLobeTerms] = {}, rl[kMaxLobeTerms] = {};
    for (int s = begin; s < end; ++s) {
      if (!p.valid[s]) continue;
      const double* b = &basis[std::size_t(s) * T];
      const double v = lin[std::size_t(s - begin) * 2], target = lin[std::size_t(s - begin) * 2 + 1];
      for (int i = 0; i < T; ++i) {
        const double vb = v * b[i];
        rl[i] += vb * target;
        for (int j = 0; j <= i; ++j) gl[i][j] += vb * b[j];
      }
    }
    for (int i = 0; i < T; ++i) {
      r[0][i] = rl[i];
      for (int j = 0; j <= i; ++j) G[0](i, j) = G[0](j, i) = gl[i][j];
    }
  } else if constexpr (TT > 0) {
    static_assert(NC == 3, "the coupled solve sums three channels");
    normal_rows_3(p, basis, T, g, lin, G, r, std::make_integer_sequence<int, TT>());
  } else {
    static_assert(NC == 3, "the coupled solve sums three channels");
    for (int i = 0; i < T; ++i) normal_row_3<-1>(p, basis, T, i, g, lin, G, r);
  }
}

// The objective of channels c0 .. c0 + NC - 1 at x summed in channel order (lin: as objective_pass_n).
template <int NC>
double group_objective(const Prepared& p, const std::vector<double>& basis, int g, int c0, const double* x,
                       std::vector<double>* lin, bool linear_start = false) {
  double e[NC];
  with_term_count(
      p.n_terms, [&](auto tt) { objective_pass_n<decltype(tt)::value, NC>(p, basis, g, c0, x, e, lin, linear_start); });
  double total = 0;
  for (int k = 0; k < NC; ++k) total += e[k];
  return total;
}

template <int NC>
void group_equations(const Prepared& p, const std::vector<double>& basis, int g, const std::vector<double>& lin,
                     Eigen::MatrixXd* G, Eigen::VectorXd* r) {
  with_term_count(p.n_terms, [&](auto tt) { normal_equations_n<decltype(tt)::value, NC>(p, basis, g, lin, G, r); });
}

// NNLS, with the Fresnel columns (the last n_bounded) at most `upper` when upper > 0: a simple active
// set that fixes each column exceeding its bound at the bound and re-solves the rest, until none
// does (a feasible point; FitOptions::fresnel_max is a measured experiment, not the default path).
Eigen::VectorXd bounded_nnls(const Eigen::MatrixXd& G, const Eigen::VectorXd& r, int n_bounded, double upper) {
  Eigen::VectorXd x = nnls_normal(G, r);
  if (!(upper > 0) || n_bounded == 0) return x;
  const int T = int(r.size());
  std::vector<char> fixed(std::size_t(T), 0);
  for (int round = 0; round < n_bounded; ++round) {
    bool any = false;
    for (int t = T - n_bounded; t < T; ++t)
      if (!fixed[t] && x[t] > upper) fixed[t] = any = true;
    if (!any) break;
    std::vector<int> free;
    for (int t = 0; t < T; ++t)
      if (!fixed[t]) free.push_back(t);
    Eigen::MatrixXd Gf(free.size(), free.size());
    Eigen::VectorXd rf(free.size());
    for (std::size_t i = 0; i < free.size(); ++i) {
      rf[i] = r[free[i]];
      for (int t = 0; t < T; ++t)
        if (fixed[t]) rf[i] -= G(free[i], t) * upper;
      for (std::size_t j = 0; j < free.size(); ++j) Gf(i, j) = G(free[i], free[j]);
    }
    const Eigen::VectorXd xf = free.empty() ? Eigen::VectorXd() : nnls_normal(Gf, rf);
    for (int t = 0; t < T; ++t) x[t] = fixed[t] ? upper : 0.0;
    for (std::size_t i = 0; i < free.size(); ++i) x[free[i]] = xf[i];
  }
  return x;
}

// The step from x (objective e) to the solver's point xn, backtracking along the segment when xn is
// no better (convex combinations stay non-negative and feasible). false: no point of 5 halvings lowers
// the objective. Else xn is the accepted point and en its objective (xt is scratch).
template <int NC>
bool accept_step(const Prepared& p, const std::vector<double>& basis, int g, int c0, std::vector<double>* keep,
                 const Eigen::VectorXd& x, double e, Eigen::VectorXd& xn, Eigen::VectorXd& xt, double& en) {
  en = group_objective<NC>(p, basis, g, c0, xn.data(), keep);
  if (en < e) return true;
  double step = 0.5;
  for (int ls = 0; ls < 5; ++ls, step *= 0.5) {
    xt = x + step * (xn - x);
    en = group_objective<NC>(p, basis, g, c0, xt.data(), keep);
    if (en < e) {
      xn = xt;
      return true;
    }
  }
  return false;
}

// Projected Gauss-Newton for one group and channel; returns the objective, colours in x_out (#T).
// The normal equations at a new point are summed only once it is accepted and the iteration goes on.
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
  std::vector<double> lin, lin_new;
  group_objective<1>(p, basis, g, c, nullptr, &lin, true);
  group_equations<1>(p, basis, g, lin, &G, &r);
  const int n_bounded = p.fresnel_max > 0 ? p.n_lobes : 0;
  Eigen::VectorXd x = bounded_nnls(G, r, n_bounded, p.fresnel_max);
  double e = group_objective<1>(p, basis, g, c, x.data(), &lin);
  group_equations<1>(p, basis, g, lin, &G, &r);
  for (int it = 0; it < iterations && e > 0; ++it) {
    xn = bounded_nnls(G, r, n_bounded, p.fresnel_max);
    const bool last = it + 1 == iterations;  // the last pass needs the objective only
    std::vector<double>* keep = last ? nullptr : &lin_new;
    double en = 0;
    if (!accept_step<1>(p, basis, g, c, keep, x, e, xn, xt, en)) break;
    const double gain = (e - en) / e;
    x = xn;
    e = en;
    if (last || gain < 1e-12) break;
    group_equations<1>(p, basis, g, lin_new, &G, &r);
  }
  for (int t = 0; t < T; ++t) x_out[t] = x[t];
  return e;
}

// The renderable Fresnel fit's step for one group: argmin of the three channels' linearised problems
// (G[c], r[c]) over the renderable set, x[c * T + t]. The channels' own NNLS solutions when they
// already satisfy the constraints (then they are the optimum), else the joint QP, which starts from
// the previous step's active set.
Eigen::VectorXd renderable_step(const Prepared& p, const Eigen::MatrixXd G[3], const Eigen::VectorXd r[3],
                                std::vector<int>& active_set) {
  const int T = p.n_terms;
  Eigen::VectorXd x(3 * T);
  if (active_set.empty()) {  // (once the constraints are active, they tend to stay so)
    for (int c = 0; c < 3; ++c) x.segment(c * T, T) = nnls_normal(G[c], r[c]);
    if (is_renderable(x, T, p.n_lobes, p.split_ratio)) return x;
  }
  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(3 * T, 3 * T);
  Eigen::VectorXd rr(3 * T);
  for (int c = 0; c < 3; ++c) {
    H.block(c * T, c * T, T, T) = G[c];
    rr.segment(c * T, T) = r[c];
  }
  x = solve_small_qp(H, rr, p.renderable_A, p.renderable_b, &active_set);
  // The QP meets the constraints up to rounding; make them hold exactly (negatives to 0, then
  // restore_renderable's lowering of the Fresnel colours), so the line search stays feasible.
  const int F = T - p.n_lobes;
  for (int i = 0; i < 3 * T; ++i) x[i] = std::max(x[i], 0.0);
  for (int k = 0; k < p.n_lobes; ++k) {
    double w = 1.0;
    for (int c = 0; c < 3; ++c) w = std::min(w, x[c * T + 1 + k] + x[c * T + F + k]);
    for (int c = 0; c < 3; ++c) {
      x[c * T + F + k] = std::min(x[c * T + F + k], w);
      x[c * T + 1 + k] = std::max(x[c * T + 1 + k], p.split_ratio * x[c * T + F + k]);  // a rounding-level raise
    }
  }
  return x;
}

// solve_group_channel for the three channels of a group together (FitOptions::fresnel_renderable):
// the same projected Gauss-Newton and line search (the renderable set is convex, so the segment
// stays in it); returns the objective, colours in x_out[c * T + t].
double solve_group_renderable(const Prepared& p, const std::vector<double>& basis, int g, int iterations,
                              double* x_out) {
  const int T = p.n_terms;
  Eigen::MatrixXd G[3];
  Eigen::VectorXd r[3];
  bool any = false;
  for (int s = p.groups[g].first; s < p.groups[g].second && !any; ++s) any = p.valid[s];
  if (!any) {
    for (int t = 0; t < 3 * T; ++t) x_out[t] = 0;
    return 0;
  }
  // The three channels in one sweep; the normal equations at a new point are summed only once it is
  // accepted and the iteration goes on.
  std::vector<double> lin, lin_new;
  group_objective<3>(p, basis, g, 0, nullptr, &lin, true);
  group_equations<3>(p, basis, g, lin, G, r);
  std::vector<int> active_set;  // the QP's, carried from one Gauss-Newton step to the next
  Eigen::VectorXd x = renderable_step(p, G, r, active_set), xn, xt;
  double e = group_objective<3>(p, basis, g, 0, x.data(), &lin);
  group_equations<3>(p, basis, g, lin, G, r);
  for (int it = 0; it < iterations && e > 0; ++it) {
    xn = renderable_step(p, G, r, active_set);
    const bool last = it + 1 == iterations;
    std::vector<double>* keep = last ? nullptr : &lin_new;
    double en = 0;
    if (!accept_step<3>(p, basis, g, 0, keep, x, e, xn, xt, en)) break;
    const double gain = (e - en) / e;
    x = xn;
    e = en;
    if (last || gain < 1e-10) break;
    group_equations<3>(p, basis, g, lin_new, G, r);
  }
  for (int t = 0; t < 3 * T; ++t) x_out[t] = x[t];
  return e;
}

// Colours of every group for the given basis: colours[(g * 3 + c) * T + t]; returns the objective.
double solve_colours(const Prepared& p, const std::vector<double>& basis, int iterations,
                     std::vector<double>& colours) {
  const int T = p.n_terms;
  const int n_jobs = int(p.groups.size()) * 3;
  colours.assign(std::size_t(n_jobs) * T, 0.0);
  std::vector<double> e(n_jobs, 0.0);
  if (p.renderable) {  // one job per group: the constraints couple its channels
    parallel_for(
        p.groups.size(),
        [&](std::size_t begin, std::size_t end) {
          for (std::size_t j = begin; j < end; ++j)
            e[j] = solve_group_renderable(p, basis, int(j), iterations, &colours[j * 3 * T]);
        },
        1);
    return std::accumulate(e.begin(), e.end(), 0.0);
  }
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

// ------------------------------------------------------------------------------------------------
// The stages of fit_lobes, in order.
// ------------------------------------------------------------------------------------------------

void check_options(const FitOptions& options) {
  const int K = options.n_lobes;
  if (K < 0 || K > 4) throw InvalidArgument("fit_lobes: n_lobes must be in 0..4, got " + std::to_string(K));
  if (!options.initial_alphas.empty() && int(options.initial_alphas.size()) != K)
    throw InvalidArgument("fit_lobes: initial_alphas has " + std::to_string(options.initial_alphas.size()) +
                          " values for " + std::to_string(K) + " lobes");
  for (double a : options.initial_alphas)
    if (!std::isfinite(a) || a <= 0)
      throw InvalidArgument("fit_lobes: initial alpha " + std::to_string(a) + " must be > 0");
  if (options.n_alpha_grid < 2) throw InvalidArgument("fit_lobes: n_alpha_grid must be >= 2");
  if (!(options.sheen_sigma == 0 || (options.sheen_sigma >= kMinSheenSigma && options.sheen_sigma <= kMaxSheenSigma)))
    throw InvalidArgument("fit_lobes: sheen_sigma must be 0 (search it) or in [0.01, 1], got " +
                          std::to_string(options.sheen_sigma));
  if (options.sheen && options.sheen_sigma == 0 && options.n_sheen_grid < 2)
    throw InvalidArgument("fit_lobes: n_sheen_grid must be >= 2");
  if (!(options.fresnel_ior == 0 || (options.fresnel_ior >= kMinFresnelIor && options.fresnel_ior <= kMaxFresnelIor)))
    throw InvalidArgument("fit_lobes: fresnel_ior must be 0 (off) or in [" + std::to_string(kMinFresnelIor) + ", " +
                          std::to_string(kMaxFresnelIor) + "], got " + std::to_string(options.fresnel_ior));
  if (!(options.fresnel_max >= 0 && std::isfinite(options.fresnel_max)))
    throw InvalidArgument("fit_lobes: fresnel_max must be >= 0 (0 = unbounded), got " +
                          std::to_string(options.fresnel_max));
  if (options.fresnel_renderable && options.fresnel_max > 0)
    throw InvalidArgument(
        "fit_lobes: fresnel_max and fresnel_renderable exclude each other (a renderable fit bounds "
        "the Fresnel colours by 1 itself); set fresnel_max = 0");
  if (!(options.theta_d_weight_power >= 0 && options.theta_d_weight_power <= 2))
    throw InvalidArgument("fit_lobes: theta_d_weight_power must be in [0, 2] (0 = the solid-angle objective), got " +
                          std::to_string(options.theta_d_weight_power));
  if (!(options.theta_d_weight_floor > 0 && options.theta_d_weight_floor <= 1))
    throw InvalidArgument("fit_lobes: theta_d_weight_floor must be in (0, 1], got " +
                          std::to_string(options.theta_d_weight_floor));
  if (options.fresnel_exportable && !(options.fresnel_renderable && options.fresnel_ior > 0))
    throw InvalidArgument(
        "fit_lobes: fresnel_exportable constrains the renderable Fresnel fit; set fresnel_ior > 0 and "
        "fresnel_renderable = true");
}

// Throws unless some sample is valid and the BRDF is not zero on all of them.
void check_signal(const Prepared& p) {
  const FitSampleSet& set = *p.set;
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
}

// The objective of the alpha search: log alphas -> the colour solve's objective at those alphas
// (sorted and clamped), counting its evaluations.
class AlphaObjective {
 public:
  AlphaObjective(const Prepared& p, const FitOptions& options) : p_(p), options_(options) {}

  double operator()(const std::vector<double>& log_alphas) {
    std::vector<double> alphas(log_alphas.size());
    for (std::size_t k = 0; k < alphas.size(); ++k) alphas[k] = std::exp(log_alphas[k]);
    fill_basis(p_, sorted_clamped(alphas), 0.0, options_.smith, basis_);
    ++evaluations_;
    return solve_colours(p_, basis_, options_.gauss_newton_iterations, colours_);
  }
  int evaluations() const { return evaluations_; }

 private:
  const Prepared& p_;
  const FitOptions& options_;
  std::vector<double> basis_, colours_;
  int evaluations_ = 0;
};

std::vector<double> refine(AlphaObjective& objective, const std::vector<double>& start, double step,
                           const FitOptions& options) {
  NelderMeadOptions nm;
  nm.step = step;
  nm.lo = std::log(kMinAlpha);
  nm.hi = std::log(kMaxAlpha);
  nm.x_tolerance = options.alpha_tolerance;
  nm.f_tolerance = options.objective_tolerance;
  nm.max_evaluations = options.max_evaluations;
  return nelder_mead(std::ref(objective), start, nm);
}

// Warm start: the given alphas, refined (max_evaluations == 0: kept as they are, so only the
// colours are re-solved: the fastest preview).
std::vector<double> search_from_warm_start(AlphaObjective& objective, const FitOptions& options,
                                           const ProgressCallback& progress) {
  std::vector<double> log_alphas;
  for (double a : sorted_clamped(options.initial_alphas)) log_alphas.push_back(std::log(a));
  report_progress(progress, 0.1, "refining lobe roughness from the previous fit");
  if (options.max_evaluations > 0) log_alphas = refine(objective, log_alphas, 0.05, options);
  return log_alphas;
}

// Greedy: add one lobe at a time, its alpha the best of a log-spaced grid. -> log alphas; the first
// lobe's in *first_lobe.
std::vector<double> place_greedily(AlphaObjective& objective, const FitOptions& options,
                                   const ProgressCallback& progress, double* first_lobe) {
  const int K = options.n_lobes;
  const double lo = std::log(kMinAlpha), hi = std::log(kMaxAlpha);
  std::vector<double> log_alphas;
  *first_lobe = lo;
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
    if (k == 0) *first_lobe = best_a;
    report_progress(progress, 0.1 + 0.4 * (k + 1) / K, "lobe " + std::to_string(k + 1) + " placed");
  }
  return log_alphas;
}

// One coordinate sweep: re-place each lobe on the grid with the others fixed (the greedy order can
// trap the first lobe in a poor basin once the second exists).
void sweep_coordinates(AlphaObjective& objective, const FitOptions& options, const ProgressCallback& progress,
                       std::vector<double>& log_alphas) {
  const int K = options.n_lobes;
  const double lo = std::log(kMinAlpha), spacing = (std::log(kMaxAlpha) - lo) / (options.n_alpha_grid - 1);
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

// Two starts for the refinement: the greedy placement, and the single-lobe optimum split into K lobes
// a factor 2 apart (close lobes that together shape one highlight are a basin the greedy grid cannot
// reach). Keeps the better.
std::vector<double> refine_best_start(AlphaObjective& objective, const FitOptions& options,
                                      const std::vector<double>& placed, double first_lobe) {
  const int K = options.n_lobes;
  const double spacing = (std::log(kMaxAlpha) - std::log(kMinAlpha)) / (options.n_alpha_grid - 1);
  std::vector<std::vector<double>> starts{placed};
  if (K > 1) {
    std::vector<double> split;
    for (int k = 0; k < K; ++k) split.push_back(first_lobe + std::log(2.0) * (k - 0.5 * (K - 1)));
    starts.push_back(split);
  }
  std::vector<double> log_alphas = placed;
  double best_e = std::numeric_limits<double>::infinity();
  for (const auto& start : starts) {
    auto la = refine(objective, start, 0.5 * spacing, options);
    const double e = objective(la);
    if (e < best_e) {
      best_e = e;
      log_alphas = la;
    }
  }
  return log_alphas;
}

// The alpha search: warm start, or greedy placement + coordinate sweep + refinement. -> alphas,
// sorted and clamped.
std::vector<double> search_alphas(AlphaObjective& objective, const FitOptions& options,
                                  const ProgressCallback& progress) {
  std::vector<double> log_alphas;
  if (options.n_lobes > 0) {
    if (!options.initial_alphas.empty()) {
      log_alphas = search_from_warm_start(objective, options, progress);
    } else {
      double first_lobe;
      log_alphas = place_greedily(objective, options, progress, &first_lobe);
      if (options.n_lobes > 1) sweep_coordinates(objective, options, progress, log_alphas);
      log_alphas = refine_best_start(objective, options, log_alphas, first_lobe);
    }
  }
  std::vector<double> alphas;
  for (double la : log_alphas) alphas.push_back(std::exp(la));
  return sorted_clamped(alphas);
}

// The sheen lobe's sigma at the chosen alphas: options.sheen_sigma when given, else the best of a
// log-spaced grid in [0.05, 1] by the colour solve's objective (velvet lobes are broad: below 0.05
// the lobe is a thin grazing ring the sample set barely resolves). Counts its evaluations.
double search_sheen_sigma(const Prepared& p, const FitOptions& options, const std::vector<double>& alphas,
                          int& evaluations) {
  if (options.sheen_sigma > 0) return options.sheen_sigma;
  const double lo = std::log(0.05), hi = std::log(kMaxSheenSigma);
  std::vector<double> basis, colours;
  double best = std::numeric_limits<double>::infinity(), best_sigma = kMaxSheenSigma;
  for (int i = 0; i < options.n_sheen_grid; ++i) {
    const double sigma = std::exp(lo + (hi - lo) * i / (options.n_sheen_grid - 1));
    fill_basis(p, alphas, sigma, options.smith, basis);
    const double e = solve_colours(p, basis, options.gauss_newton_iterations, colours);
    ++evaluations;
    if (e < best) {
      best = e;
      best_sigma = sigma;
    }
  }
  return best_sigma;
}

// bin_has[b]: node b has a valid sample.
std::vector<int> bins_with_samples(const Prepared& p) {
  const FitSampleSet& set = *p.set;
  std::vector<int> bin_has(std::size_t(set.n_bins), 0);
  for (int b = 0; b < set.n_bins; ++b)
    for (int s = set.bin_begin[b]; s < set.bin_begin[b + 1]; ++s) bin_has[b] |= p.valid[s];
  return bin_has;
}

// Node b (without a valid sample) takes the colours of the nearest node that has one (the lower on
// a tie).
void copy_nearest_node(const std::vector<int>& bin_has, int b, LobeModel& model) {
  const int n_bins = int(bin_has.size());
  int src = -1;
  for (int d = 1; d < n_bins && src < 0; ++d) {
    if (b - d >= 0 && bin_has[b - d])
      src = b - d;
    else if (b + d < n_bins && bin_has[b + d])
      src = b + d;
  }
  for (int t = 0; t < model.n_terms(); ++t)
    for (int c = 0; c < 3; ++c) model.term(t, b)[c] = model.term(t, src)[c];
}

// The model at every sample, as LobeModel::eval computes it (the same calls and operation order, so
// the same bits), with what does not depend on the colours computed once per fit: each sample's GGX
// value per lobe. The stages after the colour solve rescale colours only, so the four passes over
// the samples (albedo match, energy cap, reported albedo, objective) share one set of lobe values.
class ModelAtSamples {
 public:
  ModelAtSamples(const LobeModel& model, const FitSampleSet& set) : set_(set), L_(model.n_terms() - 1) {
    g_.assign(set.size() * std::size_t(L_), 0.0);
    parallel_for(
        std::size_t(set.n_bins),
        [&](std::size_t begin, std::size_t end) {
          for (std::size_t b = begin; b < end; ++b)
            for (int s = set.bin_begin[b]; s < set.bin_begin[b + 1]; ++s) {
              if (set.wi[3 * s + 2] > 0 && set.wo[3 * b + 2] > 0)
                model.term_values(&set.wi[3 * s], &set.wo[3 * b], &g_[std::size_t(s) * L_]);
            }
        },
        1);
  }
  // Colours of node b's view (LobeModel::colours_at), for every sample of that node.
  struct Node {
    bool lit = false;  // both wo above the horizon (eval's early return otherwise)
    double d[3], l[3 * kMaxLobeTerms];
  };
  Node node(const LobeModel& model, int b) const {
    Node n;
    n.lit = set_.wo[3 * b + 2] > 0;
    if (n.lit) model.colours_at(set_.wo[3 * b + 2], n.d, n.l);
    return n;
  }
  void eval(const Node& n, int s, double rgb[3]) const {
    rgb[0] = rgb[1] = rgb[2] = 0;
    if (set_.wi[3 * s + 2] <= 0 || !n.lit) return;
    for (int c = 0; c < 3; ++c) rgb[c] = n.d[c] / kPi;
    for (int k = 0; k < L_; ++k) {  // LobeModel::eval's order
      const double g = g_[std::size_t(s) * L_ + k];
      for (int c = 0; c < 3; ++c) rgb[c] += n.l[3 * k + c] * g;
    }
  }

 private:
  const FitSampleSet& set_;
  int L_;  // terms after the diffuse
  std::vector<double> g_;
};

std::vector<double> albedo_at_samples(const LobeModel& model, const FitSampleSet& set, const ModelAtSamples& at) {
  std::vector<double> a(std::size_t(set.n_bins) * 3, 0.0);
  for (int b = 0; b < set.n_bins; ++b) {
    const ModelAtSamples::Node n = at.node(model, b);
    for (int s = set.bin_begin[b]; s < set.bin_begin[b + 1]; ++s) {
      double rgb[3];
      at.eval(n, s, rgb);
      for (int c = 0; c < 3; ++c) a[3 * b + c] += set.weight[s] * set.wi[3 * s + 2] * rgb[c];
    }
  }
  return a;
}

double objective_at_samples(const LobeModel& model, const FitSamples& samples, const ModelAtSamples& at,
                            std::vector<double>* per_bin_error, double* relative_error) {
  const FitSampleSet& set = *samples.set;
  double total = 0, total_ref = 0;
  if (per_bin_error) per_bin_error->assign(std::size_t(set.n_bins), std::numeric_limits<double>::quiet_NaN());
  for (int b = 0; b < set.n_bins; ++b) {
    double e = 0, ref = 0;
    bool any = false;
    const ModelAtSamples::Node n = at.node(model, b);
    for (int s = set.bin_begin[b]; s < set.bin_begin[b + 1]; ++s) {
      if (!samples.valid[s]) continue;
      any = true;
      const double ci = set.wi[3 * s + 2];
      double rgb[3];
      at.eval(n, s, rgb);
      for (int c = 0; c < 3; ++c) {
        const double gm = fast_cbrt(rgb[c] * ci);
        const double gy = fast_cbrt(double(samples.values[3 * s + c]) * ci);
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

// The model at the chosen alphas: final colours with more Gauss-Newton iterations; nodes without a
// valid sample (listed in result.filled_bins) copy the nearest node that has one.
LobeModel solve_model(const Prepared& p, const FitOptions& options, const std::vector<double>& alphas,
                      double sheen_sigma, const std::vector<int>& bin_has, FitResult& result) {
  const FitSampleSet& set = *p.set;
  const int K = options.n_lobes, T = p.n_terms;
  std::vector<double> basis, colours;
  fill_basis(p, alphas, sheen_sigma, options.smith, basis);
  solve_colours(p, basis, options.final_gauss_newton_iterations, colours);
  LobeModel model(K, set.n_bins, options.smith);
  model.alphas = alphas;
  if (options.sheen) model.set_sheen(sheen_sigma);
  model.set_retro(options.retro);
  model.set_fresnel(options.fresnel_ior);
  for (int b = 0; b < set.n_bins; ++b) {
    const int g = options.view_dependent ? b : 0;
    for (int t = 0; t < T; ++t)
      for (int c = 0; c < 3; ++c) model.term(t, b)[c] = colours[(std::size_t(g) * 3 + c) * T + t];
  }
  for (int b = 0; b < set.n_bins; ++b) {
    if (bin_has[b]) continue;
    result.filled_bins.push_back(b);
    if (options.view_dependent) copy_nearest_node(bin_has, b, model);
  }
  return model;
}

// result.measured_albedo: the directional albedo of the valid measured samples of each node.
void measure_albedo(const Prepared& p, FitResult& result) {
  const FitSampleSet& set = *p.set;
  result.measured_albedo.assign(std::size_t(set.n_bins) * 3, 0.0);
  for (int b = 0; b < set.n_bins; ++b)
    for (int s = set.bin_begin[b]; s < set.bin_begin[b + 1]; ++s)
      if (p.valid[s])
        for (int c = 0; c < 3; ++c) result.measured_albedo[3 * b + c] += set.weight[s] * p.y[3 * s + c];
}

// FitOptions::match_albedo: scale each node's colours (per channel) so that the model's albedo over
// the node's valid samples equals the measured one (result.albedo_factors).
void match_measured_albedo(const Prepared& p, const FitOptions& options, const std::vector<int>& bin_has,
                           const ModelAtSamples& at, LobeModel& model, FitResult& result) {
  const FitSampleSet& set = *p.set;
  const int T = model.n_terms();
  // Model albedo over the same valid samples as the measured one, so a partly masked node is
  // compared like with like.
  std::vector<double> valid_albedo(std::size_t(set.n_bins) * 3, 0.0);
  for (int b = 0; b < set.n_bins; ++b) {
    const ModelAtSamples::Node n = at.node(model, b);
    for (int s = set.bin_begin[b]; s < set.bin_begin[b + 1]; ++s) {
      if (!p.valid[s]) continue;
      double rgb[3];
      at.eval(n, s, rgb);
      for (int c = 0; c < 3; ++c) valid_albedo[3 * b + c] += set.weight[s] * p.cos_i[s] * rgb[c];
    }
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
  if (options.view_dependent)
    for (int b : result.filled_bins) copy_nearest_node(bin_has, b, model);
}

// Energy: the model's directional albedo may not exceed 1 (or the measurement, where that does);
// scales the offending channels down (result.capped_bins, cap_factors, measured_albedo_above_one).
void cap_albedo(const FitSampleSet& set, const ModelAtSamples& at, LobeModel& model, FitResult& result) {
  const int T = model.n_terms();
  std::vector<double> albedo = albedo_at_samples(model, set, at);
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
}

// FitOptions::fresnel_renderable after match_albedo and the energy cap: their per-channel factors can
// break the constraints (renderable_constraints), so each lobe's Fresnel colours are lowered to
// w* = min(1, min_c (c_k,c + c_fk,c)), which restores them and only removes energy (the cap still
// holds). Lists the nodes changed and the smallest ratio new / old of a lowered colour.
void restore_renderable(LobeModel& model, FitResult& result) {
  for (int b = 0; b < model.n_bins; ++b) {
    double factor = 1.0;
    for (int k = 0; k < model.n_lobes; ++k) {
      double* plain = model.term(1 + k, b);
      double* fres = model.term(model.fresnel_term(k), b);
      double w = 1.0;
      for (int c = 0; c < 3; ++c) w = std::min(w, plain[c] + fres[c]);
      for (int c = 0; c < 3; ++c)
        if (fres[c] > w) {
          factor = std::min(factor, w / fres[c]);
          fres[c] = w;
        }
      // Now c_k + c_f >= max c_f; make c_k >= max c_f - c_f hold as well when evaluated in floating
      // point (a rounding-level raise), so a check written either way passes without a tolerance.
      const double wmax = std::max({fres[0], fres[1], fres[2]});
      for (int c = 0; c < 3; ++c) plain[c] = std::max(plain[c], wmax - fres[c]);
    }
    if (factor < 1.0) {
      result.fresnel_lowered_bins.push_back(b);
      result.fresnel_lower_factors.push_back(factor);
    }
  }
}

}  // namespace

std::vector<double> lobe_albedo(const LobeModel& model, const FitSampleSet& set) {
  if (model.n_bins != set.n_bins)
    throw InvalidArgument("lobe_albedo: model has " + std::to_string(model.n_bins) + " bins, sample set " +
                          std::to_string(set.n_bins));
  return albedo_at_samples(model, set, ModelAtSamples(model, set));
}

double lobe_objective(const LobeModel& model, const FitSamples& samples, std::vector<double>* per_bin_error,
                      double* relative_error) {
  check_fit_samples(samples, "lobe_objective");
  const FitSampleSet& set = *samples.set;
  if (model.n_bins != set.n_bins)
    throw InvalidArgument("lobe_objective: model has " + std::to_string(model.n_bins) + " bins, samples " +
                          std::to_string(set.n_bins));
  return objective_at_samples(model, samples, ModelAtSamples(model, set), per_bin_error, relative_error);
}

FitResult fit_lobes(const FitSamples& samples, const FitOptions& options, const ProgressCallback& progress) {
  check_fit_samples(samples, "fit_lobes");
  check_options(options);
  const FitSampleSet& set = *samples.set;
  const Prepared p = prepare(samples, options.n_lobes, options);
  check_signal(p);

  FitResult result;
  AlphaObjective objective(p, options);
  const std::vector<double> alphas = search_alphas(objective, options, progress);
  const double sheen_sigma = options.sheen ? search_sheen_sigma(p, options, alphas, result.evaluations) : 0.0;
  result.evaluations += objective.evaluations();
  report_progress(progress, 0.9, "solving colours");

  const std::vector<int> bin_has = bins_with_samples(p);
  LobeModel model = solve_model(p, options, alphas, sheen_sigma, bin_has, result);
  measure_albedo(p, result);
  result.albedo_factors.assign(std::size_t(set.n_bins) * 3, 1.0);
  const ModelAtSamples at(model, set);  // the alphas are final: only colours change below
  if (options.match_albedo) match_measured_albedo(p, options, bin_has, at, model, result);
  cap_albedo(set, at, model, result);
  if (p.renderable) restore_renderable(model, result);
  result.model_albedo = albedo_at_samples(model, set, at);
  result.model = std::move(model);
  result.objective = objective_at_samples(result.model, samples, at, &result.per_bin_error, &result.relative_error);
  report_progress(progress, 1.0, "fit done");
  return result;
}

FitResult fit_lobes(const TabularBrdf& brdf, const FitOptions& options, int n_bins, const ProgressCallback& progress) {
  return fit_lobes(sample_for_fit(brdf, make_fit_sample_set(n_bins)), options, progress);
}

}  // namespace brdfmix

// FitOptions::fresnel_renderable on real MERL networks: the fit's output meets the constraint of one
// Principled closure per lobe (checked here by its own code), the unconstrained Fresnel fit of the same
// materials does not, and at fixed alphas no feasible perturbation of the fitted colours lowers the
// objective (the perturbation check is shown to catch a non-optimal feasible model). The solver under
// it (small_qp) against brute force on small problems. FitOptions::fresnel_exportable (the MaterialX
// split) on top of it.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <random>
#include <string>

#include "brdfmix/base/error.h"
#include "brdfmix/fit/lobe_fit.h"
#include "brdfmix/fit/small_qp.h"
#include "brdfmix/io/nbrdf.h"

using namespace brdfmix;

namespace {

const std::string kData = BRDFMIX_SHARED_DATA;

const FitSamples& merl_samples(const std::string& name) {
  static std::map<std::string, FitSamples> cache;
  auto it = cache.find(name);
  if (it == cache.end()) {
    const TabularBrdf t = open_nbrdf_material(kData + "/merl_nbrdf/" + name + ".h5")->table();
    it = cache.emplace(name, sample_for_fit(t, make_fit_sample_set(32))).first;
  }
  return it->second;
}

// The largest violation of: for every lobe k and node b, w = max_c c_fk,c <= 1, c_fk >= 0 and
// c_k,c >= w - c_fk,c (what Glossy(g) + w Principled(C) can render). <= 0 when renderable.
double renderable_violation(const LobeModel& m) {
  double worst = -1;
  for (int k = 0; k < m.n_lobes; ++k)
    for (int b = 0; b < m.n_bins; ++b) {
      const double* plain = &m.lobes[(std::size_t(k) * m.n_bins + b) * 3];
      const double* fres = &m.fresnel[(std::size_t(k) * m.n_bins + b) * 3];
      const double w = std::max({fres[0], fres[1], fres[2]});
      worst = std::max(worst, w - 1);
      for (int c = 0; c < 3; ++c) {
        worst = std::max(worst, -fres[c]);
        worst = std::max(worst, (w - fres[c]) - plain[c]);
      }
    }
  return worst;
}

FitOptions renderable_options(bool renderable) {
  FitOptions o;
  o.smith = SmithG::Separable;
  o.fresnel_ior = 1.5;
  o.fresnel_renderable = renderable;
  return o;
}

// Colours of node b as one vector: for each term t and channel c.
std::vector<double*> node_colours(LobeModel& m, int b) {
  std::vector<double*> v;
  for (int t = 0; t < m.n_terms(); ++t)
    for (int c = 0; c < 3; ++c) v.push_back(&m.term(t, b)[c]);
  return v;
}

// The smallest objective found over feasible perturbations of node b: x + s (y - x) for random
// renderable y near x (the set is convex, so each is renderable) and steps s, and single-colour
// moves that stay renderable. Returns min objective - objective(x), relative.
double best_feasible_gain(const LobeModel& model, const FitSamples& samples, int b, std::uint64_t seed,
                          int* evaluated) {
  const double e0 = lobe_objective(model, samples);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  double best = e0;
  LobeModel m = model;
  *evaluated = 0;
  const auto try_model = [&](const LobeModel& cand) {
    if (renderable_violation(cand) > 0) return;
    for (int t = 0; t < cand.n_terms(); ++t)  // every colour >= 0 (the diffuse too)
      for (int c = 0; c < 3; ++c)
        if (cand.term(t, b)[c] < 0) return;
    ++*evaluated;
    best = std::min(best, lobe_objective(cand, samples));
  };
  std::vector<double*> x = node_colours(m, b);
  std::vector<double> x0;
  for (double* p : x) x0.push_back(*p);
  for (int trial = 0; trial < 60; ++trial) {
    // A random renderable y: positive colours scaled around x0, then made renderable by raising the
    // plain lobe colours.
    LobeModel y = model;
    std::vector<double*> yc = node_colours(y, b);
    for (std::size_t i = 0; i < yc.size(); ++i) *yc[i] = std::max(0.0, x0[i] * (0.5 + u(rng)) + 0.05 * u(rng));
    for (int k = 0; k < y.n_lobes; ++k) {
      double* f = y.term(y.fresnel_term(k), b);
      double* p = y.term(1 + k, b);
      for (int c = 0; c < 3; ++c) f[c] = std::min(f[c], 1.0);
      const double w = std::max({f[0], f[1], f[2]});
      for (int c = 0; c < 3; ++c) p[c] = std::max(p[c], w - f[c]);
    }
    for (double s : {1e-3, 1e-2, 1e-1}) {
      for (std::size_t i = 0; i < x.size(); ++i) *x[i] = x0[i] + s * (*yc[i] - x0[i]);
      try_model(m);
    }
  }
  for (std::size_t i = 0; i < x.size(); ++i)
    for (double d : {-1e-3, 1e-3, -1e-2, 1e-2}) {
      for (std::size_t j = 0; j < x.size(); ++j) *x[j] = x0[j];
      *x[i] = x0[i] + d * (std::abs(x0[i]) + 1e-3);
      try_model(m);
    }
  return (best - e0) / e0;
}

}  // namespace

TEST(FresnelRenderable, FitOnMerlIsRenderableAndTheFreeFitIsNot) {
  for (const char* name : {"nylon", "gold-metallic-paint"}) {
    const FitSamples& s = merl_samples(name);
    const FitResult free = fit_lobes(s, renderable_options(false));
    EXPECT_GT(renderable_violation(free.model), 0.5) << name;    // colours far above 1: not renderable
    const FitResult r = fit_lobes(s, renderable_options(true));  // cold: the alpha search is constrained too
    ASSERT_TRUE(r.model.has_fresnel());
    EXPECT_LE(renderable_violation(r.model), 0.0) << name;
    double largest = 0;
    for (double v : r.model.fresnel) largest = std::max(largest, v);
    EXPECT_GT(largest, 0.1) << name;  // the terms are used, not left at zero
    // Between the free Fresnel fit and GGX only.
    FitOptions ggx = renderable_options(false);
    ggx.fresnel_ior = 0;
    EXPECT_LT(free.objective, r.objective) << name;
    EXPECT_LT(r.objective, fit_lobes(s, ggx).objective) << name;
    for (int b = 0; b < r.model.n_bins * 3; ++b)  // match_albedo and the cap kept the energy bound
      EXPECT_LE(r.model_albedo[b], std::max(1.0, r.measured_albedo[b]) + 1e-9);
  }
}

TEST(FresnelRenderable, AtFixedAlphasNoFeasiblePerturbationLowersTheObjective) {
  const FitSamples& s = merl_samples("gold-metallic-paint");
  FitOptions o = renderable_options(true);
  o.initial_alphas = {0.05, 0.3, 0.8};
  o.max_evaluations = 0;
  o.match_albedo = false;
  const FitResult r = fit_lobes(s, o);
  ASSERT_LE(renderable_violation(r.model), 0.0);
  // Nodes where the free fit violates the constraint, i.e. where it is active.
  FitOptions fo = o;
  fo.fresnel_renderable = false;
  const FitResult free = fit_lobes(s, fo);
  ASSERT_GT(renderable_violation(free.model), 0.0);
  for (int b : {4, 16, 28}) {
    int evaluated = 0;
    EXPECT_GT(best_feasible_gain(r.model, s, b, 7 + b, &evaluated), -1e-7) << "node " << b;
    EXPECT_GT(evaluated, 100) << "node " << b;  // most of the 180 random moves are feasible
  }
  // The check catches a feasible model that is not optimal: the free fit's colours made renderable by
  // clipping the Fresnel colours to 1 and raising the plain colours (no refit).
  LobeModel clipped = free.model;
  for (int k = 0; k < clipped.n_lobes; ++k)
    for (int b = 0; b < clipped.n_bins; ++b) {
      double* f = clipped.term(clipped.fresnel_term(k), b);
      double* p = clipped.term(1 + k, b);
      for (int c = 0; c < 3; ++c) f[c] = std::min(f[c], 1.0);
      const double w = std::max({f[0], f[1], f[2]});
      for (int c = 0; c < 3; ++c) p[c] = std::max(p[c], w - f[c]);
    }
  ASSERT_LE(renderable_violation(clipped), 1e-12);
  int evaluated = 0;
  EXPECT_LT(best_feasible_gain(clipped, s, 16, 23, &evaluated), -2e-6);  // it finds about -1e-5
}

TEST(FresnelRenderable, LiveRefitAndOptionErrors) {
  const FitSamples& s = merl_samples("nylon");
  FitOptions o = renderable_options(true);
  o.initial_alphas = {0.06, 0.45, 1.0};
  o.max_evaluations = 0;
  const FitResult r = fit_lobes(s, o);
  EXPECT_EQ(r.model.alphas, std::vector<double>({0.06, 0.45, 1.0}));
  EXPECT_LE(renderable_violation(r.model), 0.0);
  EXPECT_EQ(fit_lobes(s, o).model.fresnel, r.model.fresnel);  // deterministic
  o.fresnel_max = 1.0;
  EXPECT_THROW(fit_lobes(s, o), InvalidArgument);
  o.fresnel_max = 0;
  o.fresnel_ior = 0;  // nothing to constrain: the GGX-only fit
  const FitResult plain = fit_lobes(s, o);
  EXPECT_FALSE(plain.model.has_fresnel());
}

// FitOptions::fresnel_exportable on MERL: lobe k must split into MaterialX's generalized_schlick_bsdf
// (c_k - r c_fk) + dielectric_bsdf(c_fk / (1 - F0)), i.e. c_k >= r c_fk, r = F0 / (1 - F0). F0 here is
// the closed form ((n - 1) / (n + 1))^2, not the fit's own Fresnel code.
namespace {
double split_violation(const LobeModel& m) {
  const double f0 = std::pow((m.fresnel_ior - 1) / (m.fresnel_ior + 1), 2);
  const double r = f0 / (1 - f0);
  double worst = -1;
  for (int k = 0; k < m.n_lobes; ++k)
    for (int b = 0; b < m.n_bins; ++b)
      for (int c = 0; c < 3; ++c) worst = std::max(worst, r * m.term(m.fresnel_term(k), b)[c] - m.term(1 + k, b)[c]);
  return worst;
}
}  // namespace

TEST(FresnelExportable, MeetsTheSplitWhereTheRenderableFitDoesNot) {
  for (const char* name : {"black-soft-plastic", "nylon"}) {
    const FitSamples& s = merl_samples(name);
    const FitResult renderable = fit_lobes(s, renderable_options(true));
    EXPECT_GT(split_violation(renderable.model), 1e-3) << name;  // the renderable fit breaks the split
    FitOptions o = renderable_options(true);
    o.fresnel_exportable = true;
    const FitResult e = fit_lobes(s, o);
    ASSERT_TRUE(e.model.has_fresnel());
    EXPECT_LE(split_violation(e.model), 1e-12) << name;
    EXPECT_LE(renderable_violation(e.model), 0.0) << name;  // still renderable in Blender
    double largest = 0;
    for (double v : e.model.fresnel) largest = std::max(largest, v);
    EXPECT_GT(largest, 0.1) << name;  // the terms are still used
    // A smaller feasible set: no better than the renderable fit, better than GGX only.
    FitOptions ggx = renderable_options(false);
    ggx.fresnel_ior = 0;
    EXPECT_GE(e.objective, renderable.objective * (1 - 1e-9)) << name;
    EXPECT_LT(e.objective, fit_lobes(s, ggx).objective) << name;
    EXPECT_EQ(fit_lobes(s, o).model.fresnel, e.model.fresnel) << name;  // deterministic
  }
}

TEST(FresnelExportable, NeedsTheRenderableFresnelFit) {
  const FitSamples& s = merl_samples("nylon");
  FitOptions o = renderable_options(false);
  o.fresnel_exportable = true;
  EXPECT_THROW(fit_lobes(s, o), InvalidArgument);  // not renderable
  o = renderable_options(true);
  o.fresnel_exportable = true;
  o.fresnel_ior = 0;
  EXPECT_THROW(fit_lobes(s, o), InvalidArgument);  // no Fresnel terms
}

// small_qp against brute force: random strictly convex 3-variable problems with box and coupling
// constraints; the optimum is no worse than the best point of a fine grid over the feasible box, and
// every constraint holds.
TEST(SmallQp, MatchesBruteForceOnSmallProblems) {
  std::mt19937_64 rng(11);
  std::normal_distribution<double> g(0.0, 1.0);
  for (int trial = 0; trial < 20; ++trial) {
    Eigen::MatrixXd L(3, 3);
    for (int i = 0; i < 9; ++i) L(i / 3, i % 3) = g(rng);
    const Eigen::MatrixXd H = L * L.transpose() + 0.1 * Eigen::MatrixXd::Identity(3, 3);
    Eigen::VectorXd r(3);
    for (int i = 0; i < 3; ++i) r[i] = 2 * g(rng);
    // 0 <= x_i <= 1, x_0 + x_1 - x_2 >= 0.
    Eigen::MatrixXd A = Eigen::MatrixXd::Zero(7, 3);
    Eigen::VectorXd b = Eigen::VectorXd::Zero(7);
    for (int i = 0; i < 3; ++i) {
      A(i, i) = 1;
      A(3 + i, i) = -1;
      b[3 + i] = -1;
    }
    A(6, 0) = A(6, 1) = 1;
    A(6, 2) = -1;
    const Eigen::VectorXd x = solve_small_qp(H, r, A, b);
    EXPECT_GE((A * x - b).minCoeff(), -1e-12);
    const auto f = [&](const double* v) {  // written out (gcc 12 flags Eigen's size-3 products falsely)
      double e = 0;
      for (int i = 0; i < 3; ++i) {
        e -= r[i] * v[i];
        for (int j = 0; j < 3; ++j) e += 0.5 * v[i] * H(i, j) * v[j];
      }
      return e;
    };
    const double fx = f(x.data());
    double best = fx;
    const int n = 60;
    for (int i = 0; i <= n; ++i)
      for (int j = 0; j <= n; ++j)
        for (int k = 0; k <= n; ++k) {
          const double v[3] = {double(i) / n, double(j) / n, double(k) / n};
          if (v[0] + v[1] - v[2] >= 0) best = std::min(best, f(v));
        }
    EXPECT_LE(fx, best + 1e-12) << trial;
    // And the grid gets close to it (the optimum is the minimum, not a lucky corner).
    EXPECT_LE(best, fx + 0.05) << trial;
  }
  Eigen::MatrixXd A(2, 1);
  A << 1, -1;
  Eigen::VectorXd b(2);
  b << 1, 0;  // x >= 1 and x <= 0
  EXPECT_THROW(solve_small_qp(Eigen::MatrixXd::Identity(1, 1), Eigen::VectorXd::Zero(1), A, b), InvalidArgument);
}

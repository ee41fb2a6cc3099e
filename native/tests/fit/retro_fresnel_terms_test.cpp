// The retro-reflection (Oren-Nayar) and Fresnel terms of the closure model: each BRDF against a
// formula written independently (in angles; the polarised Fresnel equations), reciprocity, albedo
// against brute-force hemisphere integrals and the closed form, energy bounds, and the fit with the
// terms on.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "brdfmix/base/error.h"
#include "brdfmix/brdf/fresnel.h"
#include "brdfmix/brdf/merl_grid.h"
#include "brdfmix/fit/lobe_fit.h"
#include "brdfmix/fit/lobe_model.h"
#include "brdfmix/fit/lut.h"

using namespace brdfmix;

namespace {

constexpr double kPi = merl::kPi;

void direction(double theta, double phi, double w[3]) {
  w[0] = std::sin(theta) * std::cos(phi);
  w[1] = std::sin(theta) * std::sin(phi);
  w[2] = std::cos(theta);
}

// Fujii's improved Oren-Nayar in angles: A + B s / t with s = sin_i sin_o cos(phi_i - phi_o),
// t = max(cos_i, cos_o) where s > 0, else 1; A = 1 / (pi + (pi/2 - 2/3) sigma), B = sigma A.
double oren_nayar_oracle(double sigma, double ti, double pi_, double to, double po) {
  const double a = 1 / (kPi + (kPi / 2 - 2.0 / 3.0) * sigma), b = sigma * a;
  const double s = std::sin(ti) * std::sin(to) * std::cos(pi_ - po);
  return a + b * s / (s > 0 ? std::max(std::cos(ti), std::cos(to)) : 1.0);
}

// The directional albedo of Fujii's model for a white surface, closed form (Fujii; Cycles 4.x's
// bsdf_oren_nayar_G): A pi + B G(cos), G = sin (theta - 2/3 - sin cos) + 2/3 tan (1 - sin^3).
double oren_nayar_albedo_closed_form(double sigma, double c) {
  const double a = 1 / (kPi + (kPi / 2 - 2.0 / 3.0) * sigma), b = sigma * a;
  const double s = std::sqrt(1 - c * c), t = std::acos(c);
  return a * kPi + b * (s * (t - 2.0 / 3.0 - s * c) + 2.0 / 3.0 * (s / c) * (1 - s * s * s));
}

// Directional albedo of f(wi) at the caller's wo (brute-force midpoint sum over the hemisphere).
template <class F>
double albedo_brute_force(const F& f, int n = 500) {
  double acc = 0;
  for (int i = 0; i < n; ++i) {
    const double t = (i + 0.5) / n * kPi / 2;
    for (int j = 0; j < n; ++j) {
      double wi[3];
      direction(t, (j + 0.5) / n * 2 * kPi, wi);
      acc += f(wi) * std::cos(t) * std::sin(t) * (kPi / 2 / n) * (2 * kPi / n);
    }
  }
  return acc;
}

LobeModel terms_model(int n_bins, bool retro, double ior) {
  LobeModel m(2, n_bins);
  m.alphas = {0.08, 0.5};
  m.set_retro(retro);
  m.set_fresnel(ior);
  for (int b = 0; b < n_bins; ++b) {
    const double c = lobe_bin_centre(b, n_bins);
    for (int t = 0; t < m.n_terms(); ++t)
      for (int ch = 0; ch < 3; ++ch) m.term(t, b)[ch] = (0.1 + 0.05 * t + 0.1 * ch) * (0.6 + 0.4 * c);
  }
  return m;
}

}  // namespace

TEST(RetroTerm, MatchesFujiiInAnglesAndIsReciprocal) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  int positive_s = 0;
  for (int n = 0; n < 500; ++n) {
    const double sigma = u(rng);
    const double ti = u(rng) * 1.55, to = u(rng) * 1.55, pi_ = u(rng) * 2 * kPi;
    double wi[3], wo[3];
    direction(ti, pi_, wi);
    direction(to, 0, wo);
    const double ref = oren_nayar_oracle(sigma, ti, pi_, to, 0);
    const double got = oren_nayar_brdf(sigma, wi, wo);
    EXPECT_NEAR(got, ref, 1e-12) << sigma;
    EXPECT_NEAR(oren_nayar_brdf(sigma, wo, wi), got, 1e-12);
    EXPECT_GE(got, 0.0);
    positive_s += std::cos(pi_) > 0;
  }
  EXPECT_GT(positive_s, 150);  // both branches of t are exercised
  // sigma = 0 is Lambert; sigma is clamped to [0, 1]; zero below the horizon.
  double wi[3], wo[3];
  direction(0.7, 1.0, wi);
  direction(1.1, 0, wo);
  EXPECT_NEAR(oren_nayar_brdf(0, wi, wo), 1 / kPi, 1e-15);
  EXPECT_EQ(oren_nayar_brdf(3.0, wi, wo), oren_nayar_brdf(1.0, wi, wo));
  const double down[3] = {0.6, 0, -0.8};
  EXPECT_EQ(oren_nayar_brdf(1.0, down, wo), 0.0);
}

TEST(RetroTerm, AlbedoMatchesClosedFormAndStaysBelowOne) {
  for (double sigma : {0.3, 1.0})
    for (double c : {0.15, 0.5, 0.9}) {
      const double wo[3] = {std::sqrt(1 - c * c), 0, c};
      const double brute = albedo_brute_force([&](const double* wi) { return oren_nayar_brdf(sigma, wi, wo); });
      EXPECT_NEAR(brute, oren_nayar_albedo_closed_form(sigma, c), 2e-3) << sigma << " " << c;
      EXPECT_LT(brute, 1.0);  // single scattering loses energy at sigma > 0
    }
}

TEST(FresnelTerm, CyclesDielectricMatchesPolarisedEquations) {
  for (double eta : {1.01, 1.33, 1.5, 2.4, 8.0})
    for (int i = 0; i <= 50; ++i) {
      const double c = i / 50.0;
      EXPECT_NEAR(cycles_fresnel_dielectric(c, eta), fresnel_dielectric(c, eta), 1e-12) << eta << " " << c;
    }
  // Total internal reflection from the dense side.
  EXPECT_EQ(cycles_fresnel_dielectric(0.1, 1 / 1.5), 1.0);
}

TEST(FresnelTerm, WeightRunsFromZeroToOneMonotonically) {
  for (double eta : {1.1, 1.5, 3.0}) {
    EXPECT_NEAR(fresnel_weight(1.0, eta), 0.0, 1e-15);
    EXPECT_NEAR(fresnel_weight(0.0, eta), 1.0, 1e-12);
    double prev = -1;
    for (int i = 100; i >= 0; --i) {
      const double s = fresnel_weight(i / 100.0, eta);
      EXPECT_GE(s, prev);
      prev = s;
    }
    // mix(F0, 1, S) is the real Fresnel curve (what Cycles' interpolation reproduces for white F0).
    const double f0 = fresnel_dielectric(1.0, eta);
    for (double c : {0.05, 0.3, 0.7})
      EXPECT_NEAR(f0 + (1 - f0) * fresnel_weight(c, eta), fresnel_dielectric(c, eta), 1e-12);
  }
}

TEST(RetroFresnelTerms, TermValuesAreReciprocalAndMatchTheirFormulas) {
  const LobeModel m = terms_model(4, true, 1.5);
  ASSERT_EQ(m.n_terms(), 1 + 2 + 1 + 2);
  std::mt19937_64 rng(9);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int n = 0; n < 200; ++n) {
    double wi[3], wo[3];
    direction(u(rng) * 1.5, u(rng) * 2 * kPi, wi);
    direction(u(rng) * 1.5, 0, wo);
    double v[kMaxLobeTerms], r[kMaxLobeTerms];
    m.term_values(wi, wo, v);
    m.term_values(wo, wi, r);
    double h[3] = {wi[0] + wo[0], wi[1] + wo[1], wi[2] + wo[2]};
    const double len = std::sqrt(h[0] * h[0] + h[1] * h[1] + h[2] * h[2]);
    const double cos_d = (wi[0] * h[0] + wi[1] * h[1] + wi[2] * h[2]) / len;
    const double f0 = fresnel_dielectric(1.0, 1.5), s = (fresnel_dielectric(cos_d, 1.5) - f0) / (1 - f0);
    for (int t = 0; t < m.n_terms() - 1; ++t) EXPECT_NEAR(v[t], r[t], 1e-9 * (1 + v[t]));
    EXPECT_NEAR(v[2], oren_nayar_brdf(1.0, wi, wo), 1e-15);
    for (int k = 0; k < 2; ++k) EXPECT_NEAR(v[3 + k], ggx_brdf(m.alphas[k], wi, wo) * s, 1e-12 * (1 + v[3 + k]));
  }
}

TEST(RetroFresnelTerms, ModelAlbedoMatchesBruteForceAndFresnelTermsStayBelowTheirLobes) {
  const int W = 6;
  const LobeModel m = terms_model(W, true, 1.5);
  const auto alb = lobe_albedo(m, *make_fit_sample_set(W, 128, 64));
  for (int b = 0; b < W; ++b) {
    const double co = lobe_bin_centre(b, W);
    const double wo[3] = {std::sqrt(1 - co * co), 0, co};
    for (int c = 0; c < 3; ++c) {
      const double brute = albedo_brute_force(
          [&](const double* wi) {
            double rgb[3];
            m.eval(wi, wo, rgb);
            return rgb[c];
          },
          400);
      EXPECT_NEAR(alb[3 * b + c], brute, 0.01 * brute + 1e-4) << b << " " << c;
    }
    // A Fresnel term is its lobe times S in [0, 1]: its albedo is below the lobe's (energy bound).
    for (int k = 0; k < 2; ++k) {
      const auto lobe = [&](const double* wi) { return ggx_brdf(m.alphas[k], wi, wo); };
      const auto fres = [&](const double* wi) {
        double v[kMaxLobeTerms];
        m.term_values(wi, wo, v);
        return v[3 + k];
      };
      const double el = albedo_brute_force(lobe, 300), ef = albedo_brute_force(fres, 300);
      EXPECT_GT(ef, 0.0);
      EXPECT_LT(ef, el);
    }
  }
}

TEST(RetroFresnelTerms, FitRecoversTheirColoursAndBeatsGgxOnly) {
  const int W = 6;
  const LobeModel truth = terms_model(W, true, 1.5);
  const FitSamples s = sample_for_fit(truth, make_fit_sample_set(W, 24, 12));
  FitOptions opt;
  opt.n_lobes = 2;
  opt.match_albedo = false;
  opt.initial_alphas = truth.alphas;
  opt.max_evaluations = 0;
  const FitResult ggx = fit_lobes(s, opt);
  opt.retro = true;
  opt.fresnel_ior = 1.5;
  const FitResult with = fit_lobes(s, opt);
  ASSERT_TRUE(with.model.retro);
  ASSERT_EQ(with.model.fresnel_ior, 1.5);
  EXPECT_LT(with.relative_error, 1e-4);
  EXPECT_GT(ggx.relative_error, 10 * with.relative_error);
  for (int b = 0; b < W; ++b)
    for (int t = 0; t < truth.n_terms(); ++t)
      for (int c = 0; c < 3; ++c)
        EXPECT_NEAR(with.model.term(t, b)[c], truth.term(t, b)[c], 2e-3 * (1 + truth.term(t, b)[c])) << t << " " << b;
}

TEST(RetroFresnelTerms, BoundedFresnelColoursStayWithinTheBoundAndBetweenTheTwoFits) {
  const int W = 6;
  LobeModel truth = terms_model(W, false, 1.5);
  for (double& v : truth.fresnel) v *= 20;  // far above the bound
  const FitSamples s = sample_for_fit(truth, make_fit_sample_set(W, 24, 12));
  FitOptions opt;
  opt.n_lobes = 2;
  opt.match_albedo = false;
  opt.initial_alphas = truth.alphas;
  opt.max_evaluations = 0;
  const FitResult ggx = fit_lobes(s, opt);
  opt.fresnel_ior = 1.5;
  const FitResult free = fit_lobes(s, opt);
  opt.fresnel_max = 1.0;
  const FitResult bounded = fit_lobes(s, opt);
  double largest = 0;
  for (double v : bounded.model.fresnel) largest = std::max(largest, v);
  EXPECT_LE(largest, 1.0 + 1e-12);
  EXPECT_GT(largest, 0.99);  // the bound is active
  EXPECT_LT(free.objective, bounded.objective);
  EXPECT_LT(bounded.objective, ggx.objective);
  opt.fresnel_max = -1;
  EXPECT_THROW(fit_lobes(s, opt), InvalidArgument);
}

TEST(RetroFresnelTerms, RejectsBadIorSizesAndTheLut) {
  LobeModel m(1, 4);
  EXPECT_THROW(m.set_fresnel(0.5), InvalidArgument);
  EXPECT_THROW(m.set_fresnel(20.0), InvalidArgument);
  m.set_fresnel(1.5);
  m.set_retro(true);
  EXPECT_EQ(m.n_terms(), 4);
  m.check();
  EXPECT_THROW(lut_image(m, 1), InvalidArgument);  // no LUT layout for the retro term
  m.fresnel.pop_back();
  EXPECT_THROW(m.check(), InvalidArgument);
  FitOptions opt;
  opt.fresnel_ior = 1.0;
  const LobeModel truth = terms_model(4, false, 0);
  EXPECT_THROW(fit_lobes(sample_for_fit(truth, make_fit_sample_set(4, 8, 4)), opt), InvalidArgument);
}

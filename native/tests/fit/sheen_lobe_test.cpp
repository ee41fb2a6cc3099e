// The sheen (Ashikhmin velvet) lobe of the closure model: its BRDF against a formula written
// independently in angles, reciprocity, its albedo against a brute-force hemisphere integral, and
// the fit with the lobe on.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "brdfmix/base/error.h"
#include "brdfmix/brdf/merl_grid.h"
#include "brdfmix/fit/lobe_fit.h"
#include "brdfmix/fit/lobe_model.h"

using namespace brdfmix;

namespace {

constexpr double kPi = merl::kPi;

// Ashikhmin & Premoze's velvet as Cycles states it, in the angles theta_h (half vector to normal) and
// theta_d (half vector to wi): D = exp(-1 / (sigma^2 tan^2 theta_h)) / (pi sigma^2 sin^4 theta_h),
// G = min(1, 2 cos theta_h cos theta_i / cos theta_d, 2 cos theta_h cos theta_o / cos theta_d).
double velvet_oracle(double sigma, double theta_i, double theta_o, double theta_h, double theta_d) {
  const double s2 = sigma * sigma, t = std::tan(theta_h), sh = std::sin(theta_h);
  const double D = std::exp(-1.0 / (s2 * t * t)) / (kPi * s2 * std::pow(sh, 4));
  const double k = 2 * std::cos(theta_h) / std::cos(theta_d);
  const double G = std::min({1.0, k * std::cos(theta_i), k * std::cos(theta_o)});
  return D * G / (4 * std::cos(theta_i) * std::cos(theta_o));
}

void direction(double theta, double phi, double w[3]) {
  w[0] = std::sin(theta) * std::cos(phi);
  w[1] = std::sin(theta) * std::sin(phi);
  w[2] = std::cos(theta);
}

LobeModel sheen_model(int n_bins, double sigma) {
  LobeModel m(1, n_bins);
  m.alphas = {0.2};
  m.set_sheen(sigma);
  for (int b = 0; b < n_bins; ++b) {
    const double c = lobe_bin_centre(b, n_bins);
    const double d[3] = {0.3, 0.2, 0.1}, l[3] = {0.2, 0.2, 0.2}, s[3] = {0.5, 0.3, 0.6};
    for (int ch = 0; ch < 3; ++ch) {
      m.term(0, b)[ch] = d[ch];
      m.term(1, b)[ch] = l[ch];
      m.term(2, b)[ch] = s[ch] * (0.7 + 0.3 * c);
    }
  }
  return m;
}

}  // namespace

TEST(VelvetLobe, MatchesIndependentFormulaInAnglesAndIsReciprocal) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  int nonzero = 0;
  for (int n = 0; n < 500; ++n) {
    const double sigma = 0.05 + 0.95 * u(rng);
    double wi[3], wo[3];
    direction(u(rng) * 1.55, u(rng) * 2 * kPi, wi);
    direction(u(rng) * 1.55, 0, wo);
    double h[3] = {wi[0] + wo[0], wi[1] + wo[1], wi[2] + wo[2]};
    const double len = std::sqrt(h[0] * h[0] + h[1] * h[1] + h[2] * h[2]);
    const double theta_h = std::acos(h[2] / len);
    const double theta_d = std::acos((wi[0] * h[0] + wi[1] * h[1] + wi[2] * h[2]) / len);
    const double ref = velvet_oracle(sigma, std::acos(wi[2]), std::acos(wo[2]), theta_h, theta_d);
    const double got = velvet_brdf(sigma, wi, wo);
    EXPECT_NEAR(got, ref, 1e-9 * (1 + ref)) << "sigma " << sigma;
    EXPECT_NEAR(velvet_brdf(sigma, wo, wi), got, 1e-9 * (1 + got));
    nonzero += ref > 1e-6;
  }
  EXPECT_GT(nonzero, 250);  // the comparison is not vacuous
  // Cycles' zeros: below the horizon, and at h = n (the distribution vanishes there anyway).
  const double up[3] = {0, 0, 1}, down[3] = {0.6, 0, -0.8};
  EXPECT_EQ(velvet_brdf(0.5, up, up), 0.0);
  EXPECT_EQ(velvet_brdf(0.5, up, down), 0.0);
  // sigma below Cycles' 0.01 floor behaves as 0.01.
  double wi[3], wo[3];
  direction(1.2, 2.0, wi);
  direction(1.3, 0, wo);
  EXPECT_EQ(velvet_brdf(0.001, wi, wo), velvet_brdf(0.01, wi, wo));
}

TEST(VelvetLobe, ModelAlbedoMatchesBruteForceHemisphereIntegral) {
  // LobeModel::eval summed over a fine (theta_i, phi_i) midpoint grid, against lobe_albedo's
  // half-vector quadrature: two independent integrations of the same model.
  const int W = 8;
  for (double sigma : {0.1, 0.35, 1.0}) {
    const LobeModel m = sheen_model(W, sigma);
    const auto alb = lobe_albedo(m, *make_fit_sample_set(W, 128, 64));
    for (int b = 0; b < W; ++b) {
      const double co = lobe_bin_centre(b, W);
      const double wo[3] = {std::sqrt(1 - co * co), 0, co};
      const int nt = 600, np = 600;
      double acc[3] = {0, 0, 0};
      for (int i = 0; i < nt; ++i) {
        const double t = (i + 0.5) / nt * kPi / 2;
        for (int j = 0; j < np; ++j) {
          double wi[3], rgb[3];
          direction(t, (j + 0.5) / np * 2 * kPi, wi);
          m.eval(wi, wo, rgb);
          const double w = std::cos(t) * std::sin(t) * (kPi / 2 / nt) * (2 * kPi / np);
          for (int c = 0; c < 3; ++c) acc[c] += rgb[c] * w;
        }
      }
      for (int c = 0; c < 3; ++c)
        EXPECT_NEAR(alb[3 * b + c], acc[c], 0.01 * acc[c] + 1e-4) << "sigma " << sigma << " bin " << b << " ch " << c;
    }
  }
}

TEST(VelvetLobe, FitRecoversSheenColoursAtAGivenSigmaAndBeatsGgxOnly) {
  const int W = 8;
  const LobeModel truth = sheen_model(W, 0.35);
  const FitSamples s = sample_for_fit(truth, make_fit_sample_set(W, 24, 12));
  FitOptions opt;
  opt.n_lobes = 1;
  opt.match_albedo = false;
  const FitResult ggx = fit_lobes(s, opt);
  opt.sheen = true;
  opt.sheen_sigma = 0.35;
  opt.initial_alphas = {0.2};
  opt.max_evaluations = 0;
  const FitResult with = fit_lobes(s, opt);
  ASSERT_TRUE(with.model.has_sheen());
  EXPECT_EQ(with.model.sheen_sigma, 0.35);
  EXPECT_LT(with.relative_error, 1e-4);
  EXPECT_GT(ggx.relative_error, 10 * with.relative_error);
  for (int b = 0; b < W; ++b)
    for (int t = 0; t < 3; ++t)
      for (int c = 0; c < 3; ++c)
        EXPECT_NEAR(with.model.term(t, b)[c], truth.term(t, b)[c], 1e-3 * (1 + truth.term(t, b)[c])) << t << " " << b;
  // The searched sigma lands on a grid value whose fit is far better than GGX only.
  opt.sheen_sigma = 0;
  opt.initial_alphas.clear();
  opt.max_evaluations = 400;
  const FitResult searched = fit_lobes(s, opt);
  EXPECT_GE(searched.model.sheen_sigma, 0.05);
  EXPECT_LE(searched.model.sheen_sigma, 1.0);
  EXPECT_LT(searched.relative_error, 0.5 * ggx.relative_error);
}

TEST(VelvetLobe, RejectsSigmaOutOfRange) {
  LobeModel m(1, 4);
  EXPECT_THROW(m.set_sheen(-0.1), InvalidArgument);
  EXPECT_THROW(m.set_sheen(1.5), InvalidArgument);
  EXPECT_THROW(m.set_sheen(0.005), InvalidArgument);
  m.set_sheen(0.5);
  EXPECT_EQ(m.n_terms(), 3);
  m.sheen.pop_back();
  EXPECT_THROW(m.check(), InvalidArgument);
  FitOptions opt;
  opt.sheen = true;
  opt.sheen_sigma = 2.0;
  const LobeModel truth = sheen_model(4, 0.3);
  EXPECT_THROW(fit_lobes(sample_for_fit(truth, make_fit_sample_set(4, 8, 4)), opt), InvalidArgument);
}

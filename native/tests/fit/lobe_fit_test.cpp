// The lobe model (GGX as in Cycles) and its fit: physical invariants of the GGX lobe, the sample
// set's quadrature, NNLS against brute-force enumeration, recovery of a BRDF built inside the model
// family, energy capping, gaps in the data and bad input.
#include "brdfmix/fit/lobe_fit.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <random>

#include "brdfmix/base/error.h"
#include "brdfmix/brdf/merl_grid.h"
#include "brdfmix/brdf/tabular_brdf.h"
#include "brdfmix/fit/lobe_model.h"
#include "brdfmix/fit/nnls.h"

using namespace brdfmix;

namespace {

constexpr double kPi = merl::kPi;

// Independent GGX written from the formulas (Walter 2007 D, Heitz 2014 Lambda), in angles.
double ggx_oracle(double alpha, double theta_i, double theta_o, double cos_h, bool correlated) {
  const double a2 = alpha * alpha;
  const double D = a2 / (kPi * std::pow(cos_h * cos_h * (a2 - 1) + 1, 2));
  auto lambda = [&](double t) { return (-1 + std::sqrt(1 + a2 * std::tan(t) * std::tan(t))) / 2; };
  const double G =
      correlated ? 1 / (1 + lambda(theta_i) + lambda(theta_o)) : 1 / (1 + lambda(theta_i)) / (1 + lambda(theta_o));
  return D * G / (4 * std::cos(theta_i) * std::cos(theta_o));
}

LobeModel example_model(int n_bins) {
  LobeModel m(2, n_bins);
  m.alphas = {0.05, 0.3};
  for (int b = 0; b < n_bins; ++b) {
    const double c = lobe_bin_centre(b, n_bins);
    const double d[3] = {0.25, 0.18, 0.10}, l1[3] = {0.4, 0.35, 0.3}, l2[3] = {0.15, 0.2, 0.25};
    for (int ch = 0; ch < 3; ++ch) {
      m.term(0, b)[ch] = d[ch] * (0.8 + 0.2 * c);
      m.term(1, b)[ch] = l1[ch] * (1.0 + 0.4 * (1 - c) * (1 - c));  // Fresnel-like rise at grazing
      m.term(2, b)[ch] = l2[ch];
    }
  }
  return m;
}

// Tabulate an evaluator on the MERL grid at the bin angles (bin starts), phi_h = 0.
TabularBrdf tabulate(const BrdfEvaluator& f) {
  TabularBrdf t;
  for (int i = 0; i < merl::kThetaH; ++i)
    for (int j = 0; j < merl::kThetaD; ++j)
      for (int k = 0; k < merl::kPhiD; ++k) {
        double wi[3], wo[3], rgb[3];
        merl::directions_from_half_diff(merl::theta_h_of_bin(i), 0, merl::theta_d_of_bin(j), merl::phi_d_of_bin(k), wi,
                                        wo);
        const std::size_t s = merl::sample_index(i, j, k);
        if (wi[2] <= 0 || wo[2] <= 0) {
          t.valid[s] = 0;
          continue;
        }
        f.eval(wi, wo, rgb);
        for (int c = 0; c < 3; ++c) t.at(c, s) = float(rgb[c]);
      }
  return t;
}

}  // namespace

TEST(GgxLobe, MatchesIndependentFormulaBothSmithForms) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int n = 0; n < 200; ++n) {
    const double a = 0.01 + u(rng), ti = u(rng) * 1.5, to = u(rng) * 1.5, pd = u(rng) * 2 * kPi;
    const double wi[3] = {std::sin(ti) * std::cos(pd), std::sin(ti) * std::sin(pd), std::cos(ti)};
    const double wo[3] = {std::sin(to), 0, std::cos(to)};
    double h[3] = {wi[0] + wo[0], wi[1] + wo[1], wi[2] + wo[2]};
    const double ch = h[2] / std::sqrt(h[0] * h[0] + h[1] * h[1] + h[2] * h[2]);
    for (bool corr : {true, false}) {
      const double ref = ggx_oracle(a, ti, to, ch, corr);
      EXPECT_NEAR(ggx_brdf(a, wi, wo, corr ? SmithG::HeightCorrelated : SmithG::Separable), ref, 1e-10 * (1 + ref));
    }
    // Reciprocity.
    EXPECT_NEAR(ggx_brdf(a, wi, wo), ggx_brdf(a, wo, wi), 1e-9 * (1 + ggx_brdf(a, wi, wo)));
  }
}

TEST(GgxLobe, NormalDistributionIntegratesToOneAndAlbedoBelowOne) {
  // int D(h) cos_h d omega_h = 1 and single-scatter albedo <= 1, by a fine midpoint rule in angles.
  for (double a : {0.05, 0.2, 0.6, 1.0}) {
    const int n = 4000;
    double integral = 0;
    for (int j = 0; j < n; ++j) {
      const double t = (j + 0.5) / n * kPi / 2;
      const double ch = std::cos(t), a2 = a * a;
      const double D = a2 / (kPi * std::pow(ch * ch * (a2 - 1) + 1, 2));
      integral += D * ch * std::sin(t) * (kPi / 2 / n) * 2 * kPi;
    }
    EXPECT_NEAR(integral, 1.0, 2e-3) << "alpha " << a;
    auto set = make_fit_sample_set(8, 256, 128);
    LobeModel m(1, 8);
    m.alphas = {a};
    for (int b = 0; b < 8; ++b)
      for (int c = 0; c < 3; ++c) m.term(1, b)[c] = 1.0;
    const auto alb = lobe_albedo(m, *set);
    for (double v : alb) {
      EXPECT_LE(v, 1.0 + 2e-3) << "alpha " << a;
      EXPECT_GT(v, 0.3) << "alpha " << a;
    }
  }
}

TEST(FitSampleSet, QuadratureIntegratesCosineToPi) {
  auto set = make_fit_sample_set(32, 32, 16);
  for (int b = 0; b < set->n_bins; ++b) {
    double sum = 0;
    for (int s = set->bin_begin[b]; s < set->bin_begin[b + 1]; ++s) sum += set->weight[s] * set->wi[3 * s + 2];
    EXPECT_NEAR(sum, kPi, 0.03 * kPi) << "bin " << b;
  }
}

TEST(Nnls, MatchesBruteForceActiveSetEnumeration) {
  std::mt19937_64 rng(11);
  std::normal_distribution<double> g(0.0, 1.0);
  for (int trial = 0; trial < 300; ++trial) {
    const int n = 1 + trial % 5, m = n + 3 + trial % 7;
    Eigen::MatrixXd A(m, n);
    Eigen::VectorXd b(m);
    for (int i = 0; i < m; ++i) {
      b[i] = g(rng);
      for (int j = 0; j < n; ++j) A(i, j) = g(rng);
    }
    // Brute force: the best non-negative unconstrained solution over all supports.
    double best = std::numeric_limits<double>::infinity();
    Eigen::VectorXd xbest = Eigen::VectorXd::Zero(n);
    for (int mask = 0; mask < (1 << n); ++mask) {
      std::vector<int> idx;
      for (int j = 0; j < n; ++j)
        if (mask & (1 << j)) idx.push_back(j);
      Eigen::VectorXd x = Eigen::VectorXd::Zero(n);
      if (!idx.empty()) {
        Eigen::MatrixXd As(m, idx.size());
        for (std::size_t k = 0; k < idx.size(); ++k) As.col(k) = A.col(idx[k]);
        const Eigen::VectorXd xs = As.colPivHouseholderQr().solve(b);
        if ((xs.array() < 0).any()) continue;
        for (std::size_t k = 0; k < idx.size(); ++k) x[idx[k]] = xs[k];
      }
      const double e = (A * x - b).squaredNorm();
      if (e < best) {
        best = e;
        xbest = x;
      }
    }
    const Eigen::VectorXd x = nnls(A, b);
    EXPECT_TRUE((x.array() >= 0).all());
    EXPECT_NEAR((A * x - b).squaredNorm(), best, 1e-9 * (1 + best)) << "trial " << trial;
    EXPECT_LT((x - xbest).norm(), 1e-6) << "trial " << trial;
  }
}

TEST(Nnls, RejectsMismatchedShapes) {
  EXPECT_THROW(nnls(Eigen::MatrixXd::Zero(3, 2), Eigen::VectorXd::Zero(4)), InvalidArgument);
  EXPECT_THROW(nnls_normal(Eigen::MatrixXd::Zero(3, 2), Eigen::VectorXd::Zero(3)), InvalidArgument);
}

TEST(LobeModel, InterpolatesLinearlyBetweenNodesAndClampsAtEnds) {
  LobeModel m(0, 4);
  for (int b = 0; b < 4; ++b)
    for (int c = 0; c < 3; ++c) m.term(0, b)[c] = b + 10 * c;
  double d[3];
  m.colours_at(0.0, d, nullptr);  // below the first centre (0.125): clamped
  EXPECT_DOUBLE_EQ(d[0], 0.0);
  m.colours_at(1.0, d, nullptr);
  EXPECT_DOUBLE_EQ(d[0], 3.0);
  m.colours_at(0.5, d, nullptr);  // halfway between centres 0.375 and 0.625
  EXPECT_NEAR(d[0], 1.5, 1e-12);
  EXPECT_NEAR(d[2], 21.5, 1e-12);
}

// Every mapping has its minimum (zero) at an exact model, so each must recover one; Gauss-Newton
// for the log and linear mappings runs through the same code as the cube root's.
class LobeFitMapping : public ::testing::TestWithParam<brdfmix::ErrorMapping> {};

TEST_P(LobeFitMapping, RecoversModelFromExactSamples) {
  const LobeModel truth = example_model(8);
  auto set = make_fit_sample_set(8, 32, 16);
  const FitSamples s = sample_for_fit(truth, set);
  FitOptions opt;
  opt.n_lobes = 2;
  opt.alpha_tolerance = 1e-9;
  opt.max_evaluations = 2000;
  opt.mapping = GetParam();
  const FitResult r = fit_lobes(s, opt);
  ASSERT_EQ(r.model.alphas.size(), 2u);
  EXPECT_NEAR(r.model.alphas[0], 0.05, 1e-4 * 0.05);
  EXPECT_NEAR(r.model.alphas[1], 0.3, 1e-4 * 0.3);
  for (int t = 0; t < 3; ++t)
    for (int b = 0; b < 8; ++b)
      for (int c = 0; c < 3; ++c)
        EXPECT_NEAR(r.model.term(t, b)[c], truth.term(t, b)[c], 1e-4) << t << " " << b << " " << c;
  EXPECT_LT(r.relative_error, 1e-5);  // reported in the cube-root measure for every mapping
  EXPECT_TRUE(r.capped_bins.empty());
  EXPECT_TRUE(r.filled_bins.empty());
}

INSTANTIATE_TEST_SUITE_P(LobeFit, LobeFitMapping,
                         ::testing::Values(brdfmix::ErrorMapping::CubeRoot, brdfmix::ErrorMapping::Log,
                                           brdfmix::ErrorMapping::Linear));

// The mapping decides what the fit trades: on a BRDF outside the family, the linear (HDR) objective
// must fit the peak samples better than the cube root does, and the cube root the dim ones better.
TEST(LobeFit, LinearMappingFavoursThePeakCubeRootTheTails) {
  LobeModel truth = example_model(8);
  auto set = make_fit_sample_set(8, 32, 16);
  FitSamples s = sample_for_fit(truth, set);
  // Outside the family: a one-lobe fit of a two-lobe BRDF.
  FitOptions opt;
  opt.n_lobes = 1;
  opt.mapping = brdfmix::ErrorMapping::Linear;
  const FitResult lin = fit_lobes(s, opt);
  opt.mapping = brdfmix::ErrorMapping::CubeRoot;
  const FitResult cbr = fit_lobes(s, opt);
  // Split the samples at the median of the measured f cos: squared error of each fit in each half.
  std::vector<double> y;
  for (std::size_t i = 0; i < set->size(); ++i) y.push_back(s.values[3 * i] * set->wi[3 * i + 2]);
  std::vector<double> sorted = y;
  std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
  const double median = sorted[sorted.size() / 2];
  auto errors = [&](const LobeModel& m, double& bright, double& dim) {
    bright = dim = 0;
    for (int b = 0; b < set->n_bins; ++b)
      for (int i = set->bin_begin[b]; i < set->bin_begin[b + 1]; ++i) {
        double rgb[3];
        m.eval(&set->wi[3 * i], &set->wo[3 * b], rgb);
        const double d = (rgb[0] - s.values[3 * i]) * set->wi[3 * i + 2];
        if (y[i] > median)
          bright += set->weight[i] * d * d;  // absolute
        else
          dim += set->weight[i] * (d / std::max(y[i], 1e-12)) * (d / std::max(y[i], 1e-12));  // relative
      }
  };
  double lb, ld, cb, cd;
  errors(lin.model, lb, ld);
  errors(cbr.model, cb, cd);
  EXPECT_LT(lb, cb);  // absolute error where it is bright
  EXPECT_LT(cd, ld);  // relative error where it is dim
}

TEST(LobeFit, RecoversModelTabulatedOnMerlGrid) {
  const LobeModel truth = example_model(16);
  const TabularBrdf table = tabulate(truth);
  FitOptions opt;
  opt.n_lobes = 2;
  const FitResult r = fit_lobes(table, opt, 16);
  // Trilinear lookup between MERL bins blurs the lobes slightly: percent-level agreement.
  EXPECT_NEAR(r.model.alphas[0], 0.05, 0.05 * 0.05);
  EXPECT_NEAR(r.model.alphas[1], 0.3, 0.05 * 0.3);
  for (int b = 2; b < 16; ++b)
    for (int c = 0; c < 3; ++c) {
      EXPECT_NEAR(r.model.term(0, b)[c], truth.term(0, b)[c], 0.05 * truth.term(0, b)[c] + 0.01) << b;
      EXPECT_NEAR(r.model.term(1, b)[c], truth.term(1, b)[c], 0.08 * truth.term(1, b)[c] + 0.01) << b;
    }
  EXPECT_LT(r.relative_error, 0.02);
}

TEST(LobeFit, ConstantColourFitIsConstantAndNoBetter) {
  const LobeModel truth = example_model(8);
  auto set = make_fit_sample_set(8, 24, 12);
  const FitSamples s = sample_for_fit(truth, set);
  FitOptions opt;
  opt.n_lobes = 2;
  const FitResult vd = fit_lobes(s, opt);
  opt.view_dependent = false;
  const FitResult cc = fit_lobes(s, opt);
  for (int t = 0; t < 3; ++t)
    for (int b = 1; b < 8; ++b)
      for (int c = 0; c < 3; ++c) EXPECT_DOUBLE_EQ(cc.model.term(t, b)[c], cc.model.term(t, 0)[c]);
  EXPECT_LT(vd.objective, cc.objective);
  EXPECT_GT(cc.relative_error, 1e-3);  // the truth varies with the view: a constant cannot match
}

TEST(LobeFit, CapsAlbedoWhereMeasurementIsBelowOne) {
  // A Lambert BRDF of albedo 1.5 seen only where theta_i < 40 deg: the measured (valid-sample)
  // albedo stays below 1, the fitted Lambert term would have albedo 1.5 -> capped to 1.
  auto set = make_fit_sample_set(8, 32, 16);
  FitSamples s;
  s.set = set;
  s.values.assign(set->size() * 3, 0.0f);
  s.valid.assign(set->size(), 0);
  for (std::size_t i = 0; i < set->size(); ++i) {
    if (set->wi[3 * i + 2] < std::cos(40 * kPi / 180)) continue;
    s.valid[i] = 1;
    for (int c = 0; c < 3; ++c) s.values[3 * i + c] = float(1.5 / kPi);
  }
  FitOptions opt;
  opt.n_lobes = 0;
  const FitResult r = fit_lobes(s, opt);
  ASSERT_EQ(r.capped_bins.size(), 8u);
  for (int b = 0; b < 8; ++b) {
    for (int c = 0; c < 3; ++c) {
      EXPECT_LT(r.measured_albedo[3 * b + c], 1.0);
      EXPECT_NEAR(r.model_albedo[3 * b + c], 1.0, 1e-9);
    }
    // Quadrature albedo of a Lambert of albedo 1.5 is 1.5 * sum(w cos)/pi, within 3% of 1.5.
    EXPECT_NEAR(r.cap_factors[b], 1 / 1.5, 0.03 / 1.5);
  }
}

TEST(LobeFit, FillsViewBinsWithoutValidSamplesFromNeighbours) {
  const LobeModel truth = example_model(8);
  auto set = make_fit_sample_set(8, 24, 12);
  FitSamples s = sample_for_fit(truth, set);
  for (int i = set->bin_begin[0]; i < set->bin_begin[1]; ++i) s.valid[i] = 0;
  FitOptions opt;
  opt.n_lobes = 2;
  const FitResult r = fit_lobes(s, opt);
  ASSERT_EQ(r.filled_bins, std::vector<int>{0});
  EXPECT_TRUE(std::isnan(r.per_bin_error[0]));
  for (int t = 0; t < 3; ++t)
    for (int c = 0; c < 3; ++c) EXPECT_DOUBLE_EQ(r.model.term(t, 0)[c], r.model.term(t, 1)[c]);
}

TEST(LobeFit, CombinedSamplesEqualSamplesOfCombinedTable) {
  LobeModel a = example_model(4), b = example_model(4);
  b.alphas = {0.1, 0.5};
  for (double& v : b.diffuse) v *= 0.5;
  TabularBrdf ta = tabulate(a), tb = tabulate(b), tc;
  for (std::size_t i = 0; i < tc.values.size(); ++i) tc.values[i] = 0.3f * ta.values[i] + 0.7f * tb.values[i];
  tc.valid = ta.valid;
  auto set = make_fit_sample_set(4, 16, 8);
  const FitSamples sa = sample_for_fit(ta, set), sb = sample_for_fit(tb, set), sc = sample_for_fit(tc, set);
  const FitSamples mix = combine_fit_samples({&sa, &sb}, {0.3, 0.7});
  for (std::size_t i = 0; i < mix.values.size(); ++i)
    EXPECT_NEAR(mix.values[i], sc.values[i], 1e-5 * (1 + sc.values[i]));
  EXPECT_EQ(mix.valid, sc.valid);
}

TEST(LobeFit, RejectsBadInput) {
  auto set = make_fit_sample_set(4, 8, 4);
  TabularBrdf zero;
  EXPECT_THROW(fit_lobes(sample_for_fit(zero, set)), InvalidArgument);  // all zero
  TabularBrdf nan_table;
  nan_table.at(1, 12345) = std::numeric_limits<float>::quiet_NaN();
  try {
    sample_for_fit(nan_table, set);
    ADD_FAILURE() << "NaN accepted";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("12345"), std::string::npos) << e.what();
  }
  TabularBrdf negative;
  negative.at(0, 7) = -1.0f;
  EXPECT_THROW(sample_for_fit(negative, set), InvalidArgument);
  TabularBrdf none;
  std::fill(none.values.begin(), none.values.end(), 0.1f);
  std::fill(none.valid.begin(), none.valid.end(), uint8_t(0));
  EXPECT_THROW(fit_lobes(sample_for_fit(none, set)), InvalidArgument);  // nothing valid
  TabularBrdf ok;
  std::fill(ok.values.begin(), ok.values.end(), 0.1f);
  const FitSamples s = sample_for_fit(ok, set);
  FitOptions opt;
  opt.n_lobes = 5;
  EXPECT_THROW(fit_lobes(s, opt), InvalidArgument);
  opt.n_lobes = 2;
  opt.initial_alphas = {0.1};
  EXPECT_THROW(fit_lobes(s, opt), InvalidArgument);
  EXPECT_THROW(combine_fit_samples({&s}, {-1.0}), InvalidArgument);
  EXPECT_THROW(combine_fit_samples({&s}, {0.0}), InvalidArgument);
  EXPECT_THROW(combine_fit_samples({}, {}), InvalidArgument);
  EXPECT_THROW(make_fit_sample_set(0), InvalidArgument);
  FitSamples broken = s;
  broken.values.pop_back();
  EXPECT_THROW(fit_lobes(broken), InvalidArgument);
}

TEST(FitSampleSet, DefaultQuadratureMatchesFineQuadratureForGgxAlbedo) {
  // The default set (32 x 16 half-vector cells per view) against a 16x finer one: GGX lobe albedo
  // agrees to 1% for alpha >= 0.01 (below that the peak spans only a few theta_h rings).
  auto fine = make_fit_sample_set(8, 512, 128), def = make_fit_sample_set(8, 32, 16);
  for (double a : {0.01, 0.03, 0.1, 0.3, 1.0}) {
    LobeModel m(1, 8);
    m.alphas = {a};
    for (int b = 0; b < 8; ++b)
      for (int c = 0; c < 3; ++c) m.term(1, b)[c] = 1;
    const auto af = lobe_albedo(m, *fine), ad = lobe_albedo(m, *def);
    for (int b = 0; b < 8; ++b) EXPECT_NEAR(ad[3 * b] / af[3 * b], 1.0, 0.01) << "alpha " << a << " bin " << b;
  }
}

TEST(LobeFit, IgnoresTableSamplesOutsideTheValidMask) {
  // Garbage (1e3) stored in samples marked invalid (theta_d >= 80 deg) must not reach the fit.
  const LobeModel truth = example_model(16);
  TabularBrdf t = tabulate(truth);
  for (int i = 0; i < merl::kThetaH; ++i)
    for (int j = 80; j < merl::kThetaD; ++j)
      for (int k = 0; k < merl::kPhiD; ++k) {
        const std::size_t s = merl::sample_index(i, j, k);
        t.valid[s] = 0;
        for (int c = 0; c < 3; ++c) t.at(c, s) = 1e3f;
      }
  FitOptions opt;
  opt.n_lobes = 2;
  const FitResult r = fit_lobes(t, opt, 16);
  EXPECT_NEAR(r.model.alphas[0], 0.05, 0.05 * 0.05);
  EXPECT_NEAR(r.model.alphas[1], 0.3, 0.05 * 0.3);
  EXPECT_LT(r.relative_error, 0.02);
  for (double v : r.model_albedo) EXPECT_LT(v, 1.0);
}

namespace {

// Lambert plus a narrow Beckmann peak (no shadowing, constant Fresnel): outside the model family,
// with most of its energy in a small solid angle, where the cube-root objective gives up energy.
struct LambertBeckmann : public BrdfEvaluator {
  double diffuse[3] = {0.05, 0.04, 0.03}, peak[3] = {0.9, 0.7, 0.5}, alpha = 0.02;
  bool eval(const double wi[3], const double wo[3], double rgb[3]) const override {
    if (wi[2] <= 0 || wo[2] <= 0) return false;
    double h[3] = {wi[0] + wo[0], wi[1] + wo[1], wi[2] + wo[2]};
    const double n = std::sqrt(h[0] * h[0] + h[1] * h[1] + h[2] * h[2]);
    const double ch = h[2] / n, c2 = ch * ch, t2 = (1 - c2) / c2;
    const double D = std::exp(-t2 / (alpha * alpha)) / (kPi * alpha * alpha * c2 * c2);
    for (int c = 0; c < 3; ++c) rgb[c] = diffuse[c] / kPi + peak[c] * D / (4 * wi[2] * wo[2]);
    return true;
  }
};

// Directional albedo by brute force on a uniform (theta_h, phi_h) grid over the whole half-vector
// hemisphere (a different quadrature from the fit's sample set): d(omega_i) = 4 (wo.h) d(omega_h).
void brute_force_albedo(const BrdfEvaluator& f, double cos_o, double out[3]) {
  const double so = std::sqrt(1 - cos_o * cos_o), wo[3] = {so, 0, cos_o};
  const int nt = 3000, np = 600;
  out[0] = out[1] = out[2] = 0;
  for (int j = 0; j < nt; ++j) {
    const double th = (j + 0.5) / nt * (kPi / 2), dth = kPi / 2 / nt;
    for (int l = 0; l < np; ++l) {
      const double ph = (l + 0.5) / np * 2 * kPi, dph = 2 * kPi / np;
      const double h[3] = {std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph), std::cos(th)};
      const double d = wo[0] * h[0] + wo[1] * h[1] + wo[2] * h[2];
      if (d <= 0) continue;
      const double wi[3] = {2 * d * h[0] - wo[0], 2 * d * h[1] - wo[1], 2 * d * h[2] - wo[2]};
      double rgb[3];
      if (!f.eval(wi, wo, rgb)) continue;
      const double w = 4 * d * std::sin(th) * dth * dph * wi[2];
      for (int c = 0; c < 3; ++c) out[c] += w * rgb[c];
    }
  }
}

}  // namespace

TEST(LobeFit, MatchAlbedoKeepsAnExactFitExact) {
  // In-family BRDF: the fit is exact, so the rescale factors are 1 and the colours stay at 1e-4.
  const LobeModel truth = example_model(8);
  auto set = make_fit_sample_set(8, 32, 16);
  FitOptions opt;
  opt.n_lobes = 2;
  opt.alpha_tolerance = 1e-9;
  opt.max_evaluations = 2000;
  opt.match_albedo = true;
  const FitResult r = fit_lobes(sample_for_fit(truth, set), opt);
  for (double f : r.albedo_factors) EXPECT_NEAR(f, 1.0, 1e-4);
  for (int t = 0; t < 3; ++t)
    for (int b = 0; b < 8; ++b)
      for (int c = 0; c < 3; ++c) EXPECT_NEAR(r.model.term(t, b)[c], truth.term(t, b)[c], 1e-4) << t << " " << b;
}

TEST(LobeFit, MatchAlbedoReproducesBruteForceAlbedoOfASharpPeak) {
  const LambertBeckmann f;
  const int W = 8;
  auto set = make_fit_sample_set(W, 32, 16);
  const FitSamples s = sample_for_fit(f, set);
  FitOptions opt;
  opt.n_lobes = 2;
  opt.match_albedo = false;
  const FitResult plain = fit_lobes(s, opt);
  opt.match_albedo = true;
  const FitResult matched = fit_lobes(s, opt);
  double worst_plain = 0, worst_matched = 0;
  for (int b = 1; b < W; ++b) {  // node 0 (theta_o 86 deg) leaves the quadrature's accuracy
    double oracle[3];
    brute_force_albedo(f, lobe_bin_centre(b, W), oracle);
    for (int c = 0; c < 3; ++c) {
      ASSERT_LT(oracle[c], 1.0);
      EXPECT_LE(matched.model_albedo[3 * b + c], 1.0);
      worst_plain = std::max(worst_plain, std::abs(plain.model_albedo[3 * b + c] / oracle[c] - 1));
      worst_matched = std::max(worst_matched, std::abs(matched.model_albedo[3 * b + c] / oracle[c] - 1));
    }
  }
  EXPECT_LT(worst_matched, 0.01);             // the sample set's quadrature error on this peak
  EXPECT_GT(worst_plain, 2 * worst_matched);  // the plain cube-root fit does lose energy here
  // The shape (alphas) is the plain fit's: only the colours are rescaled.
  EXPECT_EQ(plain.model.alphas, matched.model.alphas);
}

TEST(LobeFit, MatchAlbedoNeverPushesAlbedoAboveOne) {
  // A near-white material (measured albedo just below 1): the rescale must not exceed 1 anywhere.
  LambertBeckmann f;
  for (int c = 0; c < 3; ++c) {
    f.diffuse[c] = 0.93;
    f.peak[c] = 0.06;
  }
  const int W = 8;
  auto set = make_fit_sample_set(W, 32, 16);
  FitOptions opt;
  opt.n_lobes = 2;
  const FitResult r = fit_lobes(sample_for_fit(f, set), opt);
  for (int b = 0; b < W; ++b)
    for (int c = 0; c < 3; ++c) {
      if (r.measured_albedo[3 * b + c] <= 1.0) {
        EXPECT_LE(r.model_albedo[3 * b + c], 1.0 + 1e-12) << b;
      }
    }
}

TEST(LobeFit, MatchAlbedoKeepsConstantColoursConstant) {
  const LambertBeckmann f;
  auto set = make_fit_sample_set(8, 24, 12);
  FitOptions opt;
  opt.n_lobes = 1;
  opt.view_dependent = false;
  const FitResult r = fit_lobes(sample_for_fit(f, set), opt);
  for (int t = 0; t < 2; ++t)
    for (int b = 1; b < 8; ++b)
      for (int c = 0; c < 3; ++c) EXPECT_DOUBLE_EQ(r.model.term(t, b)[c], r.model.term(t, 0)[c]);
}

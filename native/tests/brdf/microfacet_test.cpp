#include "brdfmix/brdf/microfacet.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "brdfmix/base/error.h"
#include "brdfmix/brdf/fresnel.h"
#include "test_util.h"

using namespace brdfmix;

namespace {
constexpr double kPi = 3.14159265358979323846;

// Composite Simpson on [a, b] with n (even) intervals.
template <class F>
double simpson(F f, double a, double b, int n) {
  const double h = (b - a) / n;
  double s = f(a) + f(b);
  for (int i = 1; i < n; ++i) s += f(a + i * h) * (i % 2 ? 4 : 2);
  return s * h / 3;
}
}  // namespace

TEST(Ggx, DistributionProjectsToUnitArea) {
  // integral D cos dw = 2 pi integral D(theta) cos sin dtheta; substitute t = tan^2 theta ... keep it
  // plain: theta = (pi/2) v^4 concentrates nodes at the peak so sharp lobes integrate accurately.
  for (double alpha : {0.003, 0.02, 0.1, 0.5, 1.0}) {
    const double integral = simpson(
        [&](double v) {
          const double th = (kPi / 2) * v * v * v * v, dth = (kPi / 2) * 4 * v * v * v;
          return 2 * kPi * ggx_d(alpha, std::cos(th)) * std::cos(th) * std::sin(th) * dth;
        },
        0.0, 1.0, 200000);
    EXPECT_NEAR(integral, 1.0, 1e-6) << "alpha " << alpha;
  }
}

TEST(Ggx, PeakValueAndClosedFormLambda) {
  EXPECT_NEAR(ggx_d(0.1, 1.0), 1 / (kPi * 0.01), 1e-9);
  EXPECT_DOUBLE_EQ(ggx_d(0.3, -0.2), 0.0);
  // alpha = 1 at 45 deg: Lambda = (sqrt(2) - 1) / 2, G1 = 2 / (1 + sqrt 2).
  EXPECT_NEAR(smith_lambda(1.0, std::cos(kPi / 4)), (std::sqrt(2.0) - 1) / 2, 1e-14);
  EXPECT_NEAR(smith_g1(1.0, std::cos(kPi / 4)), 2 / (1 + std::sqrt(2.0)), 1e-14);
  EXPECT_DOUBLE_EQ(smith_g1(0.5, 1.0), 1.0);
  EXPECT_DOUBLE_EQ(smith_g1(0.5, 0.0), 0.0);
}

TEST(Ggx, VisibleNormalsIntegrateToCosine) {
  // Masking consistency of D and G1 (Heitz 2014): integral G1(o) max(0, o.h) D(h) dh = cos theta_o.
  for (double alpha : {0.05, 0.3, 0.8})
    for (double theta_o : {0.0, 0.5, 1.0, 1.4}) {
      const double so = std::sin(theta_o), co = std::cos(theta_o);
      const int n_phi = 400;
      double total = 0;
      for (int j = 0; j < n_phi; ++j) {
        const double phi = (j + 0.5) * 2 * kPi / n_phi;
        total += simpson(
                     [&](double v) {
                       const double th = (kPi / 2) * v * v, dth = kPi * v;
                       const double oh = so * std::sin(th) * std::cos(phi) + co * std::cos(th);
                       return std::max(0.0, oh) * ggx_d(alpha, std::cos(th)) * std::sin(th) * dth;
                     },
                     0.0, 1.0, 4000) *
                 (2 * kPi / n_phi);
      }
      EXPECT_NEAR(smith_g1(alpha, co) * total, co, 2e-5) << "alpha " << alpha << " theta_o " << theta_o;
    }
}

TEST(Ggx, HeightCorrelatedBelowEachMaskingTerm) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(0.01, 1.0);
  for (int n = 0; n < 1000; ++n) {
    const double a = u(rng), ci = u(rng), co = u(rng);
    const double g2 = smith_g2_height_correlated(a, ci, co);
    EXPECT_LE(g2, smith_g1(a, ci) + 1e-15);
    EXPECT_LE(g2, smith_g1(a, co) + 1e-15);
    EXPECT_GE(g2, smith_g2_separable(a, ci, co) - 1e-15);  // correlation only removes double counting
  }
}

TEST(Ggx, ConductorLobeIsTheWalterFormula) {
  const Rgb n{0.18299, 0.42108, 1.3734}, k{3.4242, 2.3459, 1.7704};
  const double alpha = 0.2;
  GgxConductorBrdf brdf(alpha, n, k);
  const double wi[3] = {std::sin(0.3), 0, std::cos(0.3)};
  const double wo[3] = {-std::sin(0.5) * std::cos(0.2), -std::sin(0.5) * std::sin(0.2), std::cos(0.5)};
  double h[3];
  brdfmix_test::half_vector(wi, wo, h);
  const double cd = wi[0] * h[0] + wi[1] * h[1] + wi[2] * h[2];
  // Walter et al. 2007 eq. 20 (with the height-correlated G2), written out here independently.
  const double a2 = alpha * alpha, c2 = h[2] * h[2];
  const double d = a2 / (kPi * std::pow(c2 * (a2 - 1) + 1, 2));
  auto lam = [&](double c) { return 0.5 * (std::sqrt(1 + a2 * (1 - c * c) / (c * c)) - 1); };
  const double g = 1 / (1 + lam(wi[2]) + lam(wo[2]));
  double rgb[3];
  ASSERT_TRUE(brdf.eval(wi, wo, rgb));
  for (int c = 0; c < 3; ++c)
    EXPECT_NEAR(rgb[c], fresnel_conductor(cd, n[c], k[c]) * d * g / (4 * wi[2] * wo[2]), 1e-12);
  const double below[3] = {0.1, 0, -0.2};
  EXPECT_FALSE(brdf.eval(below, wo, rgb));
}

TEST(Ggx, RejectsBadParameters) {
  EXPECT_THROW(GgxConductorBrdf(0.0, {1, 1, 1}, {1, 1, 1}), InvalidArgument);
  EXPECT_THROW(GgxConductorBrdf(0.1, {1, -1, 1}, {1, 1, 1}), InvalidArgument);
  EXPECT_THROW(GgxDielectricBrdf(0.1, 0.9), InvalidArgument);
  try {
    GgxDielectricBrdf(-1, 1.5);
    FAIL();
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("alpha"), std::string::npos);
  }
}

#include "brdfmix/brdf/fresnel.h"

#include <gtest/gtest.h>

#include <cmath>
#include <complex>

using namespace brdfmix;

namespace {
constexpr double kPi = 3.14159265358979323846;

// Independent oracle: Fresnel equations with complex arithmetic (Born & Wolf), incident from air.
void complex_fresnel(double cos_i, std::complex<double> eta, double& rs, double& rp) {
  const std::complex<double> ci(cos_i, 0);
  const std::complex<double> sin2(1 - cos_i * cos_i, 0);
  const std::complex<double> ct = std::sqrt(1.0 - sin2 / (eta * eta));
  const std::complex<double> s = (ci - eta * ct) / (ci + eta * ct);
  const std::complex<double> p = (eta * ci - ct) / (eta * ci + ct);
  rs = std::norm(s);
  rp = std::norm(p);
}
}  // namespace

TEST(FresnelConductor, NormalIncidenceMatchesClosedForm) {
  const double ns[] = {0.18299, 0.42108, 1.3734, 2.9114, 1.3456, 0.15943};
  const double ks[] = {3.4242, 2.3459, 1.7704, 3.0893, 7.4746, 3.9291};
  for (int i = 0; i < 6; ++i) {
    const double n = ns[i], k = ks[i];
    const double expected = ((n - 1) * (n - 1) + k * k) / ((n + 1) * (n + 1) + k * k);
    EXPECT_NEAR(fresnel_conductor(1.0, n, k), expected, 1e-14) << "n=" << n << " k=" << k;
  }
}

TEST(FresnelConductor, MatchesComplexFresnelEquationsAtAllAngles) {
  const double ns[] = {0.27105, 0.67693, 3.1071, 1.5};
  const double ks[] = {3.6092, 2.6248, 3.3314, 0.0};
  for (int i = 0; i < 4; ++i)
    for (int a = 0; a <= 90; ++a) {
      const double c = std::cos(a * kPi / 180);
      double rs, rp;
      complex_fresnel(c, {ns[i], ks[i]}, rs, rp);
      EXPECT_NEAR(fresnel_conductor(c, ns[i], ks[i]), 0.5 * (rs + rp), 1e-12) << "angle " << a << " n " << ns[i];
    }
}

TEST(FresnelConductor, GrazingReflectsEverything) { EXPECT_NEAR(fresnel_conductor(0.0, 0.2, 3.4), 1.0, 1e-12); }

TEST(FresnelDielectric, NormalIncidenceAndGrazing) {
  for (double eta : {1.33, 1.5, 2.4}) {
    EXPECT_NEAR(fresnel_dielectric(1.0, eta), std::pow((eta - 1) / (eta + 1), 2), 1e-15);
    EXPECT_NEAR(fresnel_dielectric(0.0, eta), 1.0, 1e-12);
  }
}

TEST(FresnelDielectric, BrewsterAngleHasNoPPolarisedReflection) {
  for (double eta : {1.33, 1.5, 1.9}) {
    const double theta_b = std::atan(eta);
    double rs, rp;
    fresnel_dielectric_polarized(std::cos(theta_b), eta, rs, rp);
    EXPECT_NEAR(rp, 0.0, 1e-15) << eta;
    EXPECT_GT(rs, 0.01);
  }
}

TEST(FresnelDielectric, MatchesSnellFormulasAtKnownAngles) {
  // Textbook form with the refraction angle from Snell's law: rs = sin^2(ti-tt)/sin^2(ti+tt),
  // rp = tan^2(ti-tt)/tan^2(ti+tt).
  const double eta = 1.5;
  for (double deg : {10.0, 30.0, 45.0, 60.0, 75.0, 85.0}) {
    const double ti = deg * kPi / 180, tt = std::asin(std::sin(ti) / eta);
    const double rs = std::pow(std::sin(ti - tt) / std::sin(ti + tt), 2);
    const double rp = std::pow(std::tan(ti - tt) / std::tan(ti + tt), 2);
    double s, p;
    fresnel_dielectric_polarized(std::cos(ti), eta, s, p);
    EXPECT_NEAR(s, rs, 1e-13) << deg;
    EXPECT_NEAR(p, rp, 1e-13) << deg;
    EXPECT_NEAR(fresnel_dielectric(std::cos(ti), eta), 0.5 * (rs + rp), 1e-13);
  }
  // A classic value: glass at 45 deg reflects 5.0 % unpolarised (rs = 0.0920, rp = 0.0085).
  double s, p;
  fresnel_dielectric_polarized(std::cos(kPi / 4), 1.5, s, p);
  EXPECT_NEAR(s, 0.0920, 1e-4);
  EXPECT_NEAR(p, 0.00847, 1e-4);
}

TEST(FresnelDielectric, TotalInternalReflectionBeyondCriticalAngle) {
  const double eta = 1 / 1.5;  // glass -> air
  const double critical = std::asin(eta);
  EXPECT_DOUBLE_EQ(fresnel_dielectric(std::cos(critical + 0.01), eta), 1.0);
  EXPECT_LT(fresnel_dielectric(std::cos(critical - 0.05), eta), 1.0);
}

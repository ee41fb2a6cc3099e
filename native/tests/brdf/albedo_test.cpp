#include "brdfmix/brdf/albedo.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "brdfmix/base/error.h"
#include "brdfmix/base/parallel.h"
#include "brdfmix/brdf/diffuse.h"
#include "brdfmix/brdf/microfacet.h"
#include "test_util.h"

using namespace brdfmix;

namespace {
constexpr double kPi = 3.14159265358979323846;

// f = D(h) cos_h / (4 |wo.h| cos_i): its albedo is the integral of D cos_h over the half vectors
// whose reflection is above the horizon.
struct ProjectedGgx : BrdfEvaluator {
  double alpha;
  explicit ProjectedGgx(double a) : alpha(a) {}
  bool eval(const double wi[3], const double wo[3], double rgb[3]) const override {
    double h[3];
    const double oh = brdfmix_test::half_vector(wi, wo, h);
    rgb[0] = rgb[1] = rgb[2] = ggx_d(alpha, h[2]) * h[2] / (4 * oh * wi[2]);
    return true;
  }
};

// Brute force: midpoint rule over wi in (theta_i, phi_i), n_theta x 2 n_theta cells.
std::array<double, 3> brute_force_albedo(const BrdfEvaluator& f, double theta_o, int n_theta) {
  const double wo[3] = {std::sin(theta_o), 0, std::cos(theta_o)};
  const int n_phi = 2 * n_theta;
  const double dt = (kPi / 2) / n_theta, dp = 2 * kPi / n_phi;
  std::vector<std::array<double, 3>> rows(n_theta);
  parallel_for(n_theta, [&](std::size_t b, std::size_t e) {
    for (std::size_t i = b; i < e; ++i) {
      const double t = (i + 0.5) * dt, st = std::sin(t), ct = std::cos(t);
      std::array<double, 3> acc{0, 0, 0};
      for (int j = 0; j < n_phi; ++j) {
        const double p = (j + 0.5) * dp;
        const double wi[3] = {st * std::cos(p), st * std::sin(p), ct};
        double v[3];
        if (!f.eval(wi, wo, v)) continue;
        for (int c = 0; c < 3; ++c) acc[c] += v[c] * ct * st * dt * dp;
      }
      rows[i] = acc;
    }
  });
  std::array<double, 3> total{0, 0, 0};
  for (const auto& r : rows)
    for (int c = 0; c < 3; ++c) total[c] += r[c];
  return total;
}
}  // namespace

TEST(DirectionalAlbedo, LambertIsRhoAtEveryAngle) {
  const LambertBrdf lambert({0.2, 0.5, 0.9});
  for (double deg = 0; deg < 90; deg += 2.5) {
    const auto a = directional_albedo(lambert, deg * kPi / 180, 64);
    EXPECT_NEAR(a[0], 0.2, 1e-10) << deg;
    EXPECT_NEAR(a[1], 0.5, 1e-10) << deg;
    EXPECT_NEAR(a[2], 0.9, 1e-10) << deg;
  }
  EXPECT_NEAR(directional_albedo(lambert, 89.9 * kPi / 180, 64)[2], 0.9, 1e-12);
  EXPECT_NEAR(directional_albedo(lambert, 89.99 * kPi / 180, 64)[2], 0.9, 1e-12);
  // The smallest rule (3 x 2 nodes per panel) is still within 1e-6.
  EXPECT_NEAR(directional_albedo(lambert, 89.9 * kPi / 180, 16)[2], 0.9, 1e-6);
}

TEST(DirectionalAlbedo, GgxDistributionIntegralMatchesClosedForm) {
  // At normal view the valid half vectors are theta_h < pi/4, and the GGX projected-area CDF is
  // P(theta) = tan^2 / (alpha^2 + tan^2) (= 1 / (1 + alpha^2) at pi/4), for sharp and wide lobes.
  for (double alpha : {1e-4, 1e-3, 0.01, 0.1, 0.5, 1.0}) {
    const auto a = directional_albedo(ProjectedGgx(alpha), 0.0, 64);
    EXPECT_NEAR(a[0], 1 / (1 + alpha * alpha), 1e-7) << "alpha " << alpha;
  }
}

TEST(DirectionalAlbedo, MatchesBruteForceOnASharpConductor) {
  // Polished gold: alpha = 0.12^2 = 0.0144, a lobe ~0.03 rad wide.
  const GgxConductorBrdf gold(0.0144, {0.18299, 0.42108, 1.3734}, {3.4242, 2.3459, 1.7704});
  for (double theta_o : {0.2, 1.0, 1.45}) {
    const auto q = directional_albedo(gold, theta_o, 64);
    const auto b = brute_force_albedo(gold, theta_o, 2400);
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(q[c], b[c], 2e-4 * b[c]) << "theta_o " << theta_o << " c " << c;
  }
}

TEST(DirectionalAlbedo, MatchesBruteForceOnARoughDiffuseModel) {
  const OrenNayarBrdf on({0.8, 0.5, 0.3}, 0.6);
  for (double theta_o : {0.0, 0.7, 1.3}) {
    const auto q = directional_albedo(on, theta_o, 64);
    const auto b = brute_force_albedo(on, theta_o, 800);
    // Oren-Nayar has kinks (max(0, cos dphi), max(cos_i, cos_o)) that limit both rules to O(h^2).
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(q[c], b[c], 3e-5) << theta_o;
  }
}

TEST(DirectionalAlbedo, ConvergesWithResolution) {
  const GgxDielectricBrdf coat(0.002, 1.5);
  const auto fine = directional_albedo(coat, 0.6, 256);
  const auto coarse = directional_albedo(coat, 0.6, 64);
  EXPECT_NEAR(coarse[0], fine[0], 1e-6);
  // A perfectly smooth interface reflects F(theta_o); at alpha = 0.002 the albedo is within 1e-3 of it
  // (the shadowing of so narrow a lobe is negligible at 34 deg).
  EXPECT_NEAR(fine[0], 0.042816, 1e-3);  // Snell: (rs + rp) / 2 at 34.4 deg, eta 1.5
}

TEST(DirectionalAlbedo, RejectsBadArguments) {
  const LambertBrdf lambert({0.5, 0.5, 0.5});
  EXPECT_THROW(directional_albedo(lambert, -0.1, 64), InvalidArgument);
  EXPECT_THROW(directional_albedo(lambert, kPi / 2, 64), InvalidArgument);
  EXPECT_THROW(directional_albedo(lambert, 0.3, 4), InvalidArgument);
  EXPECT_THROW(max_directional_albedo(lambert, 1, 16), InvalidArgument);
  try {
    directional_albedo(lambert, 2.0, 64);
    FAIL();
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("theta_o"), std::string::npos);
  }
}

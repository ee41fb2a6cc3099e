// FitOptions::theta_d_weight_power on a real MERL material: the fit with the option equals the
// solid-angle fit on a copy of the sample set whose weights the test multiplies by its own
// m_s = clamp(sin(2 theta_d), floor, 1)^(-power) (theta_d from the angle between wi and wo, not the
// half vector the code uses); the reported objective and albedos keep the solid angle; power 0 is
// bit-identical to the default; bad values throw.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <string>

#include "brdfmix/base/error.h"
#include "brdfmix/fit/lobe_fit.h"
#include "brdfmix/io/nbrdf.h"

using namespace brdfmix;

namespace {

const std::string kData = BRDFMIX_SHARED_DATA;

const FitSamples& red_plastic() {
  static const FitSamples s =
      sample_for_fit(open_nbrdf_material(kData + "/merl_nbrdf/red-plastic.h5")->table(), make_fit_sample_set(32));
  return s;
}

// The samples on a copy of their set whose weights are multiplied by m_s (2 theta_d = the angle
// between wi and wo).
FitSamples premultiplied(const FitSamples& s, double power, double floor) {
  auto set = std::make_shared<FitSampleSet>(*s.set);
  for (int b = 0; b < set->n_bins; ++b)
    for (int i = set->bin_begin[b]; i < set->bin_begin[b + 1]; ++i) {
      double dot = 0;
      for (int k = 0; k < 3; ++k) dot += set->wi[3 * i + k] * set->wo[3 * b + k];
      const double two_theta_d = std::acos(std::clamp(dot, -1.0, 1.0));
      set->weight[i] *= std::pow(std::clamp(std::sin(two_theta_d), floor, 1.0), -power);
    }
  FitSamples out = s;
  out.set = set;
  return out;
}

double largest_relative_difference(const std::vector<double>& a, const std::vector<double>& b) {
  EXPECT_EQ(a.size(), b.size());
  double worst = 0, scale = 0;
  for (double v : a) scale = std::max(scale, std::abs(v));
  for (std::size_t i = 0; i < a.size() && i < b.size(); ++i) worst = std::max(worst, std::abs(a[i] - b[i]));
  return worst / scale;
}

// The colour solve stops once a Gauss-Newton step gains less than 1e-12 of the objective, so fits of
// one objective through differently rounded weights agree to ~1e-8 in the colours.
constexpr double kSameFit = 1e-7;

FitOptions fixed_alphas() {
  FitOptions o;
  o.smith = SmithG::Separable;
  o.initial_alphas = {0.05, 0.2, 0.7};
  o.max_evaluations = 0;  // the colour solve only
  return o;
}

}  // namespace

TEST(ThetaDWeight, MultipliesTheObjectiveWeights) {
  const FitSamples& s = red_plastic();
  for (double power : {0.5, 1.0}) {
    const FitSamples weighted = premultiplied(s, power, 0.1);
    FitOptions o = fixed_alphas();
    o.match_albedo = false;  // rescales by the albedo, which keeps the solid angle (checked below)
    FitOptions with = o;
    with.theta_d_weight_power = power;
    const FitResult r = fit_lobes(s, with);
    const FitResult oracle = fit_lobes(weighted, o);  // the solid-angle fit on the multiplied weights
    // The cap would use the multiplied weights too.
    ASSERT_TRUE(r.capped_bins.empty() && oracle.capped_bins.empty());
    EXPECT_LT(largest_relative_difference(r.model.diffuse, oracle.model.diffuse), kSameFit) << power;
    EXPECT_LT(largest_relative_difference(r.model.lobes, oracle.model.lobes), kSameFit) << power;
    // It moves the fit: not the solid-angle one, which is better in its own measure and worse in the weighted one.
    const FitResult plain = fit_lobes(s, o);
    EXPECT_GT(largest_relative_difference(r.model.lobes, plain.model.lobes), 1e-3) << power;
    EXPECT_GT(r.objective, plain.objective) << power;
    EXPECT_LT(lobe_objective(r.model, weighted), lobe_objective(plain.model, weighted)) << power;
    // The reported objective and the albedos are the solid-angle ones.
    EXPECT_DOUBLE_EQ(r.objective, lobe_objective(r.model, s)) << power;
    const std::vector<double> albedo = lobe_albedo(r.model, *s.set);
    EXPECT_LT(largest_relative_difference(r.model_albedo, albedo), 1e-12) << power;
    EXPECT_EQ(r.measured_albedo, plain.measured_albedo) << power;
  }
  // match_albedo keeps the solid angle: the model's albedo equals the measured one, in the solid angle.
  FitOptions matched = fixed_alphas();
  matched.theta_d_weight_power = 1.0;
  const FitResult m = fit_lobes(s, matched);
  ASSERT_TRUE(m.capped_bins.empty());
  EXPECT_LT(largest_relative_difference(m.model_albedo, m.measured_albedo), 1e-12);
  // The alpha search minimises the same objective: a cold fit picks the oracle's alphas.
  FitOptions cold;
  cold.smith = SmithG::Separable;
  FitOptions with = cold;
  with.theta_d_weight_power = 1.0;
  const FitResult r = fit_lobes(s, with), oracle = fit_lobes(premultiplied(s, 1.0, 0.1), cold);
  EXPECT_LT(largest_relative_difference(r.model.alphas, oracle.model.alphas), 1e-6);
  EXPECT_GT(largest_relative_difference(r.model.alphas, fit_lobes(s, cold).model.alphas), 1e-3);
}

TEST(ThetaDWeight, FloorBoundsTheMultiplier) {
  const FitSamples& s = red_plastic();
  FitOptions plain = fixed_alphas();
  plain.match_albedo = false;
  FitOptions o = plain;
  o.theta_d_weight_power = 1.0;
  const FitResult default_floor = fit_lobes(s, o);
  o.theta_d_weight_floor = 0.5;
  const FitResult r = fit_lobes(s, o);
  const FitResult oracle = fit_lobes(premultiplied(s, 1.0, 0.5), plain);
  EXPECT_LT(largest_relative_difference(r.model.lobes, oracle.model.lobes), kSameFit);
  EXPECT_GT(largest_relative_difference(r.model.lobes, default_floor.model.lobes), 1e-4);  // the floor matters
}

TEST(ThetaDWeight, PowerZeroIsBitIdenticalToTheDefault) {
  const FitSamples& s = red_plastic();
  FitOptions base;
  base.smith = SmithG::Separable;
  FitOptions zero = base;
  zero.theta_d_weight_power = 0;
  zero.theta_d_weight_floor = 0.7;  // ignored at power 0
  const FitResult a = fit_lobes(s, base), b = fit_lobes(s, zero);
  EXPECT_EQ(a.model.alphas, b.model.alphas);
  EXPECT_EQ(a.model.diffuse, b.model.diffuse);
  EXPECT_EQ(a.model.lobes, b.model.lobes);
  EXPECT_EQ(a.objective, b.objective);
  EXPECT_EQ(a.model_albedo, b.model_albedo);
  EXPECT_EQ(a.evaluations, b.evaluations);
}

TEST(ThetaDWeight, RejectsBadValues) {
  const FitSamples& s = red_plastic();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (double power : {-0.1, 2.5, nan}) {
    FitOptions o = fixed_alphas();
    o.theta_d_weight_power = power;
    EXPECT_THROW(fit_lobes(s, o), InvalidArgument) << power;
  }
  for (double floor : {0.0, -0.1, 1.5, nan}) {
    FitOptions o = fixed_alphas();
    o.theta_d_weight_power = 1.0;
    o.theta_d_weight_floor = floor;
    EXPECT_THROW(fit_lobes(s, o), InvalidArgument) << floor;
  }
}

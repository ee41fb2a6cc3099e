#pragma once
// Combining lobes: a weighted sum, and a layer (clear coat, sheen) over a base with an
// energy-conserving, reciprocal coupling (in the spirit of Kelemen & Szirmay-Kalos 2001):
//   f = f_top + f_base (1 - E(mu_i)) (1 - E(mu_o)) / (1 - E_ref)   per channel,
// where E(mu) is the top lobe's directional albedo, tabulated at construction on 129 nodes uniform
// in sqrt(mu), mu = cos(theta), by directional_albedo (resolution 32, in parallel), interpolated linearly in sqrt(mu).
// The factor is symmetric in (wi, wo), so f is reciprocal when f_top and f_base are.
//  - Over a Lambertian base of albedo rho, E_ref = E_avg = integral of 2 E(mu) mu dmu of the
//    interpolated E (exact for a piecewise-linear E): the base then contributes exactly
//    (1 - E(mu_o)) rho, so the albedo is E(mu_o) + (1 - E(mu_o)) rho <= 1.
//  - Over any other base with albedo <= 1, E_ref = E_min (the smallest node value): since
//    (1 - E(mu_i)) <= (1 - E_min), the base contributes <= (1 - E(mu_o)) times its albedo, so the
//    total stays <= 1 (slightly darker than the exact coupling; no guess at the base's shape).
// Both bounds hold up to the interpolation error of E between nodes (5e-5 at 88 deg for a coat of alpha 0.01, checked
// in layered_test): a base of albedo exactly 1 can exceed 1 by that much; the catalogue's bases stay <= 0.9.
#include <memory>
#include <vector>

#include "brdfmix/brdf/microfacet.h"

namespace brdfmix {

using EvaluatorPtr = std::shared_ptr<const BrdfEvaluator>;

/// f = sum_j w_j * f_j (per-channel weights). The albedo is <= sum_j w_j * albedo_j, so weights whose
/// sum is <= 1 keep a sum of energy-conserving lobes energy-conserving.
class SumBrdf : public BrdfEvaluator {
 public:
  struct Term {
    Rgb weight;
    EvaluatorPtr lobe;
  };
  /// @param[in] terms  #T lobes with non-negative weights; throws InvalidArgument if empty or a
  ///                   weight is negative or the per-channel weight sum exceeds 1
  explicit SumBrdf(std::vector<Term> terms);
  bool eval(const double wi[3], const double wo[3], double rgb[3]) const override;

 private:
  std::vector<Term> terms_;
};

class LayeredBrdf : public BrdfEvaluator {
 public:
  static constexpr int kNodes = 129;
  /// A top lobe over a Lambertian base of albedo rho (exact E_avg coupling).
  static std::shared_ptr<LayeredBrdf> over_lambert(EvaluatorPtr top, const Rgb& rho);
  /// A top lobe over any energy-conserving base (E_min coupling).
  static std::shared_ptr<LayeredBrdf> over(EvaluatorPtr top, EvaluatorPtr base);

  bool eval(const double wi[3], const double wo[3], double rgb[3]) const override;
  /// The interpolated top albedo E(mu) for channel c (mu in [0, 1]).
  double top_albedo(int c, double mu) const;
  /// 1 - E_ref per channel (the coupling's denominator).
  const Rgb& denominator() const { return denom_; }

 private:
  LayeredBrdf(EvaluatorPtr top, EvaluatorPtr base, bool lambert_base);
  EvaluatorPtr top_, base_;
  std::vector<double> e_[3];  // #kNodes per channel
  Rgb denom_{};
};

}  // namespace brdfmix

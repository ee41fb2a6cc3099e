#pragma once
// Diffuse reflection: Lambert and Oren-Nayar (1994, the "qualitative" model). Both are symmetric
// in (wi, wo), hence reciprocal.
#include "brdfmix/brdf/microfacet.h"

namespace brdfmix {

/// f = rho / pi. Albedo rho exactly (per channel).
class LambertBrdf : public BrdfEvaluator {
 public:
  /// @param[in] rho  diffuse albedo per channel, each in [0, 1]
  explicit LambertBrdf(const Rgb& rho);
  bool eval(const double wi[3], const double wo[3], double rgb[3]) const override;

 private:
  Rgb rho_;
};

/// Qualitative Oren-Nayar: f = s rho / pi (A + B max(0, cos(phi_i - phi_o)) sin(max theta) tan(min theta)),
/// A = 1 - 0.5 sigma^2 / (sigma^2 + 0.33), B = 0.45 sigma^2 / (sigma^2 + 0.09).
/// The closed form does not bound the albedo at grazing views, so at construction the white model's
/// largest directional albedo M (max_directional_albedo, 46 angles, resolution 32) is measured and
/// s = min(1, 0.998 / M); s depends only on sigma (deterministic).
class OrenNayarBrdf : public BrdfEvaluator {
 public:
  /// @param[in] rho    albedo per channel in [0, 1]
  /// @param[in] sigma  facet slope deviation (radians, >= 0; 0 = Lambert)
  OrenNayarBrdf(const Rgb& rho, double sigma);
  bool eval(const double wi[3], const double wo[3], double rgb[3]) const override;
  /// The normalisation factor s applied (1 when the unnormalised model already conserves energy).
  double normalisation() const { return scale_; }

 private:
  Rgb rho_;
  double a_, b_, scale_ = 1;
};

/// Checks every channel of an albedo-like colour is in [0, 1]; throws InvalidArgument naming `what`.
void check_unit_rgb(const Rgb& c, const char* what);

}  // namespace brdfmix

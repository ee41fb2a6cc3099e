#pragma once
// Cloth lobes: the "Charlie" sheen of Estevez & Kulla 2017 (Production Friendly Microfacet Sheen
// BRDF) for the soft grazing highlight of fibres, and a retro-reflection lobe around wi = wo
// (the top rows of the image slice) seen on velvet and other pile fabrics.
#include "brdfmix/brdf/microfacet.h"

namespace brdfmix {

/// f = s c D_charlie(alpha; theta_h) V(wi, wo), with
/// D_charlie = (2 + 1/alpha) sin(theta_h)^(1/alpha) / (2 pi) and Neubelt & Pettineo's (2013)
/// visibility V = 1 / (4 (cos_i + cos_o - cos_i cos_o)) (symmetric, hence reciprocal).
/// Neither term bounds the albedo, so at construction the white lobe's largest directional albedo
/// M is measured (max_directional_albedo, 46 angles, resolution 32) and s = min(1, 0.998 / M).
class CharlieSheenBrdf : public BrdfEvaluator {
 public:
  /// @param[in] color  sheen colour per channel in [0, 1]
  /// @param[in] alpha  sheen roughness in (0, 1]
  CharlieSheenBrdf(const Rgb& color, double alpha);
  bool eval(const double wi[3], const double wo[3], double rgb[3]) const override;
  double normalisation() const { return scale_; }

 private:
  Rgb color_;
  double alpha_, scale_ = 1;
};

/// Charlie sheen distribution D(alpha; cos_h) above (normalised: integral of D cos_h dwh = 1).
double charlie_d(double alpha, double cos_h);

/// Retro-reflection lobe f = c (m + 1) / (2 pi) max(0, wi . wo)^m. Symmetric in (wi, wo); the
/// integral of (wi . wo)^m over the hemisphere of wi around wo is 2 pi / (m + 1) and cos_i <= 1, so the
/// albedo is <= c by construction (no normalisation needed).
class RetroReflectionBrdf : public BrdfEvaluator {
 public:
  /// @param[in] color     lobe albedo bound per channel in [0, 1]
  /// @param[in] exponent  m >= 1 (larger = narrower)
  RetroReflectionBrdf(const Rgb& color, double exponent);
  bool eval(const double wi[3], const double wo[3], double rgb[3]) const override;

 private:
  Rgb color_;
  double exponent_, norm_;
};

}  // namespace brdfmix

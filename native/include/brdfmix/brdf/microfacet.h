#pragma once
// GGX (Trowbridge-Reitz) microfacet reflection with Smith masking-shadowing, as in Walter et al.
// 2007, "Microfacet models for refraction through rough surfaces". alpha is the GGX width; the
// Blender/Disney convention is alpha = roughness^2 (Cycles' Glossy GGX), used by the catalogue.
// The BRDF models below use the height-correlated Smith G2 = 1 / (1 + Lambda_i + Lambda_o)
// (Heitz 2014), which is <= G1(o) and therefore keeps the single-scattering albedo <= max F <= 1.
#include <array>

#include "brdfmix/brdf/brdf_evaluator.h"

namespace brdfmix {

using Rgb = std::array<double, 3>;

/// GGX normal distribution D(h) = alpha^2 / (pi (cos_h^2 (alpha^2 - 1) + 1)^2), normalised so that
/// the integral of D(h) cos(theta_h) over the hemisphere is 1. 0 for cos_h <= 0.
/// @param[in] alpha  GGX width (> 0)
/// @param[in] cos_h  cosine between the half vector and the normal
double ggx_d(double alpha, double cos_h);

/// Smith Lambda of GGX: (sqrt(1 + alpha^2 tan^2 theta) - 1) / 2.
double smith_lambda(double alpha, double cos_theta);

/// Smith monodirectional masking G1 = 1 / (1 + Lambda) = 2 / (1 + sqrt(1 + alpha^2 tan^2 theta)).
/// @param[in] cos_theta  cosine between the direction and the normal (0 for cos <= 0)
double smith_g1(double alpha, double cos_theta);

/// Height-correlated masking-shadowing 1 / (1 + Lambda(i) + Lambda(o)).
double smith_g2_height_correlated(double alpha, double cos_i, double cos_o);

/// Separable masking-shadowing G1(i) G1(o) (Walter et al. 2007; Cycles before 4.0).
double smith_g2_separable(double alpha, double cos_i, double cos_o);

/// D G2 / (4 cos_i cos_o) for unit directions above the surface (the Fresnel-free GGX lobe).
/// Returns 0 when either direction is at or below the horizon.
double ggx_lobe(double alpha, const double wi[3], const double wo[3], double* cos_d = nullptr);

/// A rough conductor: F_conductor(n, k; wi.h) D G2 / (4 cos_i cos_o) per channel, with the complex
/// index (n, k) given at the three channel wavelengths.
class GgxConductorBrdf : public BrdfEvaluator {
 public:
  /// @param[in] alpha  GGX width (> 0)
  /// @param[in] n      real index per channel (R, G, B)
  /// @param[in] k      extinction per channel
  GgxConductorBrdf(double alpha, const Rgb& n, const Rgb& k);
  bool eval(const double wi[3], const double wo[3], double rgb[3]) const override;

 private:
  double alpha_;
  Rgb n_, k_;
};

/// The reflection lobe of a rough dielectric interface (a clear coat, a plastic's surface):
/// F_dielectric(eta; wi.h) D G2 / (4 cos_i cos_o), grey.
class GgxDielectricBrdf : public BrdfEvaluator {
 public:
  /// @param[in] alpha  GGX width (> 0)
  /// @param[in] eta    relative index of the material (> 1, e.g. 1.5)
  GgxDielectricBrdf(double alpha, double eta);
  bool eval(const double wi[3], const double wo[3], double rgb[3]) const override;

 private:
  double alpha_, eta_;
};

}  // namespace brdfmix

#pragma once
// The closure model that reaches Blender (docs/BLENDER.md "The bridge"): a Lambert term plus K
// single-scatter GGX lobes whose RGB colours depend on the view angle only,
//   f(wi, wo) = c_d(cos_o) / pi + sum_k c_k(cos_o) * GGX(wi, wo; alpha_k).
// Colours are tabulated at W nodes uniform in cos(theta_o), node b at cos_o = (b + 0.5) / W (the
// texel centres of a W-wide image sampled at u = cos_o), interpolated linearly between nodes and
// clamped at the ends: exactly what Blender's Image Texture (Linear, Extend) does with u = cos_o.
#include <vector>

#include "brdfmix/brdf/brdf_evaluator.h"

namespace brdfmix {

/// Smith shadowing-masking used by the GGX lobe. Cycles since Blender 3.6/4.0
/// (intern/cycles/kernel/closure/bsdf_microfacet.h, bsdf_G) uses the height-correlated form
/// G2 = 1 / (1 + Lambda(wi) + Lambda(wo)); Cycles up to 3.5 (e.g. Debian's 3.4.1) multiplied
/// G1(wi) * G1(wo) (separable). Both use Lambda(w) = (sqrt(1 + alpha^2 tan^2 theta) - 1) / 2.
enum class SmithG { HeightCorrelated, Separable };

/// Smallest and largest alpha the fit uses: Cycles treats alpha^2 <= 1e-7 as a mirror and
/// clamps alpha to [0, 1].
constexpr double kMinAlpha = 1e-3;
constexpr double kMaxAlpha = 1.0;

/// Single-scatter GGX BRDF without Fresnel, D(h) G2(wi, wo) / (4 cos_i cos_o), Walter et al. 2007
/// D = alpha^2 / (pi (1 + (alpha^2 - 1) cos_h^2)^2). Zero when either cosine is <= 0.
/// @param[in] alpha  GGX alpha (Blender roughness squared), > 0
/// @param[in] cos_i, cos_o, cos_h  cosines of wi, wo and the half vector with the normal
double ggx_brdf(double alpha, double cos_i, double cos_o, double cos_h, SmithG g = SmithG::HeightCorrelated);

/// The same for unit local directions (z = normal).
double ggx_brdf(double alpha, const double wi[3], const double wo[3], SmithG g = SmithG::HeightCorrelated);

/// cos(theta_o) of colour node b of W.
inline double lobe_bin_centre(int b, int n_bins) { return (b + 0.5) / n_bins; }

struct LobeModel : public BrdfEvaluator {
  int n_lobes = 0;  ///< K, 0..4
  int n_bins = 0;   ///< W, >= 1
  SmithG smith = SmithG::HeightCorrelated;
  std::vector<double> alphas;   ///< #K GGX alphas, ascending
  std::vector<double> diffuse;  ///< #W*3, diffuse[b * 3 + c] (Lambert albedo; the BRDF is this / pi)
  std::vector<double> lobes;    ///< #K*W*3, lobes[(k * W + b) * 3 + c]

  /// An all-zero model of the given size (throws InvalidArgument if out of range).
  LobeModel(int n_lobes, int n_bins, SmithG smith = SmithG::HeightCorrelated);
  LobeModel() = default;

  /// Throws InvalidArgument when sizes disagree, an alpha is outside [kMinAlpha, kMaxAlpha] or a
  /// colour is negative / not finite.
  void check() const;

  /// Colours at cos_o, linearly interpolated between nodes and clamped at the ends.
  /// @param[out] diffuse_rgb  3 values
  /// @param[out] lobe_rgb     #K*3 values (may be null when K = 0)
  void colours_at(double cos_o, double diffuse_rgb[3], double* lobe_rgb) const;

  /// Term t (0 = diffuse, k + 1 = lobe k) colour at node b.
  const double* term(int t, int b) const {
    return t == 0 ? &diffuse[std::size_t(b) * 3] : &lobes[(std::size_t(t - 1) * n_bins + b) * 3];
  }
  double* term(int t, int b) {
    return t == 0 ? &diffuse[std::size_t(b) * 3] : &lobes[(std::size_t(t - 1) * n_bins + b) * 3];
  }

  bool eval(const double wi[3], const double wo[3], double rgb[3]) const override;
};

}  // namespace brdfmix

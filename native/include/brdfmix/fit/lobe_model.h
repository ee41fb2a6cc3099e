#pragma once
// The closure model that reaches Blender (docs/BLENDER.md "The bridge"): a Lambert term plus K
// single-scatter GGX lobes and, optionally, one Ashikhmin velvet (sheen) lobe, whose RGB colours
// depend on the view angle only,
//   f(wi, wo) = c_d(cos_o) / pi + sum_k c_k(cos_o) * GGX(wi, wo; alpha_k) + c_s(cos_o) * Velvet(wi, wo; sigma).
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

/// Smallest sheen sigma Cycles uses (bsdf_ashikhmin_velvet_setup clamps sigma below 0.01) and the
/// largest the node's socket passes (Cycles saturates it to [0, 1]).
constexpr double kMinSheenSigma = 0.01;
constexpr double kMaxSheenSigma = 1.0;

/// Cycles' Ashikhmin velvet BSDF (intern/cycles/kernel/closure/bsdf_ashikhmin_velvet.h: Blender 3.4's
/// Velvet BSDF, and the Sheen BSDF with distribution Ashikhmin in 4.0+), as f (without the cosine):
///   D = exp(-cot^2(theta_h) / sigma^2) / (pi sigma^2 sin^4(theta_h)),
///   G = min(1, 2 cos_h cos_i / cos_d, 2 cos_h cos_o / cos_d),  f = D G / (4 cos_i cos_o),
/// with cos_d = wi.h; zero where Cycles returns zero (either cosine <= 0, cos_h >= 1 - 1e-5,
/// cos_d <= 1e-5). Symmetric in wi and wo. sigma is clamped below at kMinSheenSigma as Cycles does.
double velvet_brdf(double sigma, double cos_i, double cos_o, double cos_h, double cos_d);

/// The same for unit local directions (z = normal).
double velvet_brdf(double sigma, const double wi[3], const double wo[3]);

/// cos(theta_o) of colour node b of W.
inline double lobe_bin_centre(int b, int n_bins) { return (b + 0.5) / n_bins; }

struct LobeModel : public BrdfEvaluator {
  int n_lobes = 0;  ///< K, 0..4
  int n_bins = 0;   ///< W, >= 1
  SmithG smith = SmithG::HeightCorrelated;
  std::vector<double> alphas;   ///< #K GGX alphas, ascending
  std::vector<double> diffuse;  ///< #W*3, diffuse[b * 3 + c] (Lambert albedo; the BRDF is this / pi)
  std::vector<double> lobes;    ///< #K*W*3, lobes[(k * W + b) * 3 + c]
  double sheen_sigma = 0;       ///< 0: no sheen lobe; else the velvet sigma, in [kMinSheenSigma, kMaxSheenSigma]
  std::vector<double> sheen;    ///< #W*3 sheen colours when sheen_sigma > 0, else empty

  bool has_sheen() const { return sheen_sigma > 0; }
  /// Terms: 0 = diffuse, 1..K = GGX lobes, K + 1 = the sheen lobe (if any).
  int n_terms() const { return n_lobes + 1 + (has_sheen() ? 1 : 0); }
  /// Adds (sigma > 0) or removes (sigma == 0) the sheen lobe; new sheen colours are zero.
  void set_sheen(double sigma);

  /// An all-zero model of the given size (throws InvalidArgument if out of range).
  LobeModel(int n_lobes, int n_bins, SmithG smith = SmithG::HeightCorrelated);
  LobeModel() = default;

  /// Throws InvalidArgument when sizes disagree, an alpha is outside [kMinAlpha, kMaxAlpha] or a
  /// colour is negative / not finite.
  void check() const;

  /// Colours at cos_o, linearly interpolated between nodes and clamped at the ends.
  /// @param[out] diffuse_rgb  3 values
  /// @param[out] lobe_rgb     #(n_terms() - 1)*3 values: the K lobes, then the sheen (may be null
  ///                          when there are none)
  void colours_at(double cos_o, double diffuse_rgb[3], double* lobe_rgb) const;

  /// Term t (0 = diffuse, k + 1 = lobe k, K + 1 = sheen) colour at node b.
  const double* term(int t, int b) const {
    return t == 0        ? &diffuse[std::size_t(b) * 3]
           : t > n_lobes ? &sheen[std::size_t(b) * 3]
                         : &lobes[(std::size_t(t - 1) * n_bins + b) * 3];
  }
  double* term(int t, int b) {
    return t == 0        ? &diffuse[std::size_t(b) * 3]
           : t > n_lobes ? &sheen[std::size_t(b) * 3]
                         : &lobes[(std::size_t(t - 1) * n_bins + b) * 3];
  }

  bool eval(const double wi[3], const double wo[3], double rgb[3]) const override;
};

}  // namespace brdfmix

#pragma once
// The closure model that reaches Blender (docs/BLENDER.md "The bridge"): a Lambert term plus K
// single-scatter GGX lobes and, optionally, one Ashikhmin velvet (sheen) lobe, one Oren-Nayar
// (retro-reflection) term and a Fresnel-weighted copy of each GGX lobe, whose RGB colours depend on
// the view angle only,
//   f(wi, wo) = c_d(cos_o) / pi + sum_k c_k(cos_o) * GGX(wi, wo; alpha_k) + c_s(cos_o) * Velvet(wi, wo; sigma)
//             + c_r(cos_o) * OrenNayar(wi, wo; 1) + sum_k c_fk(cos_o) * GGX(wi, wo; alpha_k) * S(wi.h; ior).
// The last two are measured options (docs/FIDELITY.md "Retro-reflection and Fresnel terms"), off by default.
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

/// Cycles' Oren-Nayar (Fujii's improved model, intern/cycles/kernel/closure/bsdf_oren_nayar.h, the
/// Diffuse BSDF with Roughness sigma: Blender 3.4, and the single-scatter part of 4.x/5.x) as f
/// (without the cosine): A + B t, A = 1 / (pi + (pi/2 - 2/3) sigma), B = sigma A,
/// t = wi.wo - cos_i cos_o, divided by max(cos_i, cos_o) where positive. Zero below either horizon.
/// sigma is clamped to [0, 1] as Cycles does.
double oren_nayar_brdf(double sigma, const double wi[3], const double wo[3]);

/// Cycles' exact dielectric Fresnel reflectance (fresnel_dielectric_cos, bsdf_util.h) at |cos| and
/// relative IOR eta (> 0); 1 under total internal reflection.
double cycles_fresnel_dielectric(double cos_theta, double eta);

/// The Fresnel interpolation weight Cycles' Principled BSDF uses between F0 and white (3.4:
/// interpolate_fresnel_color; 4.x/5.x: the generalized Schlick Fresnel with a negative exponent):
/// S = (F(cos_d, eta) - F0) / (1 - F0), F0 = F(1, eta); clamped to [0, 1]. 0 at normal incidence, 1 at grazing.
double fresnel_weight(double cos_d, double eta);

/// Smallest and largest IOR of the Fresnel terms (the Principled BSDF's IOR socket range we use).
constexpr double kMinFresnelIor = 1.01;
constexpr double kMaxFresnelIor = 10.0;

/// How far a Fresnel model may lie outside the Blender-renderable set (check_fresnel_renderable),
/// absolute, in colour units: float32 rounding of a LUT value <= 1 is < 6e-8, and a solver's active
/// set lands on its bounds to ~1e-12; Cycles then saturates the Mix factor and the node group clamps
/// the Glossy colour at 0, so an excess this small changes the render by at most 1e-6.
constexpr double kFresnelRenderableTolerance = 1e-6;

/// Most terms a model has: diffuse, 4 lobes, sheen, retro, 4 Fresnel terms.
constexpr int kMaxLobeTerms = 11;

/// cos(theta_o) of colour node b of W.
inline double lobe_bin_centre(int b, int n_bins) { return (b + 0.5) / n_bins; }

struct LobeModel : public BrdfEvaluator {
  int n_lobes = 0;  ///< K, 0..4
  int n_bins = 0;   ///< W, >= 1
  SmithG smith = SmithG::HeightCorrelated;
  std::vector<double> alphas;         ///< #K GGX alphas, ascending
  std::vector<double> diffuse;        ///< #W*3, diffuse[b * 3 + c] (Lambert albedo; the BRDF is this / pi)
  std::vector<double> lobes;          ///< #K*W*3, lobes[(k * W + b) * 3 + c]
  double sheen_sigma = 0;             ///< 0: no sheen lobe; else the velvet sigma, in [kMinSheenSigma, kMaxSheenSigma]
  std::vector<double> sheen;          ///< #W*3 sheen colours when sheen_sigma > 0, else empty
  bool retro = false;                 ///< an Oren-Nayar (sigma = 1) term
  std::vector<double> retro_colours;  ///< #W*3 when retro, else empty
  double fresnel_ior = 0;             ///< 0: no Fresnel terms; else their IOR, in [kMinFresnelIor, kMaxFresnelIor]
  std::vector<double> fresnel;        ///< #K*W*3 when fresnel_ior > 0: fresnel[(k * W + b) * 3 + c]

  bool has_sheen() const { return sheen_sigma > 0; }
  bool has_fresnel() const { return fresnel_ior > 0; }
  /// Terms: 0 = diffuse, 1..K = GGX lobes, then the sheen lobe, the retro term and the K Fresnel
  /// terms, each if present.
  int n_terms() const { return n_lobes + 1 + (has_sheen() ? 1 : 0) + (retro ? 1 : 0) + (has_fresnel() ? n_lobes : 0); }
  int retro_term() const { return n_lobes + 1 + (has_sheen() ? 1 : 0); }
  int fresnel_term(int k) const { return retro_term() + (retro ? 1 : 0) + k; }
  /// Adds (sigma > 0) or removes (sigma == 0) the sheen lobe; new sheen colours are zero.
  void set_sheen(double sigma);
  /// Adds or removes the retro term; new colours are zero.
  void set_retro(bool on);
  /// Adds (ior > 0) or removes (ior == 0) the Fresnel terms; new colours are zero.
  void set_fresnel(double ior);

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
  const double* term(int t, int b) const { return const_cast<LobeModel*>(this)->term(t, b); }
  double* term(int t, int b) {
    if (t == 0) return &diffuse[std::size_t(b) * 3];
    if (t <= n_lobes) return &lobes[(std::size_t(t - 1) * n_bins + b) * 3];
    if (has_sheen() && t == n_lobes + 1) return &sheen[std::size_t(b) * 3];
    if (retro && t == retro_term()) return &retro_colours[std::size_t(b) * 3];
    return &fresnel[(std::size_t(t - fresnel_term(0)) * n_bins + b) * 3];
  }

  /// The colourless BRDF of terms 1..n_terms() - 1 at (wi, wo) (unit local directions above the
  /// horizon), in term order: the value each colour multiplies.
  /// @param[out] v  #(n_terms() - 1)
  void term_values(const double wi[3], const double wo[3], double* v) const;

  bool eval(const double wi[3], const double wo[3], double rgb[3]) const override;
};

/// Throws InvalidArgument (naming the lobe, the node and the channel) unless every Fresnel term of
/// the model renders exactly in Blender as Glossy(g) + Mix Shader(w, nothing, Principled(C)),
/// docs/BLENDER.md "The bridge": for every lobe k and node b, with w = max over channels of c_fk,
///   w <= 1   and   c_k >= w - c_fk in every channel   (within kFresnelRenderableTolerance).
/// Then C = 1 - c_fk / w is in [0, 1] and g = c_k - (w - c_fk) >= 0, and
/// g GGX + w (C + (1 - C) S) GGX = c_k GGX + c_fk S GGX. A model without Fresnel terms passes.
void check_fresnel_renderable(const LobeModel& model);

}  // namespace brdfmix

#pragma once
// Fitting the Blender closure model (lobe_model.h) to a measured BRDF (docs/BLENDER.md "The bridge").
//
// The samples it is fitted on: fit_samples.h.
//
// Objective (the prototype's best): sum_s w_s (cbrt(f_model cos_i) - cbrt(f_meas cos_i))^2 over
// valid samples and RGB. For fixed alphas the colours of each node (or of all nodes together for
// the constant-colour baseline) are found by projected Gauss-Newton: linearise the cube root around
// the current model (weights w / (9 m^(4/3)), NNLS on the normal equations, K + 1 unknowns per
// channel), starting from the f^(-2/3)-weighted linear problem, with a backtracking line search so
// the true objective never increases. Alphas are searched outside (log-spaced grid, greedy lobe by
// lobe, then Nelder-Mead in log alpha), or refined from a warm start.
#include <string>
#include <vector>

#include "brdfmix/base/progress.h"
#include "brdfmix/brdf/tabular_brdf.h"
#include "brdfmix/fit/fit_samples.h"
#include "brdfmix/fit/lobe_model.h"

namespace brdfmix {

/// The compressive mapping g of the objective sum_s w_s (g(f_model cos_i) - g(f_meas cos_i))^2:
/// how the fit trades the bright peak against the dim tails the image also shows.
enum class ErrorMapping {
  CubeRoot,  ///< g(x) = x^(1/3): the default (the prototype's best; docs/FIDELITY.md "Choosing the fit")
  Log,       ///< g(x) = log(x + delta), delta = 1e-3 x the node's mean measured f cos_i (per channel)
  Linear,    ///< g(x) = x: HDR least squares (the peak dominates)
};

struct FitOptions {
  int n_lobes = 3;             ///< K, 0..4 (3: docs/FIDELITY.md "Choosing the fit")
  bool view_dependent = true;  ///< false: one colour per term for all views (classic baseline)
  SmithG smith = SmithG::HeightCorrelated;
  std::vector<double> initial_alphas;      ///< warm start (#K); empty = grid search from scratch
  int n_alpha_grid = 12;                   ///< log-spaced alphas in [kMinAlpha, 1] for the cold search
  int max_evaluations = 400;               ///< objective evaluations in the Nelder-Mead refinement; 0 with
                                           ///< initial_alphas = keep those alphas, solve colours only
  double alpha_tolerance = 1e-4;           ///< stop when the simplex spans less than this in log alpha
  double objective_tolerance = 1e-10;      ///< ... or its objective values agree to this (relative)
  int gauss_newton_iterations = 1;         ///< per colour solve during the alpha search
  int final_gauss_newton_iterations = 30;  ///< for the colours at the chosen alphas
  /// Scale each node's colours (per channel, all terms alike) so that the model's directional
  /// albedo over the node's valid samples equals the measured one. The cube-root objective
  /// under-weights narrow peaks (a mirror lobe's energy sits in few samples), so a sharp metal's
  /// fit comes out too dark under an environment; the rescale restores the energy the white-world
  /// image shows. Applied before the energy cap (albedo <= max(1, measured) still holds).
  bool match_albedo = true;
  /// The objective's mapping. FitResult::objective / relative_error are always reported in the
  /// cube-root measure, so fits made with different mappings compare on one scale.
  ErrorMapping mapping = ErrorMapping::CubeRoot;
  /// Add one Ashikhmin velvet (sheen) lobe with view-dependent colours (Blender's Velvet BSDF in 3.x,
  /// Sheen BSDF, distribution Ashikhmin, in 4.0+): the back-scattering and grazing rims GGX lobes
  /// cannot carry. Its sigma is searched on n_sheen_grid values (log-spaced in [0.05, 1]) with the
  /// GGX alphas fixed, unless sheen_sigma > 0 gives it (the live refit keeps the previous fit's).
  bool sheen = false;
  double sheen_sigma = 0;
  int n_sheen_grid = 8;
  /// Add an Oren-Nayar term of roughness 1 (Cycles' Diffuse BSDF, Roughness 1, in 3.4) with its own
  /// view-dependent colours: together with the Lambert term it spans every Oren-Nayar roughness per
  /// channel, i.e. the retro-reflective brightening GGX lobes cannot carry. Measured, off by default.
  bool retro = false;
  /// > 0: give each GGX lobe a second colour weighted by the Fresnel interpolation S(wi.h; ior)
  /// (fresnel_weight): the theta_d-dependent part of the reflectance. Measured, off by default.
  double fresnel_ior = 0;
  /// > 0: the Fresnel colours are at most this (before match_albedo / the energy cap): what one
  /// Blender closure can carry is <= 1 (docs/FIDELITY.md). 0 = unbounded.
  double fresnel_max = 0;
  /// With fresnel_ior > 0: fit only models Blender can render with one Principled closure per lobe
  /// (Glossy(g) + w Principled(C), docs/FIDELITY.md): for every lobe k and node, w = max_c c_fk,c <= 1
  /// and c_k,c >= w - c_fk,c. The three channels of a node are then solved together (a small QP per
  /// Gauss-Newton step). match_albedo and the energy cap scale channels apart, so afterwards each
  /// lobe's Fresnel colours are lowered to min(1, min_c (c_k,c + c_fk,c)) (FitResult::fresnel_lowered_bins).
  /// Excludes fresnel_max > 0; without Fresnel terms there is nothing to constrain.
  bool fresnel_renderable = false;
  /// With fresnel_renderable: also keep c_k,c >= r c_fk,c, r = F0 / (1 - F0), F0 = F(1; fresnel_ior), for
  /// every lobe, node and channel. Then lobe k is exactly MaterialX's generalized_schlick_bsdf(c_k - r c_fk)
  /// + dielectric_bsdf(tint c_fk / (1 - F0), ior) (addon core/mtlx.py). match_albedo and the energy cap
  /// scale a channel's terms alike and the renderable lowering only lowers c_fk, so it survives them.
  bool fresnel_exportable = false;
  /// > 0: the colour solve and the alpha search minimise sum_s w_s m_s (g(model) - g(meas))^2 with
  /// m_s = clamp(sin(2 theta_d), theta_d_weight_floor, 1)^(-theta_d_weight_power), cos theta_d = wi.h:
  /// closer to uniform in theta_d than the solid angle w_s (for fixed wo the angle 2 theta_d between
  /// wi and wo has density ~ sin(2 theta_d), so small theta_d, where a key light near the camera sits,
  /// is rare). The albedo integrals (match_albedo, the energy cap, FitResult's albedos) and
  /// FitResult::objective keep w_s. 0 = off (the solid-angle objective, bit-identical). In [0, 2].
  /// Measured in docs/FIDELITY.md ("Weighting the objective in theta_d"); off by default.
  double theta_d_weight_power = 0;
  double theta_d_weight_floor = 0.1;  ///< in (0, 1]: bounds m_s by floor^(-power) near theta_d = 0 and 90 deg
};

struct FitResult {
  LobeModel model;
  double objective = 0;                        ///< sum w (cbrt(model cos) - cbrt(meas cos))^2, RGB summed
  double relative_error = 0;                   ///< sqrt(objective / sum w cbrt(meas cos)^2)
  std::vector<double> per_bin_error;           ///< #W relative error of each node's samples (NaN if none valid)
  std::vector<double> model_albedo;            ///< #W*3 directional albedo of the model (after capping)
  std::vector<double> measured_albedo;         ///< #W*3 directional albedo of the valid measured samples
  std::vector<double> albedo_factors;          ///< #W*3 match_albedo's factors (1 where off or not applicable)
  std::vector<int> filled_bins;                ///< nodes with no valid sample, colours copied from the nearest
  std::vector<int> capped_bins;                ///< nodes whose colours were scaled down to keep albedo <= 1
  std::vector<double> cap_factors;             ///< #capped_bins, smallest per-channel factor applied
  std::vector<int> measured_albedo_above_one;  ///< nodes where the measurement itself exceeds 1
  std::vector<int> fresnel_lowered_bins;       ///< fresnel_renderable: nodes whose Fresnel colours were lowered
                                               ///< after match_albedo / the cap, to stay renderable
  std::vector<double> fresnel_lower_factors;   ///< #fresnel_lowered_bins, smallest ratio new / old colour there
  int evaluations = 0;                         ///< objective evaluations used by the alpha search
};

/// Fits the model to the samples. Throws InvalidArgument when no sample is valid, the BRDF is zero
/// on every valid sample, or options are out of range.
FitResult fit_lobes(const FitSamples& samples, const FitOptions& options = {}, const ProgressCallback& progress = {});

/// Convenience: sample the table on make_fit_sample_set(n_bins) and fit.
FitResult fit_lobes(const TabularBrdf& brdf, const FitOptions& options = {}, int n_bins = 32,
                    const ProgressCallback& progress = {});

/// The objective and per-node errors of a given model on the samples (no fitting).
/// @param[out] per_bin_error  #W (may be null)
double lobe_objective(const LobeModel& model, const FitSamples& samples, std::vector<double>* per_bin_error = nullptr,
                      double* relative_error = nullptr);

/// Directional albedo of the model at each node (quadrature on the sample set): #W*3.
std::vector<double> lobe_albedo(const LobeModel& model, const FitSampleSet& set);

}  // namespace brdfmix

#pragma once
// Directional albedo a(theta_o) = integral over the upper hemisphere of f(wi, wo) cos(theta_i) dwi,
// by a deterministic quadrature over the half vector h that stays accurate for very sharp lobes:
//   wi = reflect(wo, h), dwi = 4 |wo.h| dwh;
//   for each azimuth phi_h the set of h whose reflected wi is above the horizon is exactly
//   theta_h in [0, theta_max(phi_h)], theta_max = (atan2(sin_o cos phi_h, cos_o) + pi/2) / 2,
//   so the horizon cut is a boundary of the domain (no discontinuous integrand);
//   theta_h = theta_max u^2 (square-root warp), u in [0, 1] split into panels graded by sqrt(2)
//   from 2^-12 to 1/8 and uniform panels of 1/32 above (47 panels), each with Gauss-Legendre nodes;
//   at grazing views the last panel is refined toward u = 1 (wi's horizon, where shadowing and
//   visibility terms change on a scale ~cos(theta_o)) down to cos(theta_o) / 16;
//   phi_h: theta_max(phi_h) switches between its forward and backward values within
//   |phi_h - pi/2| ~ cot(theta_o) (and at 3 pi/2), nearly a step at grazing views, so each quarter of
//   [0, 2 pi) has 8 uniform Gauss-Legendre panels and the panel at that azimuth is refined
//   geometrically down to cot(theta_o) / 4.
// Smooth lobes converge spectrally; a GGX lobe of width alpha >= 1e-5 is resolved by the graded panels.
#include <array>

#include "brdfmix/brdf/brdf_evaluator.h"

namespace brdfmix {

/// Directional albedo per channel.
/// @param[in] brdf        the model (wo is taken at azimuth 0: wo = (sin theta_o, 0, cos theta_o))
/// @param[in] theta_o     view angle in [0, pi/2) radians
/// @param[in] resolution  >= 8: u uses 47 panels of max(3, resolution / 16) Gauss-Legendre nodes,
///                        phi_h 32 (+ 4 per halving at grazing views) panels of max(2, resolution / 16)
///                        (64: 24,064 evaluations at theta_o < 75 deg, ~1e-6 on smooth and
///                        sharp lobes, ~1e-4 on integrands with kinks such as Oren-Nayar's max())
/// Samples where brdf.eval() returns false count as 0. Throws InvalidArgument for theta_o outside
/// [0, pi/2) or resolution < 8.
std::array<double, 3> directional_albedo(const BrdfEvaluator& brdf, double theta_o, int resolution = 64);

/// Largest directional albedo over channels and the view angles theta_j = j / n_angles * (pi/2)
/// for j = 0 .. n_angles - 1, plus theta = 89.9 deg. Used to normalise models whose closed form does
/// not bound their albedo (deterministic: fixed angles, fixed quadrature).
/// @param[in] n_angles    number of view angles (>= 2)
/// @param[in] resolution  quadrature resolution as in directional_albedo
double max_directional_albedo(const BrdfEvaluator& brdf, int n_angles, int resolution);

}  // namespace brdfmix

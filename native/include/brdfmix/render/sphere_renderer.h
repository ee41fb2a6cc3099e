#pragma once
// The reference renderer of the render bridge: a unit sphere under an orthographic camera, lit by
// exact directional lights and an optional environment, shaded with any BrdfEvaluator. It is the
// independent check of what Blender shows, so every convention below is one a Blender scene can
// reproduce exactly (sun lamps with angle 0, strength = irradiance; orthographic camera; black world).
//
// World frame: x right, y up, z towards the camera. The camera looks along -z, so the view
// direction (towards the viewer) is wo = (0, 0, 1) at every pixel. Image rows are top first.
// The sphere (centre 0, radius 1) is centred in the frame; the shorter image side spans
// 2 * (1 + margin) world units (Blender: ortho_scale = pixel_size * max(width, height)).
//
// Shading at a surface point with normal n: a local frame (t, b, n) with the tangent t taken from
// the world up axis y (t = normalise(y - (y.n) n), b = n x t), so the frame is deterministic;
// isotropic BRDFs do not depend on it. Directional light: f(wi, wo) * cos(theta_i) * E for lights
// above the local horizon. Constant environment of radiance L: the integral of f * cos * L over the
// hemisphere, by a fixed deterministic quadrature (see SphereRenderOptions::env_samples).
#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "brdfmix/brdf/brdf_evaluator.h"
#include "brdfmix/io/image_io.h"

namespace brdfmix {

/// A directional light (Blender: a sun lamp with angle 0 and strength = irradiance).
struct DirectionalLight {
  std::array<double, 3> direction{0, 0, 1};   ///< world direction towards the light (normalised on use)
  std::array<double, 3> irradiance{1, 1, 1};  ///< RGB irradiance on a surface facing the light (W/m^2)
};

enum class EnvironmentKind {
  None,      ///< black world: only the lights
  Constant,  ///< uniform radiance environment_radiance from every direction (integrated by quadrature)
  Sky,       ///< the procedural sky: the fixed light set sky_lights(), added to the lights
  SkyDome,   ///< the smooth sky world sky_dome_radiance(), integrated by quadrature at every point
};

struct SphereRenderOptions {
  int width = 256;
  int height = 256;
  double margin = 0.02;  ///< frame border beyond the sphere, as a fraction of its radius, in [0, 1)
  std::vector<DirectionalLight> lights;
  EnvironmentKind environment = EnvironmentKind::None;
  std::array<double, 3> environment_radiance{1, 1, 1};  ///< RGB radiance of the Constant environment
  /// Quadrature nodes per shading point for the Constant environment (at least 16): a fixed
  /// midpoint grid over the half vector h around the normal, theta_h = u^2 pi/2 (MERL's warp,
  /// dense at the specular peak) by phi_h, 2n x n nodes with n = floor(sqrt(env_samples / 2)),
  /// so the count used is SphereRender::env_samples_used = 2 n^2 (968 for 1024).
  /// Measured worst relative error over the sphere (theta_o < 80 deg) with 968 nodes: Lambert
  /// 0.10%, normalised Blinn-Phong lobes of 1.8 / 0.6 degrees 1e-5 / 1e-4 (sphere_renderer_test);
  /// NBRDF-tabulated MERL tables against a 131072-node reference: alum-bronze 0.3%, blue-acrylic
  /// 0.8%, black-obsidian 1.5%, chrome-steel 2.7%; with 16384 nodes 0.13 / 0.25 / 0.35 / 0.55%.
  /// (Trilinear lookup makes the measured peak piecewise linear in u with a kink at every MERL
  /// bin; the first few bins, theta_h below about 0.1 degree, carry the mirror peak of metals.)
  /// For a reference albedo of a sharp metal use 16384 nodes with env_albedo_nodes.
  /// The SkyDome environment uses the same grid at every shading point, weighting each node by
  /// the dome's radiance in its incident direction.
  int env_samples = 1024;
  /// 0: integrate the Constant environment at every shading point (no assumption on the BRDF).
  /// K > 0: for ISOTROPIC BRDFs only, where the result depends on theta_o alone: integrate at K
  /// theta_o nodes (midpoints of [0, pi/2]) and interpolate linearly: at 256 x 256 with K = 256
  /// about 200x fewer evaluations; as accurate as the per-pixel quadrature (test: 0.13% vs 0.12%
  /// worst against a 16x finer reference; the interpolation alone 6e-5).
  int env_albedo_nodes = 0;  ///< must be 0 with SkyDome (its image depends on the normal, not theta_o alone)
  /// Sub-pixel samples per axis (box filter): the pixel value is the mean over supersampling^2
  /// points of the radiance, 0 where a point misses the sphere (premultiplied, like a render over a
  /// black world); alpha is the covered fraction.
  int supersampling = 1;
};

struct SphereRender {
  Image image;                          ///< height x width x 4 linear RGBA, alpha = coverage
  std::vector<uint8_t> mask;            ///< height x width, 1 where the pixel centre lies on the sphere
  std::size_t invalid_evaluations = 0;  ///< BRDF evaluations that returned false (contributed 0)
  std::size_t evaluations = 0;          ///< all BRDF evaluations
  double pixel_size = 0;                ///< world units per pixel
  int env_samples_used = 0;             ///< quadrature samples per point (0 without Constant environment)
};

/// Renders the sphere with `brdf`, in parallel over rows; the result does not depend on the
/// number of threads. Throws InvalidArgument for a bad size, margin, supersampling, env_samples,
/// a zero light direction, or a negative / non-finite irradiance or radiance.
SphereRender render_sphere(const BrdfEvaluator& brdf, const SphereRenderOptions& options);

/// Number of sky directions in sky_lights() (one more light, the sun, follows them).
constexpr int kSkyDirections = 127;

/// The procedural environment as directional lights, so a Blender scene reproduces it exactly
/// with sun lamps (angle 0, strength = irradiance, rotated so the lamp points along -direction):
/// kSkyDirections Fibonacci-spiral directions over the upper hemisphere (y > 0), equal solid angle
/// 2 pi / kSkyDirections each, with irradiance = sky radiance * that solid angle, where the sky
/// radiance blends a warm horizon (0.60, 0.57, 0.54) into a blue zenith (0.25, 0.40, 0.80) by
/// sin(elevation); then one sun at direction normalise(0.5, 0.7, 0.5) with irradiance (3.0, 2.85, 2.6).
/// The ground (y < 0) is black.
/// In Blender's Z-up world with the camera on -Y looking towards +Y, a direction (x, y, z) here is
/// (X, Y, Z) = (x, -z, y) there; a sun lamp shines along its local -Z, so orient its +Z along the
/// direction towards the light.
std::vector<DirectionalLight> sky_lights();

/// The sky as a smooth world (EnvironmentKind::SkyDome), the environment artists light with (an
/// HDRI-like world that Cycles samples by importance, rather than many lamps it samples one at a
/// time). Radiance in the world direction d = (x, y, z) (normalised on use), y = sin(elevation):
///   sky(d)  = (1 - y+) horizon + y+ zenith, y+ = max(y, 0)  (the sky_lights() gradient)
///   fade(d) = clamp(1 + ground_fade_rate * min(y, 0), 0, 1)  (the horizon fades into a black
///             ground within asin(1 / rate) below it, so the world is continuous)
///   glow(d) = glow_radiance * max(d . glow_direction, 0)^glow_exponent  (a sun-like glow)
///   L(d)    = sky(d) fade(d) + glow(d).
/// Every term is a Blender shader math node, so a world node tree reproduces it exactly.
struct SkyDome {
  std::array<double, 3> horizon{0.60, 0.57, 0.54};
  std::array<double, 3> zenith{0.25, 0.40, 0.80};
  double ground_fade_rate = 4.0;
  std::array<double, 3> glow_direction{0.5, 0.7, 0.5};  ///< normalised on use (the sky_lights() sun)
  std::array<double, 3> glow_radiance{8.0, 7.6, 6.9};
  double glow_exponent = 64.0;
};

/// The one dome the renderer and the Blender world use.
const SkyDome& sky_dome();

/// L(d) of sky_dome() (see SkyDome); d need not be normalised; throws InvalidArgument for d = 0.
std::array<double, 3> sky_dome_radiance(const std::array<double, 3>& direction);

}  // namespace brdfmix

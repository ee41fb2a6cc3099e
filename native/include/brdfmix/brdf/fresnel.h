#pragma once
// Exact Fresnel reflectance (no Schlick approximation) for light arriving from air (n = 1):
// dielectric interfaces with a real relative index eta, conductors with a complex index n + i k.
namespace brdfmix {

/// s- and p-polarised reflectances of a dielectric interface.
/// @param[in] cos_i  cosine of the incidence angle, in [0, 1]
/// @param[in] eta    relative index n_t / n_i (> 0; eta > 1 is air -> glass)
/// @param[out] rs    s-polarised reflectance |r_s|^2
/// @param[out] rp    p-polarised reflectance |r_p|^2 (0 at Brewster's angle atan(eta))
/// Total internal reflection (eta < 1 beyond the critical angle) gives rs = rp = 1.
void fresnel_dielectric_polarized(double cos_i, double eta, double& rs, double& rp);

/// Unpolarised dielectric reflectance (rs + rp) / 2; arguments as above.
double fresnel_dielectric(double cos_i, double eta);

/// Unpolarised reflectance of a conductor with complex index n + i k, from air.
/// @param[in] cos_i  cosine of the incidence angle, in [0, 1]
/// @param[in] n      real part of the index (> 0)
/// @param[in] k      extinction coefficient (>= 0; k = 0 reduces to fresnel_dielectric)
/// Uses the closed real-arithmetic form of |r_s|^2 and |r_p|^2 (exact, as in pbrt-v3 FrConductor).
double fresnel_conductor(double cos_i, double n, double k);

}  // namespace brdfmix

#include "brdfmix/fit/lobe_model.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "brdfmix/base/error.h"
#include "brdfmix/brdf/merl_grid.h"

namespace brdfmix {
namespace {

// Smith Lambda for GGX, from cos(theta) (Heitz 2014, eq. 72).
double ggx_lambda(double alpha2, double c) {
  const double c2 = c * c;
  const double tan2 = std::max(1.0 / c2 - 1.0, 0.0);
  return 0.5 * (std::sqrt(1.0 + alpha2 * tan2) - 1.0);
}

}  // namespace

double ggx_brdf(double alpha, double cos_i, double cos_o, double cos_h, SmithG g) {
  if (cos_i <= 0 || cos_o <= 0 || cos_h <= 0) return 0.0;
  const double a2 = alpha * alpha;
  const double t = 1.0 + (a2 - 1.0) * cos_h * cos_h;
  const double d = a2 / (merl::kPi * t * t);
  const double li = ggx_lambda(a2, cos_i), lo = ggx_lambda(a2, cos_o);
  const double g2 = g == SmithG::HeightCorrelated ? 1.0 / (1.0 + li + lo) : 1.0 / ((1.0 + li) * (1.0 + lo));
  return d * g2 / (4.0 * cos_i * cos_o);
}

double ggx_brdf(double alpha, const double wi[3], const double wo[3], SmithG g) {
  double h[3] = {wi[0] + wo[0], wi[1] + wo[1], wi[2] + wo[2]};
  const double len = std::sqrt(h[0] * h[0] + h[1] * h[1] + h[2] * h[2]);
  if (len <= 0) return 0.0;
  return ggx_brdf(alpha, wi[2], wo[2], h[2] / len, g);
}

double velvet_brdf(double sigma, double cos_i, double cos_o, double cos_h, double cos_d) {
  if (!(cos_i > 0 && cos_o > 0)) return 0.0;
  cos_d = std::fabs(cos_d);
  if (!(std::fabs(cos_h) < 1.0 - 1e-5 && cos_d > 1e-5)) return 0.0;
  const double s = std::max(sigma, kMinSheenSigma);
  const double inv_s2 = 1.0 / (s * s);
  const double ratio = std::max(cos_h / cos_d, 1e-5);
  const double g = std::min(1.0, std::min(2 * std::fabs(ratio * cos_i), 2 * std::fabs(ratio * cos_o)));
  const double sin2 = 1 - cos_h * cos_h;
  const double cot2 = cos_h * cos_h / sin2;
  const double d = std::exp(-cot2 * inv_s2) * inv_s2 / (merl::kPi * sin2 * sin2);
  return 0.25 * d * g / (cos_i * cos_o);
}

double velvet_brdf(double sigma, const double wi[3], const double wo[3]) {
  double h[3] = {wi[0] + wo[0], wi[1] + wo[1], wi[2] + wo[2]};
  const double len = std::sqrt(h[0] * h[0] + h[1] * h[1] + h[2] * h[2]);
  if (len <= 0) return 0.0;
  for (double& x : h) x /= len;
  return velvet_brdf(sigma, wi[2], wo[2], h[2], wi[0] * h[0] + wi[1] * h[1] + wi[2] * h[2]);
}

double oren_nayar_brdf(double sigma, const double wi[3], const double wo[3]) {
  const double nl = wi[2], nv = wo[2];
  if (nl <= 0 || nv <= 0) return 0.0;
  const double s = std::clamp(sigma, 0.0, 1.0);
  const double a = 1.0 / (merl::kPi + (0.5 * merl::kPi - 2.0 / 3.0) * s), b = s * a;
  double t = wi[0] * wo[0] + wi[1] * wo[1] + wi[2] * wo[2] - nl * nv;
  if (t > 0) t /= std::max(nl, nv);
  return a + b * t;
}

double cycles_fresnel_dielectric(double cos_theta, double eta) {
  const double c = std::fabs(cos_theta);
  double g = eta * eta - 1 + c * c;
  if (g <= 0) return 1.0;
  g = std::sqrt(g);
  const double a = (g - c) / (g + c);
  const double b = (c * (g + c) - 1) / (c * (g - c) + 1);
  return 0.5 * a * a * (1 + b * b);
}

double fresnel_weight(double cos_d, double eta) {
  const double f0 = cycles_fresnel_dielectric(1.0, eta);
  return std::clamp((cycles_fresnel_dielectric(cos_d, eta) - f0) / (1.0 - f0), 0.0, 1.0);
}

void LobeModel::set_retro(bool on) {
  retro = on;
  retro_colours.assign(on ? std::size_t(n_bins) * 3 : 0, 0.0);
}

void LobeModel::set_fresnel(double ior) {
  if (!(ior == 0 || (ior >= kMinFresnelIor && ior <= kMaxFresnelIor)))
    throw InvalidArgument("LobeModel: Fresnel IOR must be 0 (none) or in [" + std::to_string(kMinFresnelIor) + ", " +
                          std::to_string(kMaxFresnelIor) + "], got " + std::to_string(ior));
  fresnel_ior = ior;
  fresnel.assign(ior > 0 ? std::size_t(n_lobes) * n_bins * 3 : 0, 0.0);
}

void LobeModel::set_sheen(double sigma) {
  if (!(sigma == 0 || (sigma >= kMinSheenSigma && sigma <= kMaxSheenSigma)))
    throw InvalidArgument("LobeModel: sheen sigma must be 0 (none) or in [" + std::to_string(kMinSheenSigma) +
                          ", 1], got " + std::to_string(sigma));
  sheen_sigma = sigma;
  sheen.assign(sigma > 0 ? std::size_t(n_bins) * 3 : 0, 0.0);
}

LobeModel::LobeModel(int k, int w, SmithG g) : n_lobes(k), n_bins(w), smith(g) {
  if (k < 0 || k > 4) throw InvalidArgument("LobeModel: n_lobes must be in 0..4, got " + std::to_string(k));
  if (w < 1) throw InvalidArgument("LobeModel: n_bins must be >= 1, got " + std::to_string(w));
  alphas.assign(std::size_t(k), 0.1);
  diffuse.assign(std::size_t(w) * 3, 0.0);
  lobes.assign(std::size_t(k) * w * 3, 0.0);
}

void LobeModel::check() const {
  if (n_lobes < 0 || n_lobes > 4)
    throw InvalidArgument("LobeModel: n_lobes must be in 0..4, got " + std::to_string(n_lobes));
  if (n_bins < 1) throw InvalidArgument("LobeModel: n_bins must be >= 1, got " + std::to_string(n_bins));
  if (alphas.size() != std::size_t(n_lobes) || diffuse.size() != std::size_t(n_bins) * 3 ||
      lobes.size() != std::size_t(n_lobes) * n_bins * 3)
    throw InvalidArgument("LobeModel: expected " + std::to_string(n_lobes) + " alphas, " + std::to_string(n_bins) +
                          "x3 diffuse and " + std::to_string(n_lobes) + "x" + std::to_string(n_bins) +
                          "x3 lobe colours; got " + std::to_string(alphas.size()) + ", " +
                          std::to_string(diffuse.size()) + ", " + std::to_string(lobes.size()) + " values");
  for (int k = 0; k < n_lobes; ++k)
    if (!(alphas[k] >= kMinAlpha && alphas[k] <= kMaxAlpha))
      throw InvalidArgument("LobeModel: alpha " + std::to_string(k) + " = " + std::to_string(alphas[k]) +
                            " is outside [" + std::to_string(kMinAlpha) + ", 1]");
  if (!(sheen_sigma == 0 || (sheen_sigma >= kMinSheenSigma && sheen_sigma <= kMaxSheenSigma)))
    throw InvalidArgument("LobeModel: sheen sigma " + std::to_string(sheen_sigma) + " must be 0 (none) or in [" +
                          std::to_string(kMinSheenSigma) + ", 1]");
  if (sheen.size() != (has_sheen() ? std::size_t(n_bins) * 3 : 0))
    throw InvalidArgument("LobeModel: expected " + std::string(has_sheen() ? std::to_string(n_bins) + "x3" : "no") +
                          " sheen colours, got " + std::to_string(sheen.size()) + " values");
  if (!(fresnel_ior == 0 || (fresnel_ior >= kMinFresnelIor && fresnel_ior <= kMaxFresnelIor)))
    throw InvalidArgument("LobeModel: Fresnel IOR " + std::to_string(fresnel_ior) + " must be 0 (none) or in [" +
                          std::to_string(kMinFresnelIor) + ", " + std::to_string(kMaxFresnelIor) + "]");
  if (retro_colours.size() != (retro ? std::size_t(n_bins) * 3 : 0) ||
      fresnel.size() != (has_fresnel() ? std::size_t(n_lobes) * n_bins * 3 : 0))
    throw InvalidArgument("LobeModel: expected " + std::to_string(retro ? n_bins * 3 : 0) + " retro and " +
                          std::to_string(has_fresnel() ? n_lobes * n_bins * 3 : 0) + " Fresnel colour values, got " +
                          std::to_string(retro_colours.size()) + " and " + std::to_string(fresnel.size()));
  for (const auto* v : {&diffuse, &lobes, &sheen, &retro_colours, &fresnel})
    for (std::size_t i = 0; i < v->size(); ++i)
      if (!std::isfinite((*v)[i]) || (*v)[i] < 0)
        throw InvalidArgument("LobeModel: colour value " + std::to_string(i) + " = " + std::to_string((*v)[i]) +
                              " must be finite and >= 0");
}

void LobeModel::colours_at(double cos_o, double diffuse_rgb[3], double* lobe_rgb) const {
  // Texel coordinate of cos_o; nodes sit at integer coordinates.
  const double x = std::clamp(cos_o * n_bins - 0.5, 0.0, double(n_bins - 1));
  const int b0 = std::min(int(x), n_bins - 1);
  const int b1 = std::min(b0 + 1, n_bins - 1);
  const double f = x - b0;
  for (int t = 0; t < n_terms(); ++t) {
    const double* c0 = term(t, b0);
    const double* c1 = term(t, b1);
    double* out = t == 0 ? diffuse_rgb : lobe_rgb + 3 * (t - 1);
    for (int c = 0; c < 3; ++c) out[c] = (1 - f) * c0[c] + f * c1[c];
  }
}

void LobeModel::term_values(const double wi[3], const double wo[3], double* v) const {
  for (int k = 0; k < n_lobes; ++k) v[k] = ggx_brdf(alphas[k], wi, wo, smith);
  int t = n_lobes;
  if (has_sheen()) v[t++] = velvet_brdf(sheen_sigma, wi, wo);
  if (retro) v[t++] = oren_nayar_brdf(1.0, wi, wo);
  if (has_fresnel()) {
    double h[3] = {wi[0] + wo[0], wi[1] + wo[1], wi[2] + wo[2]};
    const double len = std::sqrt(h[0] * h[0] + h[1] * h[1] + h[2] * h[2]);
    const double cos_d = len > 0 ? (wi[0] * h[0] + wi[1] * h[1] + wi[2] * h[2]) / len : 1.0;
    const double s = fresnel_weight(cos_d, fresnel_ior);
    for (int k = 0; k < n_lobes; ++k) v[t++] = v[k] * s;
  }
}

bool LobeModel::eval(const double wi[3], const double wo[3], double rgb[3]) const {
  rgb[0] = rgb[1] = rgb[2] = 0;
  if (wi[2] <= 0 || wo[2] <= 0) return true;
  double d[3], l[3 * kMaxLobeTerms], v[kMaxLobeTerms];
  colours_at(wo[2], d, l);
  term_values(wi, wo, v);
  for (int c = 0; c < 3; ++c) rgb[c] = d[c] / merl::kPi;
  for (int t = 0; t + 1 < n_terms(); ++t)
    for (int c = 0; c < 3; ++c) rgb[c] += l[3 * t + c] * v[t];
  return true;
}

void check_fresnel_renderable(const LobeModel& m) {
  if (!m.has_fresnel()) return;
  static const char* kChannel[3] = {"R", "G", "B"};
  for (int k = 0; k < m.n_lobes; ++k)
    for (int b = 0; b < m.n_bins; ++b) {
      const double* cf = m.term(m.fresnel_term(k), b);
      const double* ck = m.term(k + 1, b);
      const double w = std::max({cf[0], cf[1], cf[2]});
      const std::string where = "lobe " + std::to_string(k + 1) + ", node " + std::to_string(b) + " (cos_o " +
                                std::to_string(lobe_bin_centre(b, m.n_bins)) + ")";
      if (w > 1 + kFresnelRenderableTolerance)
        throw InvalidArgument("Fresnel term of " + where + " is not Blender-renderable: its largest channel is " +
                              std::to_string(w) + " > 1 (the Mix Shader factor); fit with fresnel_renderable");
      for (int c = 0; c < 3; ++c)
        if (ck[c] < w - cf[c] - kFresnelRenderableTolerance)
          throw InvalidArgument("Fresnel term of " + where + " is not Blender-renderable: channel " + kChannel[c] +
                                " of the lobe colour is " + std::to_string(ck[c]) + " < " + std::to_string(w - cf[c]) +
                                " (= max Fresnel colour - this channel's, what the Principled adds at normal "
                                "incidence); fit with fresnel_renderable");
    }
}

}  // namespace brdfmix

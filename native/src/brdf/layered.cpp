#include "brdfmix/brdf/layered.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "brdfmix/base/error.h"
#include "brdfmix/base/parallel.h"
#include "brdfmix/brdf/albedo.h"
#include "brdfmix/brdf/diffuse.h"

namespace brdfmix {

SumBrdf::SumBrdf(std::vector<Term> terms) : terms_(std::move(terms)) {
  if (terms_.empty()) throw InvalidArgument("SumBrdf needs at least one lobe, got 0");
  Rgb total{0, 0, 0};
  for (std::size_t j = 0; j < terms_.size(); ++j) {
    if (!terms_[j].lobe) throw InvalidArgument("SumBrdf lobe " + std::to_string(j) + " is null");
    for (int c = 0; c < 3; ++c) {
      if (!(terms_[j].weight[c] >= 0))
        throw InvalidArgument("SumBrdf weight of lobe " + std::to_string(j) + " channel " + std::to_string(c) +
                              " must be >= 0, got " + std::to_string(terms_[j].weight[c]));
      total[c] += terms_[j].weight[c];
    }
  }
  for (int c = 0; c < 3; ++c)
    if (total[c] > 1 + 1e-12)
      throw InvalidArgument("SumBrdf weights of channel " + std::to_string(c) + " sum to " + std::to_string(total[c]) +
                            " > 1: the sum would not conserve energy; scale the weights down");
}

bool SumBrdf::eval(const double wi[3], const double wo[3], double rgb[3]) const {
  if (wi[2] <= 0 || wo[2] <= 0) return false;
  rgb[0] = rgb[1] = rgb[2] = 0;
  for (const Term& t : terms_) {
    double v[3];
    if (!t.lobe->eval(wi, wo, v)) continue;
    for (int c = 0; c < 3; ++c) rgb[c] += t.weight[c] * v[c];
  }
  return true;
}

std::shared_ptr<LayeredBrdf> LayeredBrdf::over_lambert(EvaluatorPtr top, const Rgb& rho) {
  return std::shared_ptr<LayeredBrdf>(new LayeredBrdf(std::move(top), std::make_shared<LambertBrdf>(rho), true));
}

std::shared_ptr<LayeredBrdf> LayeredBrdf::over(EvaluatorPtr top, EvaluatorPtr base) {
  return std::shared_ptr<LayeredBrdf>(new LayeredBrdf(std::move(top), std::move(base), false));
}

LayeredBrdf::LayeredBrdf(EvaluatorPtr top, EvaluatorPtr base, bool lambert_base)
    : top_(std::move(top)), base_(std::move(base)) {
  if (!top_ || !base_) throw InvalidArgument("LayeredBrdf needs a top and a base lobe (got a null one)");
  for (auto& e : e_) e.resize(kNodes);
  // Nodes uniform in s = sqrt(mu): dense near grazing, where Fresnel and shadowing change fastest.
  // Nodes are independent: computed in parallel, each written by one chunk (deterministic).
  parallel_for(
      kNodes,
      [&](std::size_t begin, std::size_t end) {
        for (std::size_t j = begin; j < end; ++j) {
          const double s = double(j) / (kNodes - 1);
          // mu = 0 is a grazing view with no albedo defined; use mu = 1e-4 (89.994 deg) instead.
          const double mu = std::max(s * s, 1e-4);
          const auto a = directional_albedo(*top_, std::acos(mu), 32);
          for (int c = 0; c < 3; ++c) e_[c][j] = std::clamp(a[c], 0.0, 1.0);
        }
      },
      1);
  for (int c = 0; c < 3; ++c) {
    double ref;
    if (lambert_base) {
      // E_avg = integral_0^1 2 mu E(mu) dmu of the interpolated E, exactly: with mu = s^2 and E linear
      // in s on each interval, the integrand is 4 s^3 (e0 + slope (s - s0)) ds.
      ref = 0;
      const double h = 1.0 / (kNodes - 1);
      for (int j = 0; j + 1 < kNodes; ++j) {
        const double s0 = j * h, s1 = (j + 1) * h, e0 = e_[c][j], e1 = e_[c][j + 1];
        const double slope = (e1 - e0) / h;
        const double p4 = std::pow(s1, 4) - std::pow(s0, 4), p5 = std::pow(s1, 5) - std::pow(s0, 5);
        ref += e0 * p4 + slope * (4.0 / 5.0 * p5 - s0 * p4);
      }
    } else {
      ref = *std::min_element(e_[c].begin(), e_[c].end());
    }
    denom_[c] = 1 - ref;
    if (!(denom_[c] > 1e-6))
      throw InvalidArgument("LayeredBrdf: the top lobe reflects everything in channel " + std::to_string(c) +
                            " (albedo " + std::to_string(ref) + "); nothing reaches the base");
  }
}

double LayeredBrdf::top_albedo(int c, double mu) const {
  const double x = std::sqrt(std::clamp(mu, 0.0, 1.0)) * (kNodes - 1);
  const int j = std::min(int(x), kNodes - 2);
  const double t = x - j;
  return (1 - t) * e_[c][j] + t * e_[c][j + 1];
}

bool LayeredBrdf::eval(const double wi[3], const double wo[3], double rgb[3]) const {
  if (wi[2] <= 0 || wo[2] <= 0) return false;
  double top[3] = {0, 0, 0}, base[3] = {0, 0, 0};
  if (!top_->eval(wi, wo, top)) top[0] = top[1] = top[2] = 0;
  if (!base_->eval(wi, wo, base)) base[0] = base[1] = base[2] = 0;
  for (int c = 0; c < 3; ++c) {
    const double k = (1 - top_albedo(c, wi[2])) * (1 - top_albedo(c, wo[2])) / denom_[c];
    rgb[c] = top[c] + base[c] * k;
  }
  return true;
}

}  // namespace brdfmix

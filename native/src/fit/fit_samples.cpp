#include "brdfmix/fit/fit_samples.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "brdfmix/base/error.h"
#include "brdfmix/base/parallel.h"
#include "brdfmix/brdf/merl_grid.h"
#include "brdfmix/fit/lobe_model.h"

namespace brdfmix {
namespace {

constexpr double kPi = merl::kPi;

}  // namespace

void check_fit_samples(const FitSamples& s, const char* what) {
  if (!s.set) throw InvalidArgument(std::string(what) + ": FitSamples has no sample set");
  if (s.values.size() != s.set->size() * 3 || s.valid.size() != s.set->size())
    throw InvalidArgument(std::string(what) + ": FitSamples holds " + std::to_string(s.valid.size()) + " samples and " +
                          std::to_string(s.values.size()) + " values; its sample set has " +
                          std::to_string(s.set->size()) + " samples (x3 values)");
}

std::shared_ptr<const FitSampleSet> make_fit_sample_set(int n_bins, int n_theta_h, int n_phi_h) {
  if (n_bins < 1 || n_theta_h < 4 || n_phi_h < 2)
    throw InvalidArgument("make_fit_sample_set: need n_bins >= 1, n_theta_h >= 4, n_phi_h >= 2; got " +
                          std::to_string(n_bins) + ", " + std::to_string(n_theta_h) + ", " + std::to_string(n_phi_h));
  auto set = std::make_shared<FitSampleSet>();
  set->n_bins = n_bins;
  set->n_theta_h = n_theta_h;
  set->n_phi_h = n_phi_h;
  set->bin_begin.push_back(0);
  for (int b = 0; b < n_bins; ++b) {
    const double co = lobe_bin_centre(b, n_bins), so = std::sqrt(std::max(0.0, 1 - co * co));
    const double wo[3] = {so, 0, co};
    set->wo.insert(set->wo.end(), wo, wo + 3);
    for (int j = 0; j < n_theta_h; ++j) {
      const double u = (j + 0.5) / n_theta_h;
      const double th = u * u * (kPi / 2), dth = kPi * u / n_theta_h;
      for (int l = 0; l < n_phi_h; ++l) {
        const double ph = (l + 0.5) / n_phi_h * kPi, dph = kPi / n_phi_h;
        const double h[3] = {std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph), std::cos(th)};
        const double d = wo[0] * h[0] + wo[1] * h[1] + wo[2] * h[2];
        if (d <= 0) continue;
        const double wi[3] = {2 * d * h[0] - wo[0], 2 * d * h[1] - wo[1], 2 * d * h[2] - wo[2]};
        if (wi[2] <= 1e-9) continue;
        set->wi.insert(set->wi.end(), wi, wi + 3);
        set->cos_h.push_back(h[2]);
        // d(omega_i) = 4 (wo.h) d(omega_h); x2 for the mirrored phi_h half.
        set->weight.push_back(2.0 * 4.0 * d * std::sin(th) * dth * dph);
      }
    }
    set->bin_begin.push_back(int(set->weight.size()));
  }
  return set;
}

FitSamples sample_for_fit(const TabularBrdf& brdf, std::shared_ptr<const FitSampleSet> set) {
  if (!set) throw InvalidArgument("sample_for_fit: no sample set");
  if (brdf.values.size() != merl::kValues || brdf.valid.size() != merl::kSamples)
    throw InvalidArgument("sample_for_fit: table has " + std::to_string(brdf.values.size()) + " values and " +
                          std::to_string(brdf.valid.size()) + " mask entries; expected " +
                          std::to_string(merl::kValues) + " and " + std::to_string(merl::kSamples));
  for (int c = 0; c < 3; ++c)
    for (std::size_t s = 0; s < merl::kSamples; ++s) {
      if (!brdf.valid[s]) continue;
      const float v = brdf.at(c, s);
      if (!std::isfinite(v) || v < 0)
        throw InvalidArgument("sample_for_fit: table value at channel " + std::to_string(c) + ", sample " +
                              std::to_string(s) + " is " + std::to_string(v) +
                              " but marked valid; BRDF values must be finite and >= 0 (mark it invalid)");
    }
  FitSamples out;
  out.set = set;
  const std::size_t n = set->size();
  out.values.assign(n * 3, 0.0f);
  out.valid.assign(n, 0);
  parallel_for(n, [&](std::size_t begin, std::size_t end) {
    for (std::size_t s = begin; s < end; ++s) {
      int b = 0;
      while (set->bin_begin[b + 1] <= int(s)) ++b;
      float rgb[3];
      if (brdf.lookup(&set->wi[3 * s], &set->wo[3 * b], TabularBrdf::Lookup::Trilinear, rgb)) {
        out.valid[s] = 1;
        for (int c = 0; c < 3; ++c) out.values[3 * s + c] = rgb[c];
      }
    }
  });
  return out;
}

FitSamples sample_for_fit(const BrdfEvaluator& brdf, std::shared_ptr<const FitSampleSet> set) {
  if (!set) throw InvalidArgument("sample_for_fit: no sample set");
  FitSamples out;
  out.set = set;
  const std::size_t n = set->size();
  out.values.assign(n * 3, 0.0f);
  out.valid.assign(n, 0);
  for (int b = 0; b < set->n_bins; ++b)
    for (int s = set->bin_begin[b]; s < set->bin_begin[b + 1]; ++s) {
      double rgb[3];
      if (!brdf.eval(&set->wi[3 * s], &set->wo[3 * b], rgb)) continue;
      out.valid[s] = 1;
      for (int c = 0; c < 3; ++c) out.values[3 * s + c] = float(rgb[c]);
    }
  return out;
}

FitSamples combine_fit_samples(const std::vector<const FitSamples*>& members, const std::vector<double>& weights) {
  if (members.empty()) throw InvalidArgument("combine_fit_samples: no members given");
  if (members.size() != weights.size())
    throw InvalidArgument("combine_fit_samples: " + std::to_string(members.size()) + " members but " +
                          std::to_string(weights.size()) + " weights");
  double total = 0;
  for (std::size_t i = 0; i < members.size(); ++i) {
    if (!members[i]) throw InvalidArgument("combine_fit_samples: member " + std::to_string(i) + " is null");
    check_fit_samples(*members[i], "combine_fit_samples");
    const FitSampleSet &a = *members[i]->set, &b = *members[0]->set;
    if (a.n_bins != b.n_bins || a.n_theta_h != b.n_theta_h || a.n_phi_h != b.n_phi_h || a.size() != b.size())
      throw InvalidArgument("combine_fit_samples: member " + std::to_string(i) + " uses a different sample set");
    if (!std::isfinite(weights[i]) || weights[i] < 0)
      throw InvalidArgument("combine_fit_samples: weight " + std::to_string(i) + " = " + std::to_string(weights[i]) +
                            " must be finite and >= 0");
    total += weights[i];
  }
  if (total <= 0) throw InvalidArgument("combine_fit_samples: all weights are zero");
  FitSamples out;
  out.set = members[0]->set;
  const std::size_t n = out.set->size();
  std::vector<double> acc(n * 3, 0.0);
  out.valid.assign(n, 1);
  for (std::size_t i = 0; i < members.size(); ++i) {
    if (weights[i] == 0) continue;
    const FitSamples& m = *members[i];
    for (std::size_t s = 0; s < n; ++s) {
      out.valid[s] &= m.valid[s];
      for (int c = 0; c < 3; ++c) acc[3 * s + c] += weights[i] * double(m.values[3 * s + c]);
    }
  }
  out.values.resize(n * 3);
  for (std::size_t s = 0; s < n; ++s)
    for (int c = 0; c < 3; ++c) out.values[3 * s + c] = out.valid[s] ? float(acc[3 * s + c]) : 0.0f;
  return out;
}

}  // namespace brdfmix

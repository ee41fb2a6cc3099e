#pragma once
// The samples a lobe fit (lobe_fit.h) is made on.
//
// Sample set: for each colour node b (cos_o = (b + 0.5) / W, wo in the xz-plane) a quadrature over
// the FULL incident hemisphere, parametrised by the half vector: theta_h on MERL's square-root warp
// (theta_h = u^2 pi/2, u at n_theta_h midpoints), phi_h at n_phi_h midpoints of [0, pi] (isotropy:
// the mirror half phi_h in [pi, 2 pi) has the same values, so weights are doubled), wi = reflect(wo, h).
// Weight = solid angle of wi: 4 (wo.h) sin(theta_h) dtheta_h dphi_h; samples with wi below the horizon
// are dropped. Values come from the table by trilinear lookup (invalid table samples stay invalid).
//
// Interactive use: FitSamples holds one material's values on the fixed sample set; the samples of a
// barycentric combination of materials are the same combination of their FitSamples (the BRDF is
// linear in the table), so a fit never needs the full tables (combine_fit_samples).
#include <cstdint>
#include <memory>
#include <vector>

#include "brdfmix/brdf/brdf_evaluator.h"
#include "brdfmix/brdf/tabular_brdf.h"

namespace brdfmix {

/// The fixed geometry of the fit's samples (shared by every material fitted with it).
struct FitSampleSet {
  int n_bins = 0, n_theta_h = 0, n_phi_h = 0;
  std::vector<int> bin_begin;  ///< #W+1: samples of node b are [bin_begin[b], bin_begin[b + 1])
  std::vector<double> wi;      ///< #N*3 incident directions (local frame, z = normal)
  std::vector<double> wo;      ///< #W*3 view direction of each node
  std::vector<double> cos_h;   ///< #N cosine of the half vector
  std::vector<double> weight;  ///< #N quadrature weight (solid angle of wi, sr)
  std::size_t size() const { return weight.size(); }
};

/// Builds the sample set. Throws InvalidArgument unless n_bins >= 1, n_theta_h >= 4, n_phi_h >= 2.
std::shared_ptr<const FitSampleSet> make_fit_sample_set(int n_bins = 32, int n_theta_h = 32, int n_phi_h = 16);

/// One material's values on a sample set.
struct FitSamples {
  std::shared_ptr<const FitSampleSet> set;
  std::vector<float> values;   ///< #N*3 BRDF values (1/sr), values[s * 3 + c]; 0 where invalid
  std::vector<uint8_t> valid;  ///< #N
};

/// Looks the table up (trilinear) at every sample. Throws InvalidArgument if a valid table value
/// is negative or not finite (naming the sample), or the table has the wrong size.
FitSamples sample_for_fit(const TabularBrdf& brdf, std::shared_ptr<const FitSampleSet> set);

/// Evaluates any BrdfEvaluator at the samples (used for analytic materials and tests).
FitSamples sample_for_fit(const BrdfEvaluator& brdf, std::shared_ptr<const FitSampleSet> set);

/// sum_i weights[i] * members[i]; a sample is valid only where every member with weight > 0 is.
/// Throws InvalidArgument on empty input, mismatched sample sets, or weights < 0 / all zero.
FitSamples combine_fit_samples(const std::vector<const FitSamples*>& members, const std::vector<double>& weights);

/// Throws InvalidArgument (its message starting with `what`) unless `samples` has a sample set and
/// one value triple and one mask entry per sample of it.
void check_fit_samples(const FitSamples& samples, const char* what);

}  // namespace brdfmix

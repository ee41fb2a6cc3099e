#pragma once
// A new material as a convex combination of tabulated ones (docs/PIPELINE.md §5): s = sum_i w_i T_i on
// full tables, validity masks intersected (an invalid sample in any member is invalid in the blend).
#include <cstddef>
#include <cstdint>
#include <vector>

#include "brdfmix/brdf/tabular_brdf.h"

namespace brdfmix {

/// Checks blend weights: at least one, each finite and >= 0, summing to 1 within 1e-6.
/// Throws InvalidArgument naming the offending index / the sum otherwise.
/// @param[in] weights  #K weights
void check_blend_weights(const std::vector<double>& weights);

/// Weighted sum of K tables given as raw arrays (no copies; used by the bindings on numpy memory).
/// Invalid output samples hold 0 in every channel.
/// @param[in]  values      #K pointers to merl::kValues floats (channel-major tables)
/// @param[in]  valid       #K pointers to merl::kSamples mask bytes (nonzero = valid)
/// @param[in]  weights     #K weights >= 0 summing to 1 (see check_blend_weights)
/// @param[out] out_values  merl::kValues floats
/// @param[out] out_valid   merl::kSamples bytes (1 = valid in every member)
void blend_tables(const std::vector<const float*>& values, const std::vector<const uint8_t*>& valid,
                  const std::vector<double>& weights, float* out_values, uint8_t* out_valid);

/// The same over TabularBrdf objects.
/// @param[in] tables   #K tables
/// @param[in] weights  #K weights >= 0 summing to 1
TabularBrdf blend_tables(const std::vector<const TabularBrdf*>& tables, const std::vector<double>& weights);

}  // namespace brdfmix

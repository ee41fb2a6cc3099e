#pragma once
// Tabulation of any BrdfEvaluator on the MERL grid. Each sample is evaluated at the bin start
// angles (merl::theta_h_of_bin, theta_d_of_bin, phi_d_of_bin) with phi_h = 0, directions from
// merl::directions_from_half_diff. A sample whose wi or wo is at or below the horizon (z <= 0) is
// not a physical configuration and is marked invalid, as is one the model declines (eval() false)
// or whose value is not finite; invalid samples store 0.
#include "brdfmix/brdf/brdf_evaluator.h"
#include "brdfmix/brdf/tabular_brdf.h"
#include "brdfmix/slices/image_slice.h"

namespace brdfmix {

/// The full table (#kSamples angular samples x 3 channels), computed in parallel (parallel_for over
/// theta_h x theta_d rows). `brdf.eval` must be thread-safe (const, no shared mutable state).
TabularBrdf tabulate(const BrdfEvaluator& brdf);

/// Only the phi_d = 90 deg plane (phi_d bin 90): 90 x 90 evaluations, identical to the values
/// tabulate() stores there.
SlicePlane tabulate_plane(const BrdfEvaluator& brdf);

}  // namespace brdfmix

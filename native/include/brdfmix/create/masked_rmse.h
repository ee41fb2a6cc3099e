#pragma once
// The smoothness measure of docs/PIPELINE.md §6 (thesis Eq. 2.3): RMSE between two tables over the
// samples that are valid in both and geometrically meaningful, per channel, averaged over RGB.
// Geometric exclusions (directions from the bin angles with phi_h = 0): theta_i > 80 deg or
// theta_o > 80 deg (grazing), the angle between wi and wo below 3 deg (retro-reflection, where
// measurements are unreliable), theta_d > 70 deg.
#include <Eigen/Core>
#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "brdfmix/brdf/tabular_brdf.h"

namespace brdfmix {

/// Pairwise inner products of K tables' differences to the first one, per channel, over the
/// samples that are geometrically kept and valid in all K tables.
struct CenteredGram {
  /// G[c](i, j) = sum_s (T_i - T_0)[c, s] * (T_j - T_0)[c, s]; each #K by #K
  std::array<Eigen::MatrixXd, 3> G;
  std::size_t count = 0;  ///< samples summed over
};

class MaskedRmse {
 public:
  /// Thresholds in degrees (the thesis' values by default).
  explicit MaskedRmse(double max_theta_io_deg = 80.0, double retro_deg = 3.0, double max_theta_d_deg = 70.0);

  /// merl::kSamples bytes, 1 = the sample enters the measure (before the tables' own masks).
  const std::vector<uint8_t>& geometric_mask() const { return mask_; }
  std::size_t geometric_count() const { return count_; }

  /// Per-channel RMSE over samples kept by the geometric mask and valid in both tables.
  /// Throws InvalidArgument when no sample remains.
  /// @param[in] a_values, b_values  merl::kValues floats each
  /// @param[in] a_valid, b_valid    merl::kSamples bytes each
  std::array<double, 3> per_channel(const float* a_values, const uint8_t* a_valid, const float* b_values,
                                    const uint8_t* b_valid) const;
  /// Mean over RGB of per_channel().
  double rmse(const float* a_values, const uint8_t* a_valid, const float* b_values, const uint8_t* b_valid) const;
  double rmse(const TabularBrdf& a, const TabularBrdf& b) const;

  /// Gram form for sequences of blends of the same K tables. Sums over the common mask of ALL K
  /// tables (a blend's mask is the intersection of its members', so blends over all K share it).
  /// Differences to table 0 avoid the cancellation of ||a||^2 - 2ab + ||b||^2 for close tables.
  /// @param[in] values  #K pointers to merl::kValues floats
  /// @param[in] valid   #K pointers to merl::kSamples bytes
  CenteredGram gram(const std::vector<const float*>& values, const std::vector<const uint8_t*>& valid) const;

  /// RMSE (mean over RGB) between the blends sum_i u_i T_i and sum_i v_i T_i from a CenteredGram:
  /// with d = u - v (sum d = 0), ||sum_i d_i T_i||^2 = d^T G d per channel.
  /// @param[in] u, v  #K weights each, each summing to 1 (InvalidArgument otherwise)
  static double rmse_from_gram(const CenteredGram& g, const Eigen::VectorXd& u, const Eigen::VectorXd& v);

  /// Consecutive RMSEs of a sequence of blends.
  /// @param[in] W  #S by #K weights, one blend per row
  /// @return #S-1 RMSEs, entry s between rows s and s+1
  static Eigen::VectorXd consecutive_rmse(const CenteredGram& g, const Eigen::MatrixXd& W);

 private:
  std::vector<uint8_t> mask_;
  std::size_t count_ = 0;
};

}  // namespace brdfmix

#pragma once
// Normalisation of the per-material feature vectors before clustering (docs/PIPELINE.md section 2).
// Every feature (column) is mapped independently, using statistics across materials (rows).
#include <Eigen/Core>
#include <string>

#include "brdfmix/slices/pairwise_distances.h"

namespace brdfmix {

enum class FeatureNormalization {
  kNone,         ///< features used as they are (copied)
  kZScore,       ///< (x - mean_f) / std_f, population std (ddof = 0); zero-spread features -> 0
  kLogRelative,  ///< log((x + eps) / (median_f + eps)) (Nielsen et al. 2015)
};

/// "none" | "zscore" | "log_relative" -> enum; InvalidArgument listing the valid names otherwise.
FeatureNormalization feature_normalization_from_string(const std::string& name);

/// Per-feature z-score across materials: (x - mean_f) / std_f with the population standard
/// deviation (divide by N, ddof = 0, as scikit-learn's StandardScaler). A feature has zero spread,
/// and maps to exactly 0 for every material, when std_f <= N * machine-eps * |mean_f| (that is,
/// its spread is at the rounding level of its mean; this includes exactly constant features) -
/// the same criterion StandardScaler uses to leave a constant feature unscaled.
/// @param[in] X  #N by #D features, finite, N >= 1
/// @return #N by #D normalised features
RowMatrixXd zscore_features(const Eigen::Ref<const RowMatrixXd>& X);

/// zscore_features without a second copy: overwrites X (for 512 x 512 slices a copy is 630 MB).
/// @param[in,out] X  #N by #D features
void zscore_features_in_place(Eigen::Ref<RowMatrixXd> X);

/// Log-relative mapping of Nielsen, Jensen and Ramamoorthi 2015 ("On optimal, minimal BRDF
/// sampling for reflectance acquisition", section 4): y = log((x + eps) / (x_ref + eps)) where
/// x_ref is the per-feature median across materials (for even N the mean of the two middle
/// values, as numpy.median) and eps > 0 keeps dark values finite. Nielsen et al. also weight the
/// BRDF by cos(theta_i) cos(theta_o) first; our features are image slices, so no weight is applied.
/// @param[in] X    #N by #D features, finite, every x > -eps (InvalidArgument names the first that is not)
/// @param[in] eps  offset > 0 (default 1e-3)
/// @return #N by #D mapped features
RowMatrixXd log_relative_features(const Eigen::Ref<const RowMatrixXd>& X, double eps = 1e-3);

/// Dispatches to zscore_features / log_relative_features / a copy.
/// @param[in] X       #N by #D features, finite
/// @param[in] method  normalisation
/// @param[in] eps     offset of the log-relative mapping (ignored otherwise)
RowMatrixXd normalize_features(const Eigen::Ref<const RowMatrixXd>& X, FeatureNormalization method, double eps = 1e-3);

}  // namespace brdfmix

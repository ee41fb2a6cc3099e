#pragma once
// The lookup texture that carries a LobeModel's view-dependent colours into Blender, plus its JSON
// sidecar (alphas, layout, fit quality, recipe).
//
// Image layout (float RGB, linear, load as Non-Color, Linear interpolation, Extend):
//   width  = W (one column per colour node; node b's texel centre is u = (b + 0.5) / W, so the node
//            group samples at u = cos(theta_o) = dot(N, Incoming) with no remapping);
//   height = (K + 1) * P, P = rows_per_term (default 4) identical rows per term, so bilinear
//            filtering at a block's centre never mixes two terms.
//   Terms in LobeModel's order: t = 0 the diffuse colour c_d (the Diffuse BSDF colour); t = k + 1
//   lobe k's GGX colour c_k; then, when the model has them, the sheen lobe's colour, and the K
//   Fresnel colours c_fk (lobe k's colour weighted by S(wi.h; fresnel_ior), sidecar "fresnel_ior",
//   term "fresnel<k+1>"; only Blender-renderable ones, check_fresnel_renderable). The retro term
//   has no layout. Term t covers Blender's v in [t / T, (t + 1) / T), T = n_terms(); sample it at
//   v = (t + 0.5) / T. Blender's v = 0 is the image's bottom row, so in file order (top row first)
//   term t occupies rows [(T - 1 - t) * P, (T - t) * P).
//   A model with neither sheen nor Fresnel has T = K + 1, the layout of every LUT before they existed;
//   a sidecar without "sheen_sigma" / "fresnel_ior" reads as a model without them.
#include <functional>
#include <string>
#include <vector>

#include "brdfmix/fit/lobe_fit.h"
#include "brdfmix/fit/lobe_model.h"
#include "brdfmix/io/image_io.h"

namespace brdfmix {

constexpr int kLutRowsPerTerm = 4;
constexpr int kMaxLutBins = 1 << 16;         ///< largest n_bins a sidecar may declare
constexpr int kMaxLutRowsPerTerm = 1 << 10;  ///< largest layout.rows_per_term
constexpr std::size_t kMaxLutSidecarBytes = std::size_t(16) << 20;

/// The texture of a model (see the layout above). Throws InvalidArgument for a bad model, one with a
/// retro term, or Fresnel terms that are not Blender-renderable.
Image lut_image(const LobeModel& model, int rows_per_term = kLutRowsPerTerm);

/// The model's colours read back from a texture (alphas, Smith form, sheen sigma and Fresnel IOR,
/// 0 = none, from the caller). Throws FormatError when the size disagrees with K, W, P, a term's rows
/// differ, or the Fresnel terms are not Blender-renderable.
LobeModel lobe_model_from_lut_image(const Image& image, const std::vector<double>& alphas, int n_bins,
                                    SmithG smith = SmithG::HeightCorrelated, int rows_per_term = kLutRowsPerTerm,
                                    double sheen_sigma = 0, double fresnel_ior = 0);

/// What a sidecar holds besides the colours.
struct LutInfo {
  LobeModel model;
  int rows_per_term = kLutRowsPerTerm;
  std::string recipe_json;     ///< as passed to bake_lut (re-serialised), "" if none
  double relative_error = -1;  ///< from the fit, -1 if baked without one
  double objective = -1;
  std::vector<double> per_bin_error;  ///< #W or empty (NaN entries stored as null)
  std::vector<int> capped_bins, filled_bins;
};

/// Writes the EXR texture and the JSON sidecar, each atomically. recipe_json must be empty or
/// valid JSON (InvalidArgument otherwise); fit (optional) adds its error report to the sidecar.
void bake_lut(const LobeModel& model, const std::string& exr_path, const std::string& json_path,
              const std::string& recipe_json = "", const FitResult* fit = nullptr, int rows_per_term = kLutRowsPerTerm);

/// Reads both files back. Throws IoError (missing / unreadable), FormatError (not a brdfmix LUT,
/// sizes disagree between the two files).
LutInfo read_lut(const std::string& exr_path, const std::string& json_path);

/// read_lut on a sidecar's text (json_name names it in errors): every size is range-checked before
/// load_image(max_values) is asked for the texture, which must hold at most max_values floats.
LutInfo lut_from_sidecar(const std::string& sidecar_text, const std::string& json_name,
                         const std::function<Image(std::size_t max_values)>& load_image);

}  // namespace brdfmix

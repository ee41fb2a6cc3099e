#pragma once
// Display encoding for previews, slice contact sheets and PNG files: exposure (in stops, like
// Blender's Film exposure), clamp to [0, 1], then the sRGB OETF (IEC 61966-2-1). NaN maps to 0.
#include <cstddef>
#include <vector>

#include "brdfmix/io/image_io.h"

namespace brdfmix {

/// sRGB opto-electronic transfer function of one linear value in [0, 1].
double srgb_oetf(double linear);

/// @param[in] linear    #n linear values
/// @param[in] exposure  stops: values are multiplied by 2^exposure before clamping
/// @return #n display values in [0, 1]
std::vector<float> tone_map_srgb(const float* linear, std::size_t n, float exposure);

/// The same for an image; with 2 or 4 channels the last one is alpha and is copied unchanged.
Image tone_map_srgb(const Image& linear, float exposure);

}  // namespace brdfmix

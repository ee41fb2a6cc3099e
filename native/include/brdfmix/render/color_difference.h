#pragma once
// Colour difference for the fidelity benchmark: linear sRGB (Rec. 709 primaries, D65) -> CIE XYZ ->
// CIELAB (D65 white = XYZ of linear RGB (1, 1, 1)), and CIEDE2000 (Sharma, Wu, Dalal 2005, with
// kL = kC = kH = 1).
#include <Eigen/Core>

namespace brdfmix {

using RowMatrixX3d = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>;

/// One linear sRGB colour to CIELAB (L in [0, 100] for rgb in [0, 1]; negative values allowed).
void linear_srgb_to_lab(const double rgb[3], double lab[3]);

/// CIEDE2000 difference of two CIELAB colours.
double ciede2000(const double lab1[3], const double lab2[3]);

/// @param[in] rgb  #N by 3 linear sRGB colours
/// @return #N by 3 CIELAB colours
RowMatrixX3d linear_srgb_to_lab(const RowMatrixX3d& rgb);

/// @param[in] lab1  #N by 3 CIELAB colours
/// @param[in] lab2  #N by 3 CIELAB colours (same N; else InvalidArgument)
/// @return #N CIEDE2000 differences
Eigen::VectorXd ciede2000(const RowMatrixX3d& lab1, const RowMatrixX3d& lab2);

}  // namespace brdfmix

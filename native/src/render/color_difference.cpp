#include "brdfmix/render/color_difference.h"

#include <cmath>
#include <string>

#include "brdfmix/base/error.h"

namespace brdfmix {
namespace {

constexpr double kPi = 3.14159265358979323846;
inline double deg(double rad) { return rad * 180 / kPi; }
inline double rad(double d) { return d * kPi / 180; }

// CIE 1976 f(t): cube root above (6/29)^3, linear below (keeps L* continuous and defined for t < 0).
inline double lab_f(double t) {
  constexpr double e = 216.0 / 24389.0;
  return t > e ? std::cbrt(t) : (24389.0 / 27.0 * t + 16) / 116;
}

}  // namespace

void linear_srgb_to_lab(const double rgb[3], double lab[3]) {
  // IEC 61966-2-1 matrix (linear sRGB -> XYZ, D65).
  const double X = 0.4124564 * rgb[0] + 0.3575761 * rgb[1] + 0.1804375 * rgb[2];
  const double Y = 0.2126729 * rgb[0] + 0.7151522 * rgb[1] + 0.0721750 * rgb[2];
  const double Z = 0.0193339 * rgb[0] + 0.1191920 * rgb[1] + 0.9503041 * rgb[2];
  // White = XYZ of rgb (1, 1, 1), so white maps to exactly (100, 0, 0).
  constexpr double Xn = 0.4124564 + 0.3575761 + 0.1804375;
  constexpr double Yn = 0.2126729 + 0.7151522 + 0.0721750;
  constexpr double Zn = 0.0193339 + 0.1191920 + 0.9503041;
  const double fx = lab_f(X / Xn), fy = lab_f(Y / Yn), fz = lab_f(Z / Zn);
  lab[0] = 116 * fy - 16;
  lab[1] = 500 * (fx - fy);
  lab[2] = 200 * (fy - fz);
}

double ciede2000(const double lab1[3], const double lab2[3]) {
  const double L1 = lab1[0], a1 = lab1[1], b1 = lab1[2];
  const double L2 = lab2[0], a2 = lab2[1], b2 = lab2[2];
  const double C1 = std::hypot(a1, b1), C2 = std::hypot(a2, b2);
  const double Cb = 0.5 * (C1 + C2);
  const double Cb7 = std::pow(Cb, 7);
  const double G = 0.5 * (1 - std::sqrt(Cb7 / (Cb7 + std::pow(25.0, 7))));
  const double a1p = (1 + G) * a1, a2p = (1 + G) * a2;
  const double C1p = std::hypot(a1p, b1), C2p = std::hypot(a2p, b2);
  // Hue angles in degrees [0, 360); 0 for achromatic colours (paper eq. 4).
  auto hue = [](double b, double ap) {
    if (b == 0 && ap == 0) return 0.0;
    double h = deg(std::atan2(b, ap));
    return h < 0 ? h + 360 : h;
  };
  const double h1p = hue(b1, a1p), h2p = hue(b2, a2p);
  const double dLp = L2 - L1, dCp = C2p - C1p;
  double dhp = 0;
  if (C1p * C2p != 0) {
    dhp = h2p - h1p;
    if (dhp > 180)
      dhp -= 360;
    else if (dhp < -180)
      dhp += 360;
  }
  const double dHp = 2 * std::sqrt(C1p * C2p) * std::sin(rad(dhp / 2));
  const double Lbp = 0.5 * (L1 + L2), Cbp = 0.5 * (C1p + C2p);
  double hbp = h1p + h2p;
  if (C1p * C2p != 0) {
    if (std::fabs(h1p - h2p) <= 180)
      hbp = 0.5 * (h1p + h2p);
    else if (h1p + h2p < 360)
      hbp = 0.5 * (h1p + h2p + 360);
    else
      hbp = 0.5 * (h1p + h2p - 360);
  }
  const double T = 1 - 0.17 * std::cos(rad(hbp - 30)) + 0.24 * std::cos(rad(2 * hbp)) +
                   0.32 * std::cos(rad(3 * hbp + 6)) - 0.20 * std::cos(rad(4 * hbp - 63));
  const double dtheta = 30 * std::exp(-((hbp - 275) / 25) * ((hbp - 275) / 25));
  const double Cbp7 = std::pow(Cbp, 7);
  const double RC = 2 * std::sqrt(Cbp7 / (Cbp7 + std::pow(25.0, 7)));
  const double Lb50 = (Lbp - 50) * (Lbp - 50);
  const double SL = 1 + 0.015 * Lb50 / std::sqrt(20 + Lb50);
  const double SC = 1 + 0.045 * Cbp;
  const double SH = 1 + 0.015 * Cbp * T;
  const double RT = -std::sin(rad(2 * dtheta)) * RC;
  const double tL = dLp / SL, tC = dCp / SC, tH = dHp / SH;
  return std::sqrt(tL * tL + tC * tC + tH * tH + RT * tC * tH);
}

RowMatrixX3d linear_srgb_to_lab(const RowMatrixX3d& rgb) {
  RowMatrixX3d lab(rgb.rows(), 3);
  for (Eigen::Index i = 0; i < rgb.rows(); ++i) linear_srgb_to_lab(rgb.row(i).data(), lab.row(i).data());
  return lab;
}

Eigen::VectorXd ciede2000(const RowMatrixX3d& lab1, const RowMatrixX3d& lab2) {
  if (lab1.rows() != lab2.rows())
    throw InvalidArgument("ciede2000: lab1 has " + std::to_string(lab1.rows()) + " colours but lab2 has " +
                          std::to_string(lab2.rows()) + "; give the same number of rows");
  Eigen::VectorXd d(lab1.rows());
  for (Eigen::Index i = 0; i < lab1.rows(); ++i) d[i] = ciede2000(lab1.row(i).data(), lab2.row(i).data());
  return d;
}

}  // namespace brdfmix

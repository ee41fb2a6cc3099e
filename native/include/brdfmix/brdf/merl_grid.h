#pragma once
// The MERL sampling grid in Rusinkiewicz (half/difference) coordinates, as in docs/PIPELINE.md §0:
// 90 theta_h bins with theta_h = (i/90)^2 * pi/2 (square-root warp), 90 theta_d bins (j/90 * pi/2),
// 180 phi_d bins over [0, pi) (reciprocity folds phi_d + pi onto phi_d), 3 channels.
// Flat sample index = phi_d + 180 * (theta_d + 90 * theta_h), channel-major in files and tables.
#include <array>
#include <cmath>
#include <cstddef>

namespace brdfmix {
namespace merl {

constexpr int kThetaH = 90;
constexpr int kThetaD = 90;
constexpr int kPhiD = 180;
constexpr std::size_t kSamples = std::size_t(kThetaH) * kThetaD * kPhiD;  // 1,458,000
constexpr std::size_t kValues = 3 * kSamples;                             // 4,374,000
constexpr double kPi = 3.14159265358979323846;

/// Per-channel factors: physical value (1/sr) = stored value * scale.
constexpr std::array<double, 3> kChannelScale = {1.0 / 1500.0, 1.15 / 1500.0, 1.66 / 1500.0};

constexpr std::size_t sample_index(int theta_h, int theta_d, int phi_d) {
  return std::size_t(phi_d) + std::size_t(kPhiD) * (std::size_t(theta_d) + std::size_t(kThetaD) * std::size_t(theta_h));
}

/// Angle (radians) at the start of each bin, i.e. the angle a tabulation evaluates at.
inline double theta_h_of_bin(int i) {
  const double u = double(i) / kThetaH;
  return u * u * (kPi / 2);
}
inline double theta_d_of_bin(int j) { return double(j) / kThetaD * (kPi / 2); }
inline double phi_d_of_bin(int k) { return double(k) / kPhiD * kPi; }

/// Continuous (fractional) bin coordinates of an angle; floor() gives MERL's own bin.
/// theta_h in [0, pi/2], theta_d in [0, pi/2], phi_d any (folded to [0, pi)).
inline double theta_h_coord(double theta_h) {
  if (theta_h <= 0) return 0;
  return std::sqrt(theta_h / (kPi / 2)) * kThetaH;
}
inline double theta_d_coord(double theta_d) { return theta_d / (kPi / 2) * kThetaD; }
inline double phi_d_coord(double phi_d) {
  double p = std::fmod(phi_d, kPi);
  if (p < 0) p += kPi;
  return p / kPi * kPhiD;
}

/// Rusinkiewicz angles of a pair of unit directions in the local frame (z = normal).
struct HalfDiff {
  double theta_h, phi_h, theta_d, phi_d;
};
HalfDiff half_diff_from_directions(const double wi[3], const double wo[3]);

/// The inverse: directions for given half/difference angles (phi_h as given).
void directions_from_half_diff(double theta_h, double phi_h, double theta_d, double phi_d, double wi[3], double wo[3]);

}  // namespace merl
}  // namespace brdfmix

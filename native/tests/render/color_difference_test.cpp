// CIEDE2000 against the published test data of Sharma, Wu, Dalal (2005), Table 1 (all 34 pairs),
// and the sRGB -> CIELAB conversion against published values of the sRGB primaries.
#include "brdfmix/render/color_difference.h"

#include <gtest/gtest.h>

#include <cmath>

#include "brdfmix/base/error.h"

namespace {

struct Pair {
  double lab1[3], lab2[3], de00;
};

// Sharma, Wu, Dalal, "The CIEDE2000 color-difference formula: implementation notes, supplementary
// test data, and mathematical observations", Color Res. Appl. 30(1), 2005, Table 1.
const Pair kSharma[34] = {
    {{50.0000, 2.6772, -79.7751}, {50.0000, 0.0000, -82.7485}, 2.0425},
    {{50.0000, 3.1571, -77.2803}, {50.0000, 0.0000, -82.7485}, 2.8615},
    {{50.0000, 2.8361, -74.0200}, {50.0000, 0.0000, -82.7485}, 3.4412},
    {{50.0000, -1.3802, -84.2814}, {50.0000, 0.0000, -82.7485}, 1.0000},
    {{50.0000, -1.1848, -84.8006}, {50.0000, 0.0000, -82.7485}, 1.0000},
    {{50.0000, -0.9009, -85.5211}, {50.0000, 0.0000, -82.7485}, 1.0000},
    {{50.0000, 0.0000, 0.0000}, {50.0000, -1.0000, 2.0000}, 2.3669},
    {{50.0000, -1.0000, 2.0000}, {50.0000, 0.0000, 0.0000}, 2.3669},
    {{50.0000, 2.4900, -0.0010}, {50.0000, -2.4900, 0.0009}, 7.1792},
    {{50.0000, 2.4900, -0.0010}, {50.0000, -2.4900, 0.0010}, 7.1792},
    {{50.0000, 2.4900, -0.0010}, {50.0000, -2.4900, 0.0011}, 7.2195},
    {{50.0000, 2.4900, -0.0010}, {50.0000, -2.4900, 0.0012}, 7.2195},
    {{50.0000, -0.0010, 2.4900}, {50.0000, 0.0009, -2.4900}, 4.8045},
    {{50.0000, -0.0010, 2.4900}, {50.0000, 0.0010, -2.4900}, 4.8045},
    {{50.0000, -0.0010, 2.4900}, {50.0000, 0.0011, -2.4900}, 4.7461},
    {{50.0000, 2.5000, 0.0000}, {50.0000, 0.0000, -2.5000}, 4.3065},
    {{50.0000, 2.5000, 0.0000}, {73.0000, 25.0000, -18.0000}, 27.1492},
    {{50.0000, 2.5000, 0.0000}, {61.0000, -5.0000, 29.0000}, 22.8977},
    {{50.0000, 2.5000, 0.0000}, {56.0000, -27.0000, -3.0000}, 31.9030},
    {{50.0000, 2.5000, 0.0000}, {58.0000, 24.0000, 15.0000}, 19.4535},
    {{50.0000, 2.5000, 0.0000}, {50.0000, 3.1736, 0.5854}, 1.0000},
    {{50.0000, 2.5000, 0.0000}, {50.0000, 3.2972, 0.0000}, 1.0000},
    {{50.0000, 2.5000, 0.0000}, {50.0000, 1.8634, 0.5757}, 1.0000},
    {{50.0000, 2.5000, 0.0000}, {50.0000, 3.2592, 0.3350}, 1.0000},
    {{60.2574, -34.0099, 36.2677}, {60.4626, -34.1751, 39.4387}, 1.2644},
    {{63.0109, -31.0961, -5.8663}, {62.8187, -29.7946, -4.0864}, 1.2630},
    {{61.2901, 3.7196, -5.3901}, {61.4292, 2.2480, -4.9620}, 1.8731},
    {{35.0831, -44.1164, 3.7933}, {35.0232, -40.0716, 1.5901}, 1.8645},
    {{22.7233, 20.0904, -46.6940}, {23.0331, 14.9730, -42.5619}, 2.0373},
    {{36.4612, 47.8580, 18.3852}, {36.2715, 50.5065, 21.2231}, 1.4146},
    {{90.8027, -2.0831, 1.4410}, {91.1528, -1.6435, 0.0447}, 1.4441},
    {{90.9257, -0.5406, -0.9208}, {88.6381, -0.8985, -0.7239}, 1.5381},
    {{6.7747, -0.2908, -2.4247}, {5.8714, -0.0985, -2.2286}, 0.6377},
    {{2.0776, 0.0795, -1.1350}, {0.9033, -0.0636, -0.5514}, 0.9082},
};

TEST(Ciede2000, SharmaWuDalalTestData) {
  for (int i = 0; i < 34; ++i) {
    const Pair& p = kSharma[i];
    // The table rounds to 4 decimals.
    EXPECT_NEAR(brdfmix::ciede2000(p.lab1, p.lab2), p.de00, 5e-5) << "pair " << i + 1;
    EXPECT_NEAR(brdfmix::ciede2000(p.lab2, p.lab1), p.de00, 5e-5) << "pair " << i + 1 << " swapped";
  }
}

TEST(Ciede2000, ZeroForIdenticalColours) {
  for (const Pair& p : kSharma) EXPECT_EQ(brdfmix::ciede2000(p.lab1, p.lab1), 0.0);
}

TEST(Ciede2000, BatchMatchesSingleAndChecksRows) {
  brdfmix::RowMatrixX3d a(34, 3), b(34, 3);
  for (int i = 0; i < 34; ++i)
    for (int c = 0; c < 3; ++c) {
      a(i, c) = kSharma[i].lab1[c];
      b(i, c) = kSharma[i].lab2[c];
    }
  const Eigen::VectorXd d = brdfmix::ciede2000(a, b);
  for (int i = 0; i < 34; ++i) EXPECT_NEAR(d[i], kSharma[i].de00, 5e-5);
  brdfmix::RowMatrixX3d short_b = b.topRows(3);
  try {
    brdfmix::ciede2000(a, short_b);
    FAIL() << "expected InvalidArgument";
  } catch (const brdfmix::InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("34"), std::string::npos) << e.what();
  }
}

// Published CIELAB (D65) of the sRGB primaries and white (e.g. Lindbloom's calculator).
TEST(LinearSrgbToLab, PrimariesAndWhite) {
  const double cases[5][6] = {
      {1, 1, 1, 100.0, 0.0, 0.0},
      {1, 0, 0, 53.2408, 80.0925, 67.2032},
      {0, 1, 0, 87.7347, -86.1827, 83.1793},
      {0, 0, 1, 32.2970, 79.1875, -107.8602},
      {0, 0, 0, 0.0, 0.0, 0.0},
  };
  for (const auto& c : cases) {
    double lab[3];
    brdfmix::linear_srgb_to_lab(c, lab);
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(lab[k], c[3 + k], 2e-3) << c[0] << c[1] << c[2] << " channel " << k;
  }
}

TEST(LinearSrgbToLab, GreyLightnessIsCieL) {
  // Neutral greys: a = b = 0 and L* = 116 Y^(1/3) - 16 above the linear toe, 903.3 Y below it.
  for (double y : {0.001, 0.005, 0.18, 0.5, 0.9}) {
    const double rgb[3] = {y, y, y};
    double lab[3];
    brdfmix::linear_srgb_to_lab(rgb, lab);
    const double expected = y > 216.0 / 24389.0 ? 116 * std::cbrt(y) - 16 : 24389.0 / 27.0 * y;
    EXPECT_NEAR(lab[0], expected, 1e-9);
    EXPECT_NEAR(lab[1], 0, 1e-9);
    EXPECT_NEAR(lab[2], 0, 1e-9);
  }
}

}  // namespace

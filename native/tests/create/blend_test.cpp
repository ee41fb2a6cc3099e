#include "brdfmix/create/blend.h"

#include <gtest/gtest.h>

#include <cmath>

#include "brdfmix/base/error.h"
#include "test_util.h"

using namespace brdfmix;

TEST(Blend, MatchesScalarWeightedSumAndIntersectsMasks) {
  const TabularBrdf a = brdfmix_test::random_table(1), b = brdfmix_test::random_table(2),
                    c = brdfmix_test::random_table(3);
  TabularBrdf bm = b;
  bm.valid[5] = 0;  // invalid only in b
  const std::vector<double> w = {0.2, 0.5, 0.3};
  const TabularBrdf s = blend_tables({&a, &bm, &c}, w);
  std::size_t checked = 0;
  for (std::size_t i = 0; i < merl::kSamples; i += 7) {
    const bool ok = a.valid[i] && bm.valid[i] && c.valid[i];
    ASSERT_EQ(s.valid[i], ok) << i;
    for (int ch = 0; ch < 3; ++ch) {
      const double want = ok ? 0.2 * a.at(ch, i) + 0.5 * bm.at(ch, i) + 0.3 * c.at(ch, i) : 0.0;
      ASSERT_NEAR(s.at(ch, i), want, 1e-5 * (1 + std::abs(want))) << i;
    }
    ++checked;
  }
  EXPECT_GT(checked, 100000u);
  EXPECT_EQ(s.valid[5], 0);
  EXPECT_EQ(s.at(0, 5), 0.0f);
}

TEST(Blend, UnitWeightReproducesTheTableExactly) {
  const TabularBrdf a = brdfmix_test::random_table(4), b = brdfmix_test::random_table(5);
  const TabularBrdf s = blend_tables({&a, &b}, {0.0, 1.0});
  TabularBrdf want = b;
  for (std::size_t i = 0; i < merl::kSamples; ++i)
    if (!a.valid[i]) {  // masks intersect even for a zero weight: callers drop zero-weight members
      want.valid[i] = 0;
      for (int c = 0; c < 3; ++c) want.at(c, i) = 0;
    }
  EXPECT_EQ(s.values, want.values);
  EXPECT_EQ(s.valid, want.valid);
  const TabularBrdf one = blend_tables({&a}, {1.0});
  EXPECT_EQ(one.values, a.values);
}

TEST(Blend, RejectsBadWeights) {
  const TabularBrdf a = brdfmix_test::random_table(6), b = brdfmix_test::random_table(7);
  EXPECT_THROW(blend_tables({&a, &b}, {0.7, 0.7}), InvalidArgument);
  EXPECT_THROW(blend_tables({&a, &b}, {1.5, -0.5}), InvalidArgument);
  EXPECT_THROW(blend_tables({&a, &b}, {1.0}), InvalidArgument);
  EXPECT_THROW(blend_tables({}, {}), InvalidArgument);
  EXPECT_THROW(blend_tables({&a, &b}, {NAN, 1.0}), InvalidArgument);
  try {
    blend_tables({&a, &b}, {0.5, 0.6});
    FAIL();
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("sum to 1"), std::string::npos) << e.what();
  }
}

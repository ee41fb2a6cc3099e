#include "brdfmix/create/masked_rmse.h"

#include <gtest/gtest.h>

#include <cmath>

#include "brdfmix/base/error.h"
#include "brdfmix/create/blend.h"
#include "test_util.h"

using namespace brdfmix;

namespace {
double deg(double r) { return r * 180 / merl::kPi; }
}  // namespace

TEST(MaskedRmse, GeometricMaskFollowsTheThreeRules) {
  const MaskedRmse m;
  // Closed forms: wi and wo are mirror images about h, so the angle between them is 2 theta_d;
  // at theta_h = 0 both directions make angle theta_d with the normal.
  for (int j = 0; j < merl::kThetaD; ++j) {
    const double td = deg(merl::theta_d_of_bin(j));
    const bool want = td <= 70 && 2 * td >= 3;
    EXPECT_EQ(m.geometric_mask()[merl::sample_index(0, j, 90)], want) << j;
  }
  // theta_h = theta_d = 45 deg at phi_d = 0: one direction lies at 90 deg (grazing) -> excluded.
  const int i45 = int(std::round(std::sqrt(0.5) * 90));
  EXPECT_EQ(m.geometric_mask()[merl::sample_index(i45, 45, 0)], 0);
  // Count equals a brute-force recount with the public geometry helpers.
  std::size_t n = 0;
  for (std::size_t s = 0; s < merl::kSamples; ++s) n += m.geometric_mask()[s];
  EXPECT_EQ(n, m.geometric_count());
  EXPECT_GT(n, merl::kSamples / 5);
  EXPECT_LT(n, merl::kSamples);
}

TEST(MaskedRmse, ConstantOffsetGivesThatOffset) {
  const MaskedRmse m;
  TabularBrdf a = brdfmix_test::random_table(11), b = a;
  for (std::size_t s = 0; s < merl::kSamples; ++s) {
    b.at(0, s) += 0.5f;
    b.at(1, s) -= 0.25f;
  }
  const auto r = m.per_channel(a.values.data(), a.valid.data(), b.values.data(), b.valid.data());
  EXPECT_NEAR(r[0], 0.5, 1e-6);
  EXPECT_NEAR(r[1], 0.25, 1e-6);
  EXPECT_NEAR(r[2], 0.0, 1e-12);
  EXPECT_NEAR(m.rmse(a, b), 0.25, 1e-6);
  EXPECT_EQ(m.rmse(a, a), 0.0);
  // Differences outside the geometric mask do not count.
  TabularBrdf c = a;
  for (std::size_t s = 0; s < merl::kSamples; ++s)
    if (!m.geometric_mask()[s]) c.at(2, s) += 100.0f;
  EXPECT_EQ(m.rmse(a, c), 0.0);
}

TEST(MaskedRmse, GramFormEqualsDirectRmseOfBlends) {
  const MaskedRmse m;
  std::vector<TabularBrdf> t;
  for (unsigned k = 0; k < 4; ++k) t.push_back(brdfmix_test::random_table(20 + k));
  t[2].valid[12345] = 0;
  std::vector<const TabularBrdf*> ptrs;
  std::vector<const float*> v;
  std::vector<const uint8_t*> mk;
  for (const auto& x : t) {
    ptrs.push_back(&x);
    v.push_back(x.values.data());
    mk.push_back(x.valid.data());
  }
  const CenteredGram g = m.gram(v, mk);
  Eigen::MatrixXd W(3, 4);
  W << 0.1, 0.2, 0.3, 0.4,     //
      0.25, 0.25, 0.25, 0.25,  //
      0.7, 0.0, 0.1, 0.2;
  const Eigen::VectorXd seq = MaskedRmse::consecutive_rmse(g, W);
  ASSERT_EQ(seq.size(), 2);
  for (int s = 0; s < 2; ++s) {
    std::vector<double> a(4), b(4);
    for (int k = 0; k < 4; ++k) a[k] = W(s, k), b[k] = W(s + 1, k);
    const TabularBrdf A = blend_tables(ptrs, a), B = blend_tables(ptrs, b);
    const double direct = m.rmse(A, B);
    EXPECT_NEAR(seq[s], direct, 1e-5 * direct) << s;
    EXPECT_GT(direct, 0.01);
  }
  EXPECT_THROW(MaskedRmse::rmse_from_gram(g, Eigen::VectorXd::Ones(4), Eigen::VectorXd::Ones(4) / 4), InvalidArgument);
  EXPECT_THROW(MaskedRmse::rmse_from_gram(g, Eigen::VectorXd::Ones(3) / 3, Eigen::VectorXd::Ones(3) / 3),
               InvalidArgument);
}

TEST(MaskedRmse, NoCommonSampleIsAnError) {
  const MaskedRmse m;
  TabularBrdf a = brdfmix_test::random_table(30), b = a;
  std::fill(b.valid.begin(), b.valid.end(), 0);
  EXPECT_THROW(m.rmse(a, b), InvalidArgument);
}

// Nelder-Mead (nelder_mead.h) against known minima: a quadratic bowl, Rosenbrock's valley, a
// minimum outside the box (found on its boundary), and the evaluation budget.
#include "brdfmix/fit/nelder_mead.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

using namespace brdfmix;

TEST(NelderMead, FindsTheMinimumOfAQuadraticBowl) {
  int calls = 0;
  auto f = [&](const std::vector<double>& x) {
    ++calls;
    return (x[0] - 0.3) * (x[0] - 0.3) + 2 * (x[1] + 0.7) * (x[1] + 0.7) + 0.5 * (x[2] - 1.1) * (x[2] - 1.1);
  };
  NelderMeadOptions o;
  o.step = 0.5;
  o.x_tolerance = 1e-8;
  o.f_tolerance = 0;
  o.max_evaluations = 2000;
  const auto x = nelder_mead(f, {0, 0, 0}, o);
  ASSERT_EQ(x.size(), 3u);
  EXPECT_NEAR(x[0], 0.3, 1e-6);
  EXPECT_NEAR(x[1], -0.7, 1e-6);
  EXPECT_NEAR(x[2], 1.1, 1e-6);
  EXPECT_LE(calls, 2000 + 3 + 1);  // the budget is checked once per step (a shrink adds n)
}

TEST(NelderMead, FollowsRosenbrocksValleyToItsMinimum) {
  auto f = [](const std::vector<double>& x) { return 100 * std::pow(x[1] - x[0] * x[0], 2) + std::pow(1 - x[0], 2); };
  NelderMeadOptions o;
  o.step = 0.1;
  o.x_tolerance = 1e-10;
  o.f_tolerance = 0;
  o.max_evaluations = 5000;
  const auto x = nelder_mead(f, {-1.2, 1.0}, o);
  EXPECT_NEAR(x[0], 1.0, 1e-4);
  EXPECT_NEAR(x[1], 1.0, 1e-4);
}

TEST(NelderMead, StaysInTheBoxAndEndsOnItsNearestFace) {
  // Unconstrained minimum at x = 5: with the box [-1, 2] the constrained one is x = 2.
  auto f = [](const std::vector<double>& x) { return (x[0] - 5) * (x[0] - 5) + (x[1] - 0.5) * (x[1] - 0.5); };
  NelderMeadOptions o;
  o.step = 0.25;
  o.lo = -1;
  o.hi = 2;
  o.x_tolerance = 1e-9;
  o.f_tolerance = 0;
  o.max_evaluations = 2000;
  bool inside = true;
  auto g = [&](const std::vector<double>& x) {
    for (double v : x) inside = inside && v >= -1 && v <= 2;
    return f(x);
  };
  const auto x = nelder_mead(g, {3.0, -4.0}, o);  // the start is clamped into the box too
  EXPECT_TRUE(inside);
  EXPECT_NEAR(x[0], 2.0, 1e-6);
  EXPECT_NEAR(x[1], 0.5, 1e-6);
}

TEST(NelderMead, StopsAtTheEvaluationBudget) {
  int calls = 0;
  auto f = [&](const std::vector<double>& x) {
    ++calls;
    return std::pow(x[1] - x[0] * x[0], 2) * 100 + std::pow(1 - x[0], 2);
  };
  NelderMeadOptions o;
  o.x_tolerance = 0;
  o.f_tolerance = 0;
  o.max_evaluations = 25;
  nelder_mead(f, {-1.2, 1.0}, o);
  EXPECT_GE(calls, 25);
  EXPECT_LE(calls, 25 + 2 + 1);  // one step may finish past the budget (a shrink evaluates n more)
}

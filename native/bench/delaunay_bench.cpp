// Timing of DelaunayD: construction for N random points in d dimensions and 10^4 locations
// (single-threaded locate, and locate_many), plus projections of outside queries.
#include <chrono>
#include <cstdio>
#include <random>

#include "brdfmix/create/delaunay_d.h"

using namespace brdfmix;
using Clock = std::chrono::steady_clock;

static double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

int main() {
  for (int d : {3, 5, 7}) {
    const int n = 100, m = 10000;
    std::mt19937_64 rng(1);
    std::normal_distribution<double> g(0.0, 1.0);
    std::uniform_int_distribution<int> pick(0, n - 1);
    DelaunayD::RowMatrixXd P(n, d), Q = DelaunayD::RowMatrixXd::Zero(m, d), O(200, d);
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < d; ++j) P(i, j) = g(rng);
    for (int q = 0; q < m; ++q)
      for (int k = 0; k < 4; ++k) Q.row(q) += 0.25 * P.row(pick(rng));
    for (int q = 0; q < O.rows(); ++q)
      for (int j = 0; j < d; ++j) O(q, j) = 5.0 * g(rng);
    auto t0 = Clock::now();
    const DelaunayD t(P);
    const double build = seconds_since(t0);
    t0 = Clock::now();
    double sink = 0;
    for (int q = 0; q < m; ++q) sink += t.locate(Q.row(q).transpose()).barycentric[0];
    const double single = seconds_since(t0);
    t0 = Clock::now();
    const DelaunayLocations many = t.locate_many(Q);
    const double vec = seconds_since(t0);
    t0 = Clock::now();
    const DelaunayLocations proj = t.locate_many(O, true);
    const double project = seconds_since(t0);
    std::printf(
        "d=%d N=%d: %lld simplices, build %.3f s; 1e4 locate %.3f s; locate_many %.3f s; "
        "200 projections %.3f s (%.2f ms each) [%g %g]\n",
        d, n, (long long)t.num_simplices(), build, single, vec, project, 1e3 * project / 200, sink,
        many.barycentric(0, 0) + proj.projection_distance[0]);
  }
  return 0;
}

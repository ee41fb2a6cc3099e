// C++-only timing of the reference sphere renderer (no Python, no table copy): 256 x 256, a
// full tabular BRDF with trilinear lookup, 3 directional lights / the sky / the constant
// environment. Prints best wall time and the process CPU time of that run.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <functional>
#include <memory>
#include <random>

#include "brdfmix/base/parallel.h"
#include "brdfmix/brdf/tabular_evaluator.h"
#include "brdfmix/render/sphere_renderer.h"

namespace {

void time_it(const char* label, int repeat, const std::function<void()>& f) {
  double best = 1e300, cpu_of_best = 0;
  for (int r = 0; r < repeat; ++r) {
    const auto t0 = std::chrono::steady_clock::now();
    const std::clock_t c0 = std::clock();
    f();
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const double cpu = double(std::clock() - c0) / CLOCKS_PER_SEC;
    if (wall < best) best = wall, cpu_of_best = cpu;
  }
  std::printf("  %-52s %9.1f ms wall  %9.1f ms cpu\n", label, best * 1e3, cpu_of_best * 1e3);
}

}  // namespace

int main() {
  using namespace brdfmix;
  // A glossy synthetic table: Lambert 0.5/pi + a peak in theta_h, with seeded noise.
  auto table = std::make_shared<TabularBrdf>();
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<float> noise(0.95f, 1.05f);
  for (int i = 0; i < merl::kThetaH; ++i)
    for (std::size_t s = std::size_t(i) * merl::kThetaD * merl::kPhiD;
         s < std::size_t(i + 1) * merl::kThetaD * merl::kPhiD; ++s)
      for (int c = 0; c < 3; ++c)
        table->at(c, s) = float((0.5 / merl::kPi + 20 * std::exp(-merl::theta_h_of_bin(i) / 0.05)) * noise(rng));
  const TabularEvaluator brdf(table);
  SphereRenderOptions o;
  o.lights = {{{0.3, 0.5, 0.81}, {2.0, 1.5, 0.75}}, {{-0.8, 0.2, 0.4}, {0.5, 1.0, 2.0}}, {{0.1, -0.6, 0.7}, {1, 1, 1}}};
  std::printf("render_sphere 256 x 256, tabular BRDF (trilinear), %u worker threads\n", worker_count());
  time_it("3 directional lights", 10, [&] { render_sphere(brdf, o); });
  SphereRenderOptions sky = o;
  sky.lights.clear();
  sky.environment = EnvironmentKind::Sky;
  time_it("sky environment (128 lights)", 2, [&] { render_sphere(brdf, sky); });
  SphereRenderOptions env = o;
  env.lights.clear();
  env.environment = EnvironmentKind::Constant;
  env.env_samples = 1024;
  env.env_albedo_nodes = 256;
  time_it("constant env, 968 nodes, env_albedo_nodes=256", 3, [&] { render_sphere(brdf, env); });
  env.env_albedo_nodes = 0;
  time_it("constant env, 968 nodes per pixel", 1, [&] { render_sphere(brdf, env); });
  return 0;
}

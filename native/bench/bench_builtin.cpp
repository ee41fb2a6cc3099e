// Times the built-in database: model construction (albedo tables, normalisations), full-grid
// tabulation and plane tabulation per material, and reports wall and process CPU seconds.
// Usage: bench_builtin [name ...]   (default: one material per category)
#include <chrono>
#include <cstdio>
#include <ctime>
#include <string>
#include <vector>

#include "brdfmix/base/parallel.h"
#include "brdfmix/io/builtin_database.h"

using namespace brdfmix;

int main(int argc, char** argv) {
  std::vector<std::string> wanted(argv + 1, argv + argc);
  if (wanted.empty())
    wanted = {"gold-polished",     "red-acrylic-paint", "red-metallic-paint",    "red-plastic-glossy",   "red-phenolic",
              "red-fabric-velvet", "black-rubber",      "cherry-wood-varnished", "white-marble-polished"};
  const auto materials = builtin_materials();
  std::printf("%u worker threads, %zu materials\n", worker_count(), materials.size());
  std::printf("%-24s %10s %10s %10s %10s %10s\n", "material", "build_cpu", "table_wall", "table_cpu", "plane_wall",
              "Msamples/s");
  for (const auto& name : wanted)
    for (const auto& m : materials) {
      if (m->name() != name) continue;
      const auto& b = dynamic_cast<const BuiltinMaterial&>(*m);
      std::clock_t c0 = std::clock();
      b.evaluator();
      const double build_cpu = double(std::clock() - c0) / CLOCKS_PER_SEC;
      c0 = std::clock();
      auto t0 = std::chrono::steady_clock::now();
      const TabularBrdf t = m->table();
      const double table_wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      const double table_cpu = double(std::clock() - c0) / CLOCKS_PER_SEC;
      t0 = std::chrono::steady_clock::now();
      const SlicePlane p = m->slice_plane();
      const double plane_wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      std::printf("%-24s %10.3f %10.3f %10.3f %10.4f %10.2f\n", name.c_str(), build_cpu, table_wall, table_cpu,
                  plane_wall, merl::kSamples / table_wall * 1e-6);
      (void)t;
      (void)p;
    }
  return 0;
}

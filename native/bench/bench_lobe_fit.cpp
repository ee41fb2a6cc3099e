// C++ latency of the lobe fit on a synthetic in-family material (no Python): cold fit, warm-started
// fit and one objective evaluation's parts. Usage: build/dev/native/bench_lobe_fit [repeats]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "brdfmix/fit/lobe_fit.h"

using namespace brdfmix;

int main(int argc, char** argv) {
  const int repeats = argc > 1 ? std::atoi(argv[1]) : 20;
  LobeModel truth(2, 32);
  truth.alphas = {0.03, 0.25};
  for (int b = 0; b < 32; ++b)
    for (int c = 0; c < 3; ++c) {
      truth.term(0, b)[c] = 0.2 + 0.05 * c;
      truth.term(1, b)[c] = 0.3 * (1 + (1 - lobe_bin_centre(b, 32)));
      truth.term(2, b)[c] = 0.1;
    }
  auto set = make_fit_sample_set();
  const FitSamples s = sample_for_fit(truth, set);
  auto now = [] { return std::chrono::steady_clock::now(); };
  auto ms = [](auto a, auto b) { return std::chrono::duration<double, std::milli>(b - a).count(); };
  std::vector<double> cold, warm;
  int ev_cold = 0, ev_warm = 0;
  for (int r = 0; r < repeats; ++r) {
    auto t0 = now();
    FitOptions o;
    const FitResult a = fit_lobes(s, o);
    auto t1 = now();
    o.initial_alphas = {0.032, 0.24};
    o.alpha_tolerance = 1e-3;
    o.objective_tolerance = 1e-6;
    const FitResult b = fit_lobes(s, o);
    auto t2 = now();
    cold.push_back(ms(t0, t1));
    warm.push_back(ms(t1, t2));
    ev_cold = a.evaluations;
    ev_warm = b.evaluations;
  }
  std::sort(cold.begin(), cold.end());
  std::sort(warm.begin(), warm.end());
  std::printf("%zu samples; cold fit median %.1f ms (%d evaluations), warm fit median %.1f ms (%d evaluations)\n",
              s.set->size(), cold[cold.size() / 2], ev_cold, warm[warm.size() / 2], ev_warm);
  return 0;
}

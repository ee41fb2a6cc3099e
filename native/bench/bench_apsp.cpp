// All-pairs shortest paths on symmetric kNN graphs: Floyd-Warshall vs Dijkstra from every node, each
// on one thread (as the reduction sweep runs them), thread CPU time per APSP so a loaded machine
// still compares the two fairly. Where they cross decides kFloydWarshallMaxNodes (knn_graph.h).
// Usage: bench_apsp   (random Gaussian points in 10-D, N = 100..1000, k = 8 and 30)
#include <algorithm>
#include <cstdio>
#include <ctime>
#include <random>

#include "brdfmix/reduce/knn_graph.h"

using namespace brdfmix;

namespace {

double thread_cpu_seconds() {
  timespec t;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

double per_apsp(const KnnGraph& g, ApspMethod method, int reps, Eigen::MatrixXd* G) {
  const double t0 = thread_cpu_seconds();
  for (int r = 0; r < reps; ++r) try_all_pairs_shortest_paths(g, G, method);
  return (thread_cpu_seconds() - t0) / reps;
}

}  // namespace

int main() {
  std::printf("| N | k | edges | Floyd-Warshall ms CPU | Dijkstra ms CPU | FW / Dijkstra | max rel. difference |\n");
  std::printf("|---|---|---|---|---|---|---|\n");
  for (int n : {100, 400, 700, 1000})
    for (int k : {8, 30}) {
      std::mt19937_64 rng(static_cast<std::uint64_t>(n * 31 + k));
      std::normal_distribution<double> normal;
      RowMatrixXd X(n, 10);
      for (Eigen::Index i = 0; i < X.size(); ++i) X(i) = normal(rng);
      const KnnGraph g = knn_graph(X, k);
      const int reps = std::max(1, 200000000 / (n * n * n));
      Eigen::MatrixXd F, D;
      const double fw = per_apsp(g, ApspMethod::kFloydWarshall, reps, &F);
      const double dj = per_apsp(g, ApspMethod::kDijkstra, reps, &D);
      std::printf("| %d | %d | %zu | %.2f | %.2f | %.2f | %.1e |\n", n, k, g.indices.size(), fw * 1e3, dj * 1e3,
                  fw / dj, (F - D).cwiseAbs().maxCoeff() / F.maxCoeff());
    }
  return 0;
}

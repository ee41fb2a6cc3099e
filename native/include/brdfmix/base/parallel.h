#pragma once
// The one place brdfmix starts threads: a blocking parallel loop over [0, n) in contiguous chunks.
// Standard C++ only (std::thread), so it runs unchanged on Linux, macOS and Windows.
#include <algorithm>
#include <cstddef>
#include <exception>
#include <functional>
#include <thread>
#include <vector>

namespace brdfmix {

/// Number of worker threads used by parallel_for (hardware concurrency, at least 1).
inline unsigned worker_count() {
  const unsigned n = std::thread::hardware_concurrency();
  return n == 0 ? 1u : n;
}

/// Calls body(begin, end) on disjoint chunks covering [0, n), in parallel; rethrows the first
/// exception a chunk threw. Chunks are contiguous so results are deterministic whatever the
/// thread count, as long as body writes only to its own range.
inline void parallel_for(std::size_t n, const std::function<void(std::size_t, std::size_t)>& body,
                         std::size_t min_chunk = 1024) {
  const std::size_t threads =
      std::min<std::size_t>(worker_count(), (n + min_chunk - 1) / std::max<std::size_t>(min_chunk, 1));
  if (threads <= 1) {
    if (n > 0) body(0, n);
    return;
  }
  std::vector<std::thread> pool;
  std::vector<std::exception_ptr> errors(threads);
  const std::size_t chunk = (n + threads - 1) / threads;
  for (std::size_t t = 0; t < threads; ++t) {
    const std::size_t begin = t * chunk, end = std::min(n, begin + chunk);
    if (begin >= end) break;
    pool.emplace_back([&, t, begin, end] {
      try {
        body(begin, end);
      } catch (...) {
        errors[t] = std::current_exception();
      }
    });
  }
  for (auto& th : pool) th.join();
  for (auto& e : errors)
    if (e) std::rethrow_exception(e);
}

}  // namespace brdfmix

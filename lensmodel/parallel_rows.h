// ParallelRows: runs fn(row_begin, row_end) over [0, rows) split into
// contiguous bands on a few std::threads (no OpenMP). Used by the per-pixel
// maps of the shading model and the ST maps.
#pragma once

#include <algorithm>
#include <cstdint>
#include <thread>
#include <vector>

namespace pt {

// threads <= 0: std::thread::hardware_concurrency() (at least 1). fn must be
// safe to call concurrently on disjoint row ranges. Bands are finer than the
// thread count (4 per thread, taken in order) so uneven rows balance.
template <typename Fn>
void ParallelRows(int rows, int threads, Fn&& fn) {
  if (rows <= 0) return;
  if (threads <= 0) threads = std::max(1u, std::thread::hardware_concurrency());
  threads = std::min(threads, rows);
  if (threads == 1) {
    fn(0, rows);
    return;
  }
  const int bands = std::min(rows, 4 * threads);
  std::vector<std::thread> pool;
  pool.reserve(threads);
  for (int t = 0; t < threads; ++t) {
    pool.emplace_back([&, t] {
      for (int b = t; b < bands; b += threads) {
        const int begin = int(int64_t(rows) * b / bands);
        const int end = int(int64_t(rows) * (b + 1) / bands);
        fn(begin, end);
      }
    });
  }
  for (auto& th : pool) th.join();
}

}  // namespace pt

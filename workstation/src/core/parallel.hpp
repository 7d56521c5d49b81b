// A minimal parallel-for over an index range with dynamic chunks, on std::thread: the one
// parallel loop of the workstation's stages (colouring, fusion, registration).
#pragma once

#include <algorithm>
#include <atomic>
#include <cstddef>
#include <thread>
#include <vector>

namespace lasercam::ws::detail {

inline int thread_count(int requested) {
  if (requested > 0) return requested;
  const unsigned hw = std::thread::hardware_concurrency();
  return hw == 0 ? 1 : static_cast<int>(hw);
}

// Calls fn(begin, end, thread_index) for consecutive chunks of [0, n) until all are done.
template <typename Fn>
void parallel_chunks(std::size_t n, std::size_t chunk, int threads, Fn&& fn) {
  const int t = std::max(1, std::min<int>(thread_count(threads),
                                          static_cast<int>((n + chunk - 1) / std::max<std::size_t>(chunk, 1))));
  if (t <= 1) {
    for (std::size_t b = 0; b < n; b += chunk) fn(b, std::min(n, b + chunk), 0);
    return;
  }
  std::atomic<std::size_t> next{0};
  auto work = [&](int ti) {
    for (;;) {
      const std::size_t b = next.fetch_add(chunk, std::memory_order_relaxed);
      if (b >= n) break;
      fn(b, std::min(n, b + chunk), ti);
    }
  };
  std::vector<std::thread> pool;
  pool.reserve(static_cast<std::size_t>(t - 1));
  for (int i = 1; i < t; ++i) pool.emplace_back(work, i);
  work(0);
  for (auto& th : pool) th.join();
}

}  // namespace lasercam::ws::detail

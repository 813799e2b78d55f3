#pragma once
// The host's one way to use both cores on a loop (UTS construction and re-evaluation).
#include <algorithm>
#include <cstddef>
#include <thread>
#include <vector>

namespace ptp::host {

// Runs body(begin, end) over [0, n) on `threads` workers (0: one per core) in contiguous slices;
// loops shorter than 256 items per worker use fewer workers.
template <class F>
void parallel_for(std::size_t n, unsigned threads, F body) {
  if (threads == 0) threads = std::max(1u, std::thread::hardware_concurrency());
  threads = unsigned(std::min<std::size_t>(threads, std::max<std::size_t>(1, n / 256)));
  if (threads <= 1) {
    body(std::size_t(0), n);
    return;
  }
  std::vector<std::thread> pool;
  for (unsigned w = 0; w < threads; ++w)
    pool.emplace_back([&, w] { body(n * w / threads, n * (w + 1) / threads); });
  for (auto& t : pool) t.join();
}

}  // namespace ptp::host

#pragma once
// The host's one way to use both cores on a loop (UTS construction and re-evaluation).
#include <algorithm>
#include <cstddef>
#include <memory>
#include <new>
#include <thread>
#include <type_traits>
#include <utility>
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

// The number of slices parallel_slices uses for n items: `threads` (0: one per core), fewer when
// a slice would have less than min_items.
inline unsigned slice_count(std::size_t n, unsigned threads, std::size_t min_items = 4096) {
  if (threads == 0) threads = std::max(1u, std::thread::hardware_concurrency());
  return unsigned(std::max<std::size_t>(1, std::min<std::size_t>(threads, n / min_items)));
}

// Runs body(s, begin, end) for the slices s = 0 .. slices-1 of [0, n), each on its own thread
// (slice 0 on the caller's). Slice s is always [n s / slices, n (s+1) / slices), so a loop run in
// several phases over the same n and slices sees the same slices in each (per-slice counts,
// prefix sums). body must not throw.
template <class F>
void parallel_slices(std::size_t n, unsigned slices, F body) {
  if (slices <= 1) {
    body(0u, std::size_t(0), n);
    return;
  }
  std::vector<std::thread> pool;
  for (unsigned s = 1; s < slices; ++s) pool.emplace_back([&, s] { body(s, n * s / slices, n * (s + 1) / slices); });
  body(0u, std::size_t(0), n / slices);
  for (auto& t : pool) t.join();
}

// An allocator whose value-initialisation (vector(n), resize(n)) leaves elements of trivial types
// unwritten: for buffers the loops that fill them touch first, on both cores, instead of one core
// writing zeros into fresh pages (every buffer of 1 MiB or more is mapped afresh, tb/main.cpp:
// first touches, not the writes, are most of the cost). Every element must be written before read.
template <class T>
struct UninitAlloc : std::allocator<T> {
  template <class U>
  struct rebind {
    using other = UninitAlloc<U>;
  };
  UninitAlloc() = default;
  template <class U>
  UninitAlloc(const UninitAlloc<U>&) noexcept {}
  template <class U>
  void construct(U* p) noexcept(std::is_nothrow_default_constructible<U>::value) {
    ::new (static_cast<void*>(p)) U;
  }
  template <class U, class... A>
  void construct(U* p, A&&... a) {
    ::new (static_cast<void*>(p)) U(std::forward<A>(a)...);
  }
};
template <class T>
using UninitVector = std::vector<T, UninitAlloc<T>>;

}  // namespace ptp::host

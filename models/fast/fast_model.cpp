#include "models/fast/fast_model.hpp"
#include "models/fast/lean_loop.hpp"
#include "models/util/cpu_time.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <ctime>
#include <thread>
#include <vector>

namespace ptp::fast {

namespace {
// Nearest-wins write: an atomic minimum on the 64-bit key.
struct AtomicMinSink {
  uint64_t* key;
  void operator()(uint32_t addr, uint64_t k) const {
    uint64_t cur = __atomic_load_n(&key[addr], __ATOMIC_RELAXED);
    while (k < cur &&
           !__atomic_compare_exchange_n(&key[addr], &cur, k, true, __ATOMIC_RELAXED, __ATOMIC_RELAXED)) {
    }
  }
  void prefetch(uint32_t addr) const { __builtin_prefetch(key + addr, 1); }  // (lean_loop.hpp)
};
struct PlainMinSink {
  uint64_t* key;
  void operator()(uint32_t addr, uint64_t k) const {
    if (k < key[addr]) key[addr] = k;
  }
  void prefetch(uint32_t addr) const { __builtin_prefetch(key + addr, 1); }
};

// Runs work(item, scratch, counters, sink) over items [0, n): inline with a plain sink on one
// thread, or handed out item by item to a pool sharing the frame buffer through an atomic-min
// sink. Counters are per thread and added at the end.
template <class Work>
Result run_items(std::size_t n, int threads, FrameBuffer& fb, Work&& work) {
  const auto t0 = std::chrono::steady_clock::now();
  Result res;
  if (threads <= 0) threads = int(std::max(1u, std::thread::hardware_concurrency()));
  if (n < 2) threads = 1;
  res.threads = threads;
  if (threads == 1) {
    LeanScratch scratch;
    PlainMinSink sink{fb.key.data()};
    const double c0 = thread_cpu_seconds();
    for (std::size_t i = 0; i < n; ++i) work(i, scratch, res.counters, sink);
    res.cpu_seconds = thread_cpu_seconds() - c0;
  } else {
    std::atomic<std::size_t> next{0};
    std::vector<dp::Counters> per(threads);
    std::vector<double> cpu(threads, 0.0);
    std::vector<std::thread> pool;
    for (int t = 0; t < threads; ++t)
      pool.emplace_back([&, t] {
        LeanScratch scratch;
        AtomicMinSink sink{fb.key.data()};
        dp::Counters local;  // thread-local: neighbouring Counters would share cache lines
        const double c0 = thread_cpu_seconds();
        for (std::size_t i; (i = next.fetch_add(1)) < n;) work(i, scratch, local, sink);
        per[t] = local;
        cpu[t] = thread_cpu_seconds() - c0;
      });
    for (auto& th : pool) th.join();
    for (const auto& c : per) res.counters.add(c);
    for (double c : cpu) res.cpu_seconds += c;
  }
  res.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return res;
}
}  // namespace

Result run(const dp::FrameRegs& regs, const StripView& stream, FrameBuffer& fb, int threads) {
  // Work items: blocks of strips of about the same vertex count.
  const std::size_t total = stream.strips ? stream.begin[stream.strips] : 0;
  const int t = threads <= 0 ? int(std::max(1u, std::thread::hardware_concurrency())) : threads;
  const std::size_t target = std::max<std::size_t>(4096, total / (std::size_t(t) * 64));
  std::vector<std::size_t> blocks{0};
  std::size_t acc = 0;
  for (std::size_t s = 0; s < stream.strips; ++s) {
    acc += stream.begin[s + 1] - stream.begin[s];
    if (acc >= target) { blocks.push_back(s + 1); acc = 0; }
  }
  if (blocks.back() != stream.strips) blocks.push_back(stream.strips);
  return run_items(blocks.size() - 1, threads, fb, [&](std::size_t b, LeanScratch& scratch, dp::Counters& n, auto& sink) {
    for (std::size_t s = blocks[b]; s < blocks[b + 1]; ++s)
      dp::process_strip(regs, stream.xyz + 3 * std::size_t(stream.begin[s]), stream.begin[s + 1] - stream.begin[s],
                        scratch.split, n, sink);
  });
}

Result run(const dp::FrameRegs& regs, const dp::StreamView& stream, FrameBuffer& fb, int threads) {
  // Work items: the stream's chunks, each decodable on its own.
  return run_items(stream.n_chunks, threads, fb, [&](std::size_t c, LeanScratch& scratch, dp::Counters& n, auto& sink) {
    dp::BitReader br{stream.words, stream.chunks[c].bit};
    process_encoded_lean(regs, stream.fmt, br, stream.chunks[c].strips, scratch, n, sink);
  });
}

}  // namespace ptp::fast

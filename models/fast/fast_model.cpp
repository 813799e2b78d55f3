#include "models/fast/fast_model.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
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
};
struct PlainMinSink {
  uint64_t* key;
  void operator()(uint32_t addr, uint64_t k) const {
    if (k < key[addr]) key[addr] = k;
  }
};
}  // namespace

Result run(const dp::FrameRegs& regs, const StripView& stream, FrameBuffer& fb, int threads) {
  const auto t0 = std::chrono::steady_clock::now();
  Result res;
  if (threads <= 0) threads = int(std::max(1u, std::thread::hardware_concurrency()));
  if (stream.strips < 64) threads = 1;
  res.threads = threads;
  if (threads == 1) {
    dp::SplitScratch scratch;
    PlainMinSink sink{fb.key.data()};
    for (std::size_t s = 0; s < stream.strips; ++s)
      dp::process_strip(regs, stream.xyz + 3 * std::size_t(stream.begin[s]), stream.begin[s + 1] - stream.begin[s],
                        scratch, res.counters, sink);
  } else {
    // Work is handed out in blocks of strips of about the same vertex count.
    const std::size_t total = stream.begin[stream.strips];
    const std::size_t target = std::max<std::size_t>(4096, total / (std::size_t(threads) * 64));
    std::vector<std::size_t> blocks{0};
    std::size_t acc = 0;
    for (std::size_t s = 0; s < stream.strips; ++s) {
      acc += stream.begin[s + 1] - stream.begin[s];
      if (acc >= target) { blocks.push_back(s + 1); acc = 0; }
    }
    if (blocks.back() != stream.strips) blocks.push_back(stream.strips);
    std::atomic<std::size_t> next{0};
    std::vector<dp::Counters> per(threads);
    std::vector<std::thread> pool;
    for (int t = 0; t < threads; ++t)
      pool.emplace_back([&, t] {
        dp::SplitScratch scratch;
        AtomicMinSink sink{fb.key.data()};
        dp::Counters local;  // thread-local: neighbouring Counters would share cache lines
        for (std::size_t b; (b = next.fetch_add(1)) + 1 < blocks.size();)
          for (std::size_t s = blocks[b]; s < blocks[b + 1]; ++s)
            dp::process_strip(regs, stream.xyz + 3 * std::size_t(stream.begin[s]),
                              stream.begin[s + 1] - stream.begin[s], scratch, local, sink);
        per[t] = local;
      });
    for (auto& th : pool) th.join();
    for (const auto& c : per) res.counters.add(c);
  }
  res.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return res;
}

Result run(const dp::FrameRegs& regs, const dp::StreamView& stream, FrameBuffer& fb, int threads) {
  const auto t0 = std::chrono::steady_clock::now();
  Result res;
  if (threads <= 0) threads = int(std::max(1u, std::thread::hardware_concurrency()));
  if (stream.n_chunks < 2) threads = 1;
  res.threads = threads;
  auto chunk = [&](uint64_t c, dp::SplitScratch& scratch, dp::Counters& n, auto& sink) {
    dp::BitReader br{stream.words, stream.chunks[c].bit};
    dp::process_encoded(regs, stream.fmt, br, stream.chunks[c].strips, scratch, n, sink);
  };
  if (threads == 1) {
    dp::SplitScratch scratch;
    PlainMinSink sink{fb.key.data()};
    for (uint64_t c = 0; c < stream.n_chunks; ++c) chunk(c, scratch, res.counters, sink);
  } else {
    std::atomic<uint64_t> next{0};
    std::vector<dp::Counters> per(threads);
    std::vector<std::thread> pool;
    for (int t = 0; t < threads; ++t)
      pool.emplace_back([&, t] {
        dp::SplitScratch scratch;
        AtomicMinSink sink{fb.key.data()};
        dp::Counters local;  // thread-local: neighbouring Counters would share cache lines
        for (uint64_t c; (c = next.fetch_add(1)) < stream.n_chunks;) chunk(c, scratch, local, sink);
        per[t] = local;
      });
    for (auto& th : pool) th.join();
    for (const auto& c : per) res.counters.add(c);
  }
  res.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return res;
}

}  // namespace ptp::fast

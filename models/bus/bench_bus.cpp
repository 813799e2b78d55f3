// Benchmark (not a test): simulation speed of the bus model, LT (three quanta) against AT, with an
// infinitely fast consumer and with the default 400 MB/s one. Best of three runs.
//   build/ptp_bench_bus [MB] [bus]
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "models/bus/frame_timing.hpp"
#include "models/util/error.hpp"

using namespace ptp::bus;

int main(int argc, char** argv) {
  try {
    const double mb = argc > 1 ? std::atof(argv[1]) : 64;
    const std::string name = argc > 2 ? argv[2] : "agp8x";
    if (!(mb > 0) || mb > 1e5) throw ptp::Error("MB must be in (0, 100000]");
    const BusSpec bus = load_bus(name);
    std::printf("bus %s (%.0f MB/s, %u-byte bursts), 16 bits/triangle; AT streams 1/8 of the bytes\n\n",
                bus.name.c_str(), bus.effective_bytes_per_s() / 1e6, bus.payload_bytes);
    std::printf("| timing | quantum | consumer | MB | bursts | simulated ms | wall s | triangles/wall s | bursts/wall s |\n");
    std::printf("|---|---|---|---|---|---|---|---|---|\n");
    struct Run {
      Timing t;
      double q;
      double tpc;
    };
    const Run runs[] = {{Timing::lt, 100, 0}, {Timing::lt, 1000, 0}, {Timing::lt, 10000, 0},
                        {Timing::at, 1000, 0}, {Timing::lt, 1000, 1}, {Timing::at, 1000, 1}};
    for (const Run& run : runs) {
      TimingOptions o;
      o.timing = run.t;
      o.quantum_ns = run.q;
      o.triangles_per_clock = run.tpc;
      const uint64_t b = uint64_t(mb * 1e6 / (run.t == Timing::at ? 8 : 1));
      FrameTiming best;
      best.sim_wall_seconds = 1e300;
      for (int i = 0; i < 3; ++i) {
        const FrameTiming r = simulate_frame(bus, b, 0, o);
        if (r.sim_wall_seconds < best.sim_wall_seconds) best = r;
      }
      std::printf("| %s | %s | %s | %.1f | %llu | %.3f | %.3f | %.3g | %.3g |\n", to_string(run.t),
                  run.t == Timing::lt ? (std::to_string(int(run.q)) + " ns").c_str() : "-",
                  run.tpc > 0 ? "400 MB/s" : "infinite", double(b) / 1e6, (unsigned long long)best.write_bursts,
                  best.frame_seconds * 1e3, best.sim_wall_seconds, double(b) / 2 / best.sim_wall_seconds,
                  double(best.write_bursts) / best.sim_wall_seconds);
    }
  } catch (const ptp::Error& e) {
    std::fprintf(stderr, "ptp_bench_bus: error: %s\n", e.what());
    return 2;
  }
  return 0;
}

// Benchmark (not a test): simulation speed of the bus model, LT against AT.
//   build-bus/ptp_bench_bus [MB] [bus]
#include <cstdio>
#include <cstdlib>
#include <string>

#include "models/bus/frame_timing.hpp"
#include "models/util/error.hpp"

int main(int argc, char** argv) {
  try {
    const double mb = argc > 1 ? std::atof(argv[1]) : 64;
    const std::string name = argc > 2 ? argv[2] : "agp8x";
    const ptp::bus::BusSpec bus = ptp::bus::load_bus(name);
    const uint64_t bytes = uint64_t(mb * 1e6);
    std::printf("bus %s, stream %.0f MB, 16 bits/triangle, infinitely fast consumer, payload %u B\n",
                bus.name.c_str(), mb, bus.payload_bytes);
    std::printf("| timing | bursts | simulated ms | wall s | MB/wall s | triangles/wall s | bursts/wall s |\n");
    std::printf("|---|---|---|---|---|---|---|\n");
    for (ptp::bus::Timing t : {ptp::bus::Timing::lt, ptp::bus::Timing::at}) {
      ptp::bus::TimingOptions o;
      o.timing = t;
      o.triangles_per_clock = 0;
      const uint64_t b = t == ptp::bus::Timing::at ? bytes / 8 : bytes;  // AT is slower: a smaller stream
      const ptp::bus::FrameTiming r = ptp::bus::simulate_frame(bus, b, 0, o);
      std::printf("| %s | %llu | %.3f | %.3f | %.1f | %.3g | %.3g |\n", ptp::bus::to_string(t),
                  (unsigned long long)r.write_bursts, r.frame_seconds * 1e3, r.sim_wall_seconds,
                  double(b) / 1e6 / r.sim_wall_seconds, double(b) / 2 / r.sim_wall_seconds,
                  double(r.write_bursts) / r.sim_wall_seconds);
    }
  } catch (const ptp::Error& e) {
    std::fprintf(stderr, "ptp_bench_bus: error: %s\n", e.what());
    return 2;
  }
  return 0;
}

// libFuzzer target: the bus JSON loader (models/bus load_bus, the `--bus FILE.json` path). Any
// input must give a bus or a ptp::Error; a bus that passed validation must have finite, positive
// rates and a finite credit window (the TLM model divides by them), and must survive to_json and
// a second load of its own JSON. A crash, a hang, a sanitizer report or an abort() is a finding.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>
#include <unistd.h>

#include "models/bus/bus_spec.hpp"
#include "models/util/error.hpp"

namespace {
void check(bool ok, const char* what) {
  if (!ok) {
    std::fprintf(stderr, "fuzz_bus: a validated bus breaks an invariant: %s\n", what);
    std::abort();
  }
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = "/tmp/ptp_fuzz_bus_" + std::to_string(::getpid()) + ".json";
  {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(data), std::streamsize(size));
  }
  try {
    const ptp::bus::BusSpec b = ptp::bus::load_bus(path);
    check(!b.name.empty(), "empty name");
    const double raw = b.raw_bytes_per_s(), line = b.line_bytes_per_s(), eff = b.effective_bytes_per_s();
    check(std::isfinite(raw) && raw > 0, "raw bandwidth");
    check(std::isfinite(line) && line > 0 && line <= raw, "line bandwidth");
    check(std::isfinite(eff) && eff > 0 && eff <= line, "effective bandwidth");
    const double w = b.wire_seconds(b.payload_bytes);
    check(std::isfinite(w) && w > 0, "wire seconds of a burst");
    check(b.window() >= 1, "credit window");
    check(std::isfinite(b.latency_ns) && b.latency_ns >= 0, "latency");
    check(std::isfinite(b.turnaround_ns) && b.turnaround_ns >= 0, "turnaround");
    // Its own JSON (minus the derived fields) loads back to the same bus.
    nlohmann::json j = ptp::bus::to_json(b);
    for (const char* k : {"window_bursts", "raw_mb_s", "effective_mb_s"}) j.erase(k);
    const ptp::bus::BusSpec again = ptp::bus::bus_from_json(j, "round trip");
    check(again.effective_bytes_per_s() == eff, "round trip");
  } catch (const ptp::Error&) {
  }
  std::remove(path.c_str());
  return 0;
}

#pragma once
// Bus parameters: the paper's Table 1 buses as built-ins, user buses from JSON (docs/bus.md).
// No SystemC here, so anything may include it.
#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace ptp::bus {

struct BusSpec {
  std::string name;
  std::string description;
  double width_bits = 0;         // bits moved per transfer per lane (1 for a serial lane)
  double transfer_rate_mts = 0;  // transfers per second per lane, in 10^6 (MT/s)
  int lanes = 1;                 // lanes (serial links) or channels (parallel buses)
  double efficiency = 1.0;       // line code / protocol efficiency in (0, 1] (8b/10b = 0.8)
  uint32_t payload_bytes = 64;   // burst payload: the largest data block one transaction carries
  uint32_t overhead_bytes = 0;   // wire bytes added to every burst (header, framing, CRC)
  double latency_ns = 0;         // one-way latency, host to processor (pipelined: paid once per stream)
  double turnaround_ns = 0;      // dead time when the data wires change direction (write -> read)
  uint32_t credits = 0;          // bursts the link may have outstanding toward the processor
                                 // (flow-control credits / receive buffer); 0 = enough to cover latency
  double paper_mb_s = 0;         // Table 1's figure (MB/s, 10^6 B); 0 for user buses

  double raw_bytes_per_s() const { return width_bits / 8.0 * transfer_rate_mts * 1e6 * lanes; }
  // The rate at which wire bytes (payload + overhead) move.
  double line_bytes_per_s() const { return raw_bytes_per_s() * efficiency; }
  // Payload bandwidth of a long stream of full bursts: what Table 1 calls the bus bandwidth.
  double effective_bytes_per_s() const {
    return line_bytes_per_s() * double(payload_bytes) / double(payload_bytes + overhead_bytes);
  }
  // Seconds the data wires need for one burst of `payload` bytes (payload + overhead).
  double wire_seconds(uint64_t payload) const {
    return double(payload + overhead_bytes) / line_bytes_per_s();
  }
  // Credits actually used for bursts of `burst` payload bytes (credits, or the automatic value).
  uint32_t window(uint32_t burst) const;
  uint32_t window() const { return window(payload_bytes); }
};

// The six buses of Table 1, in the table's order.
const std::vector<BusSpec>& builtin_buses();
// Checks every field; throws ptp::Error naming the bus and the field.
void validate(const BusSpec& b);
// A bus from a JSON object (format in docs/bus.md); `where` names the source in error messages.
BusSpec bus_from_json(const nlohmann::json& j, const std::string& where);
nlohmann::json to_json(const BusSpec& b);
// `--bus NAME|FILE.json`: a built-in name, or a path (ending in .json or containing '/').
BusSpec load_bus(const std::string& name_or_file);

}  // namespace ptp::bus

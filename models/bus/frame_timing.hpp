#pragma once
// One frame over a bus model: the host streams `stream_bytes` in bursts to the processor, the
// processor consumes them, then the host reads back `fb_bytes` of frame buffer. SystemC/TLM-2.0
// underneath (models/bus/bus_tlm.cpp), but this header has no SystemC in it.
//
// Calling it several times per process is fine: one small SystemC top is elaborated on the first
// call and every call runs as a further segment of the same simulated timeline (times are deltas).
#include <cstdint>
#include <string>

#include <nlohmann/json.hpp>

#include "models/bus/bus_spec.hpp"
#include "models/bus/sink.hpp"

namespace ptp::bus {

enum class Timing { lt, at };
Timing parse_timing(const std::string& s);  // "lt" | "at", else ptp::Error
const char* to_string(Timing t);

struct TimingOptions {
  Timing timing = Timing::lt;
  double quantum_ns = 1000;     // LT: global quantum of the temporal decoupling
  uint32_t fifo_bursts = 16;    // the processor's input FIFO, in bursts
  uint32_t read_tags = 256;     // the host's outstanding read-back requests (DMA tags)
  uint32_t burst_bytes = 0;     // host write/read burst size; 0 = the bus's payload_bytes (larger is split)
  double frame_budget_ms = 33;  // T_frame: meets_frame_budget, and the deadline of bytes_by_budget
  // The consumer, if `sink` is null: units x triangles_per_clock x clock_mhz x bits_per_triangle/8
  // bytes per second; triangles_per_clock = 0 means an infinitely fast consumer.
  double triangles_per_clock = 1;
  double clock_mhz = 200;
  double bits_per_triangle = 16;
  int units = 1;
  StreamSink* sink = nullptr;              // not owned; overrides the rate consumer
  const std::uint8_t* stream_data = nullptr;  // stream contents (stream_bytes of them); null = zeros
  std::uint8_t* fb_data = nullptr;            // where the read-back goes (fb_bytes); null = discarded
};

struct FrameTiming {
  std::string bus;
  Timing timing = Timing::lt;
  uint64_t stream_bytes = 0, fb_bytes = 0;
  uint64_t write_bursts = 0, read_bursts = 0;
  // Byte accounting. Down = host to processor, up = processor to host, on the data wires.
  uint64_t down_sent_bytes = 0, down_received_bytes = 0;  // payload + overhead
  uint64_t up_sent_bytes = 0, up_received_bytes = 0;
  uint64_t overhead_bytes = 0;         // all protocol overhead, both directions
  uint64_t payload_consumed = 0;       // stream bytes the consumer took
  uint64_t fb_payload_received = 0;    // read-back bytes the host got
  uint64_t write_responses = 0;        // write completions the host saw (one per burst)
  uint64_t bus_bytes = 0;              // down_sent + up_sent
  uint64_t fifo_full_count = 0;        // bursts the processor could not accept at once (FIFO full:
                                       // END_REQ withheld in AT)
  uint64_t bytes_by_budget = 0;        // stream payload landed at the processor within frame_budget_ms
  double bus_seconds = 0;       // stream phase (first burst to last landed) + read-back phase, as simulated
  double bus_ideal_seconds = 0; // the same traffic on the bus alone (no back-pressure)
  double stall_seconds = 0;     // time bursts waited for credits (back-pressure)
  double wire_seconds = 0;      // time the data wires carried bytes
  double pipeline_seconds = 0;  // the consumer's busy time
  uint64_t pipeline_cycles = 0;
  double frame_seconds = 0, fps = 0;
  bool meets_frame_budget = false;
  std::string bound_by;         // "bus" or "pipeline"
  double bus_utilisation = 0;   // wire_seconds / frame_seconds
  double sim_wall_seconds = 0;  // wall time of the simulation itself
};

// Elaborates the bus top now (simulate_frame does it on first use). A process that builds other
// SystemC modules must call this during its elaboration, before its first sc_start().
void elaborate();

FrameTiming simulate_frame(const BusSpec& bus, uint64_t stream_bytes, uint64_t fb_bytes,
                           const TimingOptions& opt = {});
nlohmann::json to_json(const FrameTiming& t);

}  // namespace ptp::bus

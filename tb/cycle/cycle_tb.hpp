#pragma once
// ptp_cycle_tb: the cycle model's testbench executable (one SystemC elaboration per process, so
// every subcommand elaborates at most one design).
#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "hw/datapath/datapath.hpp"
#include "hw/datapath/decoder.hpp"

namespace ptp::cycle_tb {

// Per-module testbenches (module_tb.cpp): each drives one block with random inputs and randomly
// injected valid/ready stalls and checks every output against the hw/datapath functions.
// Returns the report; report["pass"] says whether every check held.
nlohmann::json module_tb(const std::string& module, uint64_t seed, uint64_t items, int lanes);

// The bare 5-stage SC_CTHREAD pipeline (toy.cpp): the simulator's raw cycle rate.
nlohmann::json toy_pipeline(uint64_t cycles);

// The register map (ip_tb.cpp): a host drives ptp::ip::Processor through its socket. `frame` is
// one frame to render through the map, with the frame buffer the fast model gives.
struct IpFrame {
  dp::FrameRegs regs;
  dp::StreamFormat fmt;
  std::vector<uint8_t> packets;    // one pass (ip::stream_packets)
  std::size_t samples = 0;
  std::vector<uint64_t> expected;  // fast::run's frame buffer
};
nlohmann::json ip_tb(const IpFrame& frame);

}  // namespace ptp::cycle_tb

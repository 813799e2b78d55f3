#pragma once
// The cycle-accurate model: the synthesizable SystemC modules of hw/modules (Fig. 3, K special
// processors sharing the stream and one banked on-chip frame buffer) driven clock by clock by a
// stream source and a read-back sink. Bit-identical to fast::run: same frame buffer (fb_sha256) and
// the same dp::Counters. docs/hw.md describes the modules, handshakes, latencies and the RAM.
//
// SystemC elaborates once per process: the first run() builds the hardware for its units, lanes
// and clock; later runs in the same process must ask for the same three (anything else throws
// ptp::Error) and each starts with a reset. Tracing (VCD) can change from run to run.
#include <cstdint>
#include <string>
#include <vector>

#include "hw/datapath/decoder.hpp"
#include "hw/datapath/processor.hpp"
#include "models/bus/bus_spec.hpp"
#include "models/bus/frame_timing.hpp"
#include "models/fast/fast_model.hpp"
#include "models/fb/framebuffer.hpp"

namespace ptp::cycle {

struct Options {
  int units = 1;            // K special processors sharing the stream (1..16)
  int lanes = 4;            // splitter lanes: children issued per clock (1, 2, 4, 8, 16)
  double clock_mhz = 200.0; // converts cycles to seconds
  uint32_t fb_tile_samples = 0;  // samples per frame-buffer pass, rounded down to an even number of
                                 // whole rows; 0: as many rows as the RAM (2^20 samples) holds
  bool clear_first = false;      // sweep the RAM before the first pass
  bool fb_read_all = false;      // read back untouched tiles too (the saving of the dirty tiles, measured)
  bool rtl = false;              // --model rtl: the blocks with RTL in hw/rtl/ as Verilated RTL (lanes 1;
                                 // models/rtl/rtl_blocks.hpp), the others as SystemC
  bool keep_clock = false;       // co-simulation: clock the idle processor anyway (while the bus reads
                                 // back after frame_done, and while it is empty waiting for the bus)
  // VCD (off when vcd is empty)
  std::string vcd;
  uint64_t vcd_from = 0;                 // first traced cycle
  uint64_t vcd_to = UINT64_MAX;          // one past the last traced cycle
  std::vector<std::string> vcd_modules;  // trace only scopes containing one of these; empty: all
  // Co-simulation with a bus model (off when bus is null): the bus's host streams the packets of
  // every pass into its AT target's bounded FIFO, which feeds the input port; the read-back goes
  // over the bus too. One SystemC simulation; the result's `bus` holds the bus model's timing.
  const bus::BusSpec* bus = nullptr;
  bus::TimingOptions bus_timing;  // (sink, stream_data, fb_data are set by the model)
};

struct StageStats {
  std::string name;      // decoder, vertex, index, splitter, tn, fact, fb
  uint64_t in = 0, out = 0, stall = 0, idle = 0;
  uint64_t starve = 0;   // decoder: clocks its output was free but the stream's bits had not arrived
  uint64_t cycles = 0;   // cycles observed (summed over units)
  double utilisation = 0.0;  // (cycles - idle) / cycles
  void set_utilisation() { utilisation = cycles ? double(cycles - (idle < cycles ? idle : cycles)) / double(cycles) : 0.0; }
  StageStats& operator+=(const StageStats& o) {  // another run's activity (name and utilisation kept)
    in += o.in;
    out += o.out;
    stall += o.stall;
    idle += o.idle;
    starve += o.starve;
    cycles += o.cycles;
    set_utilisation();
    return *this;
  }
};

struct Result {
  dp::Counters counters;
  uint64_t cycles = 0;           // reset release to frame_done
  uint64_t cycles_clear = 0, cycles_stream = 0, cycles_readback = 0;
  uint32_t passes = 1;
  uint32_t tile_samples = 0;
  uint64_t fb_ram_bits = 0;      // on-chip frame-buffer RAM size
  uint64_t fb_writes = 0, fb_replaced = 0, fb_conflict_cycles = 0, fb_dropped_tile = 0, fb_combined = 0;
  uint64_t splitter_child_cycles = 0;
  uint64_t fb_tiles_skipped = 0;  // untouched runs of the RAM the read-back passed over (one clock each)
  uint64_t vertices_in = 0;      // strip vertices the decoders produced (all passes)
  // the input port
  uint64_t port_bytes = 0;       // co-simulation: packet bytes the bus carried (all passes)
  uint64_t port_empty_cycles = 0, port_stall_cycles = 0;  // nothing to offer / offered, not taken
  uint64_t dispatch_wait_pass = 0;  // clocks the dispatcher held the port for the next pass
  uint64_t clocks_skipped = 0;   // co-simulation: idle clocks not simulated (the hardware empty, the
                                 // port waiting for the bus); counted as idle where they would be
  bool cosim = false;
  bus::FrameTiming bus;          // co-simulation: the bus model's frame timing
  std::vector<StageStats> stages;           // summed over units
  std::vector<std::vector<StageStats>> per_unit;
  int units = 1, lanes = 4;
  double clock_mhz = 200.0;
  std::vector<std::string> rtl_blocks;  // the blocks that ran as Verilated RTL (empty: all SystemC)
  double sim_seconds = 0.0;      // cycles / clock
  double wall_seconds = 0.0;     // wall time of the simulation (without elaboration)
  double cpu_seconds = 0.0;      // CPU time of the simulation (this thread; the kernel is single-threaded)
  double elaboration_seconds = 0.0;
  uint64_t vcd_bytes = 0;
  double cycles_per_triangle() const {
    return counters.triangles_in ? double(cycles_stream) / double(passes) / double(counters.triangles_in) : 0.0;
  }
};

// Renders the offset-encoded stream (eq. 2) into fb (which must already be reset to the frame's
// size), clock by clock: the stream goes to the processor's input port as packets (one per chunk,
// docs/hw.md), the dispatcher gives each unit whole chunks, each unit's decoder block decodes them.
// From memory, or over opt.bus (co-simulation).
Result run(const dp::FrameRegs& regs, const dp::StreamView& stream, FrameBuffer& fb, const Options& opt);

// Whether this process has already elaborated the hardware (and with which units, lanes, clock,
// and whether as --model rtl).
bool elaborated(int* units = nullptr, int* lanes = nullptr, double* clock_mhz = nullptr, bool* rtl = nullptr);

// Bytes of one pass of the stream at the processor's input port: the chunk packets (a descriptor
// beat and the chunk's words, 16-byte beats) and the end packet (docs/hw.md).
uint64_t port_bytes(const dp::StreamView& stream);

// The on-chip frame buffer's size in bits and samples (fixed hardware).
uint64_t fb_ram_bits();
uint32_t fb_capacity_samples();

}  // namespace ptp::cycle

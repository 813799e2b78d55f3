#pragma once
// `--model rtl` (docs/hw.md "--model rtl"): the cycle model's pipeline with the Fig. 3 blocks that
// have RTL in hw/rtl/ (ICSC's SystemVerilog of these very modules) replaced by that RTL, compiled
// by Verilator (--cc) and clocked from the SystemC clock. Each class here has the ports and the
// status registers of the SystemC block it replaces (hw/modules/stage.hpp's handshake, the
// block's data ports), so hw::Unit<1, Blocks> and hw::Top<1, Blocks> wire it in their place: the
// stream dispatcher and the frame-buffer writer too (their RTL serves one unit or two: K = 1, 2).
//
// A block's clock: an SC_METHOD on the rising edge reads its input signals (their values before
// the edge, as a clocked thread does), gives them to the Verilated model, clocks it once and
// writes the model's outputs to the output signals. Every output of these blocks is a register
// (stage.hpp: nothing combinational crosses a block boundary), so this is exact, clock for clock.
// The frame registers go in through the reset, as the blocks load them in their reset section.
//
// The status registers: ICSC drops a counter no port reads, so the RTL has none. The wrapper
// counts what the block's ports show, by the definitions of stage.hpp: act.in and act.out are the
// transfers, act.stall the clocks a valid output was not taken, act.idle the clocks the block
// was empty (its skid buffer free, in_ready high) with nothing arriving and its output free;
// VertexUnit::vertices the strip vertices (not end-of-pass marks) taken while count_en is high.
// The splitter's, the fact unit's, the dispatcher's and the writer's counters are ports of the
// blocks (hw::SplitCounts, hw::FactCounts, hw::DispatchCounts, hw::FbCounts): the RTL's own registers
// (the dispatcher's and the writer's added to the wrapper's counters as they move, so the clocks the
// cycle model's idle stop skips, added to the counters directly, stay counted). The splitter's port also shows its busy register (a
// split in progress), which its idle clocks exclude and its child_cycles count (the clocks after a
// split's first with the output free while busy, as hw::Splitter counts them).
//
// Without Verilator (at configure time) the classes exist but available() is false and
// constructing one throws ptp::Error: the model refuses before elaborating anything.
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <systemc>

#include "hw/modules/channels.hpp"
#include "hw/modules/decoder.hpp"
#include "hw/modules/dispatch.hpp"
#include "hw/modules/fact_unit.hpp"
#include "hw/modules/fb_writer.hpp"
#include "hw/modules/splitter.hpp"

namespace ptp::rtl {

// Whether this build has the Verilated RTL (Verilator found when it was configured).
bool available();
// The blocks that run as RTL, in pipeline order (the cycle model's stage names).
std::vector<std::string> block_names();
// Why --model rtl cannot run (available() false), as the error says it.
std::string unavailable_reason();
// Whether a processor of `lanes` splitter lanes and `units` units can run as this RTL (Verilator
// in the build, one lane, one or two units): throws Error naming what is not, before anything is
// elaborated.
// The one check of --model rtl's settings (cycle::make_bench, ip's make_core).
void check_config(int lanes, int units);
// The most units the RTL's dispatcher and writer serve (hw/rtl/dispatch_k2.sv, fb_writer_k2.sv).
constexpr int MAX_RTL_UNITS = 2;

// The handshake ports of a stage block (hw::Stage's) and its activity registers.
struct StagePorts : sc_core::sc_module {
  sc_core::sc_in<bool> clk;
  sc_core::sc_in<bool> rst;
  sc_core::sc_in<hw::FrameCfg> cfg;
  sc_core::sc_in<bool> count_en;
  sc_core::sc_in<bool> in_valid;
  sc_core::sc_out<bool> in_ready;
  sc_core::sc_out<bool> out_valid;
  sc_core::sc_in<bool> out_ready;
  hw::StageActivity act;

  SC_HAS_PROCESS(StagePorts);
  explicit StagePorts(sc_core::sc_module_name n);

 protected:
  virtual void tick() = 0;  // one rising edge
};

// The stream decoder of a unit (hw/rtl/decoder.sv on its FIFO macro's behavioural model,
// scripts/synth/ptp_dec_fifo_ram.sv; hw::StreamDecoder). Not a stage: its ports and counters are
// its own. act.in/out/stall and `vertices` are counted at the ports (a vertex when the output
// register is loaded with one, as the module counts it); act.idle and act.starve from the RTL's
// `status` port (this clock's flags), r_phase and r_level (the cycle model's idle clock stop reads
// them) too.
struct Decoder : sc_core::sc_module {
  sc_core::sc_in<bool> clk;
  sc_core::sc_in<bool> rst;
  sc_core::sc_in<hw::FrameCfg> cfg;
  sc_core::sc_in<bool> in_valid;
  sc_core::sc_in<hw::StreamBeat> in_data;
  sc_core::sc_out<bool> in_ready;
  sc_core::sc_out<bool> out_valid;
  sc_core::sc_out<hw::SrcVertex> out_data;
  sc_core::sc_in<bool> out_ready;
  sc_core::sc_out<bool> chunk_done;
  sc_core::sc_out<hw::DecStatus> status;
  hw::StageActivity act;
  uint64_t vertices = 0;
  int r_phase = hw::StreamDecoder::DESC;
  uint32_t r_level = 0;

  SC_HAS_PROCESS(Decoder);
  explicit Decoder(sc_core::sc_module_name n);
  ~Decoder() override;
  struct Model;

 private:
  std::unique_ptr<Model> m_;
  void tick();
};

// Fig. 3 block 1 (hw/rtl/vertex_unit.sv, hw::VertexUnit).
struct VertexUnit : StagePorts {
  sc_core::sc_in<hw::SrcVertex> in_data;
  sc_core::sc_out<hw::StageVertex> out_data;
  uint64_t vertices = 0;
  explicit VertexUnit(sc_core::sc_module_name n);
  ~VertexUnit() override;
  struct Model;

 private:
  std::unique_ptr<Model> m_;
  void tick() override;
};

// The index unit (hw/rtl/index_unit.sv, hw::IndexUnit).
struct IndexUnit : StagePorts {
  sc_core::sc_in<hw::StageVertex> in_data;
  sc_core::sc_out<hw::StageVertex> out_data;
  explicit IndexUnit(sc_core::sc_module_name n);
  ~IndexUnit() override;
  struct Model;

 private:
  std::unique_ptr<Model> m_;
  void tick() override;
};

// Fig. 3 block 2, one lane (hw/rtl/splitter.sv, hw::Splitter<1>); its status registers are the
// RTL's `counts` outputs.
struct Splitter : StagePorts {
  sc_core::sc_in<hw::StageVertex> in_data;
  sc_core::sc_out<hw::SplitHeader> out_hdr;
  sc_core::sc_out<hw::TriLane> out_lane;
  sc_core::sc_out<hw::SplitCounts> counts;
  uint64_t triangles_in = 0, culled_near = 0, culled_degenerate = 0, triangles_split = 0, split_limited = 0,
           split_children = 0, split_vertices = 0;
  int max_depth = 0;
  uint64_t child_cycles = 0;
  bool r_busy = false;  // the RTL's busy register (the trace's)
  explicit Splitter(sc_core::sc_module_name n);
  ~Splitter() override;
  struct Model;

 private:
  std::unique_ptr<Model> m_;
  void tick() override;
};

// Fig. 3 block 3, one lane (hw/rtl/tn_unit.sv, hw::TNUnit<1>).
struct TNUnit : StagePorts {
  sc_core::sc_in<hw::SplitHeader> in_hdr;
  sc_core::sc_in<hw::TriLane> in_lane;
  sc_core::sc_out<hw::TBundle<1>> out_data;
  explicit TNUnit(sc_core::sc_module_name n);
  ~TNUnit() override;
  struct Model;

 private:
  std::unique_ptr<Model> m_;
  void tick() override;
};

// Fig. 3 block 4, one lane (hw/rtl/fact_unit.sv, hw::FactUnit<1>); its status registers are the
// RTL's `counts` outputs.
struct FactUnit : StagePorts {
  sc_core::sc_in<hw::TBundle<1>> in_data;
  sc_core::sc_out<hw::WBundle<1>> out_data;
  sc_core::sc_out<hw::FactCounts> counts;
  uint64_t culled_degenerate = 0, off_screen = 0, hits = 0, t_saturations = 0, exact_rejected = 0;
  uint64_t index_saturations = 0;
  explicit FactUnit(sc_core::sc_module_name n);
  ~FactUnit() override;
  struct Model;

 private:
  std::unique_ptr<Model> m_;
  void tick() override;
};

// The input port's dispatcher for one or two units (hw/rtl/dispatch.sv, K = 1, and dispatch_k2.sv,
// K = 2: hw::StreamDispatch<1>, <2>); its status registers are the RTL's `counts` outputs. The unit
// ports are vectors of `units` ports (bound through out_valid_at(u) ..., as hw::StreamDispatch<KMAX>'s).
// r_target (the trace's) is followed at the ports: the unit a chunk descriptor went to, set in the
// clock it is offered, as hw::StreamDispatch sets it.
struct StreamDispatch : sc_core::sc_module {
  sc_core::sc_in<bool> clk;
  sc_core::sc_in<bool> rst;
  sc_core::sc_in<bool> pass_done;
  sc_core::sc_in<bool> in_valid;
  sc_core::sc_in<hw::StreamBeat> in_data;
  sc_core::sc_out<bool> in_ready;
  sc_core::sc_vector<sc_core::sc_out<bool>> out_valid;
  sc_core::sc_vector<sc_core::sc_out<hw::StreamBeat>> out_data;
  sc_core::sc_vector<sc_core::sc_in<bool>> out_ready;
  sc_core::sc_vector<sc_core::sc_in<bool>> chunk_done;
  sc_core::sc_out<hw::DispatchCounts> counts;
  hw::StageActivity act;
  uint64_t chunks = 0, wait_pass = 0;
  int r_target = 0;

  // unit u's ports, as hw::StreamDispatch's (Top binds them so)
  sc_core::sc_out<bool>& out_valid_at(int u) { return out_valid[u]; }
  sc_core::sc_out<hw::StreamBeat>& out_data_at(int u) { return out_data[u]; }
  sc_core::sc_in<bool>& out_ready_at(int u) { return out_ready[u]; }
  sc_core::sc_in<bool>& chunk_done_at(int u) { return chunk_done[u]; }

  SC_HAS_PROCESS(StreamDispatch);
  StreamDispatch(sc_core::sc_module_name n, int units);
  ~StreamDispatch() override;
  struct Model;

 private:
  const int units_;
  std::unique_ptr<Model> m_;
  void tick();
  template <class V>
  void clock(V& v);
};

// Fig. 3 block 5, the frame-buffer writer for one or two units of one lane, on its four banks
// (hw/rtl/fb_writer.sv, K = 1, and fb_writer_k2.sv, K = 2, on the bank macros' behavioural model,
// scripts/synth/ptp_fb_bank_ram.sv; hw::FbWriter<1, 1>, <1, 2>); its status registers are the RTL's
// `counts` outputs. The unit ports are vectors of `units` ports. The trace's bank registers (r_we,
// r_word, r_data) are the SystemC writer's only: the VCD of --model rtl leaves them out.
struct FbWriter : sc_core::sc_module {
  sc_core::sc_in<bool> clk;
  sc_core::sc_in<bool> rst;
  sc_core::sc_in<hw::FrameCfg> cfg;
  sc_core::sc_vector<sc_core::sc_in<bool>> in_valid;
  sc_core::sc_vector<sc_core::sc_in<hw::WBundle<1>>> in_data;
  sc_core::sc_vector<sc_core::sc_out<bool>> in_ready;
  sc_core::sc_out<bool> rb_valid;
  sc_core::sc_out<hw::ReadbackBeat> rb_data;
  sc_core::sc_in<bool> rb_ready;
  sc_core::sc_out<bool> count_en;
  sc_core::sc_out<bool> pass_done;
  sc_core::sc_out<bool> frame_done;
  sc_core::sc_out<hw::FbCounts> counts;
  uint64_t writes = 0, replaced = 0, dropped_tile = 0, combined = 0, conflict_cycles = 0;
  uint64_t cycles_clear = 0, cycles_stream = 0, cycles_readback = 0, beats = 0, tiles_skipped = 0;
  hw::StageActivity act;
  int r_phase = 0;  // (hw::FbWriter::CLEAR)
  uint32_t r_pass = 0;

  // unit u's inputs, as hw::FbWriter's (Top binds them so)
  sc_core::sc_in<bool>& in_valid_at(int u) { return in_valid[u]; }
  sc_core::sc_in<hw::WBundle<1>>& in_data_at(int u) { return in_data[u]; }
  sc_core::sc_out<bool>& in_ready_at(int u) { return in_ready[u]; }

  SC_HAS_PROCESS(FbWriter);
  FbWriter(sc_core::sc_module_name n, int units);
  ~FbWriter() override;
  struct Model;

 private:
  const int units_;
  std::unique_ptr<Model> m_;
  void tick();
  template <class V>
  void clock(V& v);
};

// The blocks of a unit and the top in --model rtl (hw/modules/top.hpp's ScBlocks for the SystemC
// ones): every block as RTL; the dispatcher and the writer for the K units of the Top (1 or 2: the
// RTL of hw/rtl/) whatever KMAX.
struct Blocks {
  template <int KMAX>
  using Dispatch = rtl::StreamDispatch;
  template <int KMAX>
  using Writer = rtl::FbWriter;
  using Decoder = rtl::Decoder;
  using Vertex = VertexUnit;
  using Index = IndexUnit;
  using Split = Splitter;
  using TN = TNUnit;
  using Fact = FactUnit;
};

}  // namespace ptp::rtl

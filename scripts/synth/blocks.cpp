// Elaboration tops for the SystemC synthesizer (ICSC): one design per Fig. 3 block and the Top,
// chosen by PTP_SYNTH_BLOCK (scripts/synth/CMakeLists.txt builds one <block>_sctool per value).
// ICSC wants the design under a testbench module with every port bound to a signal; the design is
// `tb.dut` (ELAB_TOP), its unbound-in-the-design ports become the SystemVerilog module's ports.
// Nothing here is hardware: it only instantiates hw/modules as the cycle model does (LANES lanes).
#include <systemc.h>

#include "hw/modules/channels.hpp"
#include "hw/modules/dispatch.hpp"
#include "hw/modules/fact_unit.hpp"
#include "hw/modules/fb_bank_ram.hpp"
#include "hw/modules/index_unit.hpp"
#include "hw/modules/ray_index_pipe.hpp"
#include "hw/modules/splitter.hpp"
#include "hw/modules/tn_unit.hpp"
#include "hw/modules/top.hpp"
#include "hw/modules/vertex_unit.hpp"
#include "hw/datapath/hw_forms.hpp"

#ifndef PTP_SYNTH_DIV_K
#define PTP_SYNTH_DIV_K 1
#endif
#ifndef PTP_SYNTH_LANES
#define PTP_SYNTH_LANES 1
#endif
#ifndef PTP_SYNTH_UNITS
#define PTP_SYNTH_UNITS 1
#endif

namespace ptp::hw::synth {

constexpr int LANES = PTP_SYNTH_LANES;
constexpr int UNITS = PTP_SYNTH_UNITS;  // K, the special processors of a Top (and the writer's inputs)

// The index unit's datapath alone (block 6, `ray_index`): dp::ray_index_hw, the eqs. (4), (6)
// divider pair sharing the divisor 2l, between input and output registers, with flat ports. Not a
// Fig. 3 block: it measures the datapath function the index unit calls while the blocks' record
// channels do not yet translate (docs/hw.md).
struct RayIndex : sc_module {
  sc_in<bool> clk{"clk"}, rst{"rst"};
  sc_in<int64_t> l{"l"}, d_z{"d_z"}, d_y{"d_y"};
  sc_out<int32_t> n_z{"n_z"}, n_y{"n_y"};
  SC_HAS_PROCESS(RayIndex);
  explicit RayIndex(sc_module_name n) : sc_module(n) {
    SC_CTHREAD(run, clk.pos());
    reset_signal_is(rst, true);
  }
  void run() {
    n_z.write(0);
    n_y.write(0);
    wait();
    while (true) {
      dp::VertexState s;
      s.r[0] = 0;
      s.r[1] = 0;
      s.r[2] = 0;
      s.l = l.read();
      s.d_z = d_z.read();
      s.d_y = d_y.read();
      const dp::VertexIndex x = dp::ray_index_hw(s);
      n_z.write(x.n_z);
      n_y.write(x.n_y);
      wait();
    }
  }
};

// The signals every stage (stage.hpp) has besides its data ports.
struct StageSignals {
  sc_signal<bool> rst{"rst"}, count_en{"count_en"}, in_valid{"in_valid"}, in_ready{"in_ready"},
      out_valid{"out_valid"}, out_ready{"out_ready"};
  sc_signal<FrameCfg> cfg{"cfg"};
  template <class B>
  void bind(B& b, sc_clock& clk) {
    b.clk(clk);
    b.rst(rst);
    b.cfg(cfg);
    b.count_en(count_en);
    b.in_valid(in_valid);
    b.in_ready(in_ready);
    b.out_valid(out_valid);
    b.out_ready(out_ready);
  }
};

struct Tb : sc_module {
  sc_clock clk{"clk", 10, SC_NS};
  StageSignals s;
#if PTP_SYNTH_BLOCK == 1
  VertexUnit dut{"dut"};
  sc_signal<SrcVertex> in_data{"in_data"};
  sc_signal<StageVertex> out_data{"out_data"};
#elif PTP_SYNTH_BLOCK == 2
  IndexUnit dut{"dut"};
  sc_signal<StageVertex> in_data{"in_data"};
  sc_signal<StageVertex> out_data{"out_data"};
#elif PTP_SYNTH_BLOCK == 3
  Splitter<LANES> dut{"dut"};
  sc_signal<StageVertex> in_data{"in_data"};
  sc_signal<SplitHeader> out_hdr{"out_hdr"};
  sc_signal<TriLane> out_lane[LANES];
  sc_signal<SplitCounts> counts{"counts"};
#elif PTP_SYNTH_BLOCK == 4
  TNUnit<LANES> dut{"dut"};
  sc_signal<SplitHeader> in_hdr{"in_hdr"};
  sc_signal<TriLane> in_lane[LANES];
  sc_signal<TBundle<LANES>> out_data{"out_data"};
#elif PTP_SYNTH_BLOCK == 5
  FactUnit<LANES> dut{"dut"};
  sc_signal<TBundle<LANES>> in_data{"in_data"};
  sc_signal<WBundle<LANES>> out_data{"out_data"};
  sc_signal<FactCounts> counts{"counts"};
#elif PTP_SYNTH_BLOCK == 6
  RayIndex dut{"dut"};
  sc_signal<int64_t> l{"l"}, d_z{"d_z"}, d_y{"d_y"};
  sc_signal<int32_t> n_z{"n_z"}, n_y{"n_y"};
#elif PTP_SYNTH_BLOCK == 7
  // the same divider pair pipelined, PTP_SYNTH_DIV_K restoring steps a stage (ray_index_pipe.hpp)
  RayIndexPipe<PTP_SYNTH_DIV_K> dut{"dut"};
  sc_signal<bool> en{"en"}, in_valid{"in_valid"}, out_valid{"out_valid"};
  sc_signal<int64_t> l{"l"}, d_z{"d_z"}, d_y{"d_y"};
  sc_signal<int32_t> n_z{"n_z"}, n_y{"n_y"};
#elif PTP_SYNTH_BLOCK == 8
  // one frame-buffer bank: the RAM macro (a black box) and its read-modify-write port (fb_bank_ram.hpp)
  FbBank<FB_BANK_WORD_BITS> dut{"dut"};
  sc_signal<bool> op_v{"op_v"}, op_clear{"op_clear"}, rd_v{"rd_v"}, repl{"repl"};
  sc_signal<uint32_t> op_word{"op_word"};
  sc_signal<uint64_t> op_key{"op_key"}, rd_data{"rd_data"};
#elif PTP_SYNTH_BLOCK == 9
  // Fig. 3 block 5: the frame-buffer writer on its four banks (K unit inputs)
  FbWriter<LANES, UNITS> dut{"dut", UNITS};  // (UNITS = 1: plain unit ports, I7)
  sc_vector<sc_signal<bool>> in_valid{"in_valid", UNITS}, in_ready{"in_ready", UNITS};
  sc_vector<sc_signal<WBundle<LANES>>> in_data{"in_data", UNITS};
  sc_signal<bool> rb_valid{"rb_valid"}, rb_ready{"rb_ready"}, count_en{"count_en"}, pass_done{"pass_done"},
      frame_done{"frame_done"};
  sc_signal<ReadbackBeat> rb_data{"rb_data"};
  sc_signal<FbCounts> counts{"counts"};
#elif PTP_SYNTH_BLOCK == 10
  // the stream decoder of one unit (decoder.hpp)
  StreamDecoder dut{"dut"};
  sc_signal<bool> in_valid{"in_valid"}, in_ready{"in_ready"}, out_valid{"out_valid"}, out_ready{"out_ready"},
      chunk_done{"chunk_done"};
  sc_signal<StreamBeat> in_data{"in_data"};
  sc_signal<SrcVertex> out_data{"out_data"};
  sc_signal<DecStatus> status{"status"};
#elif PTP_SYNTH_BLOCK == 11
  // the whole processor: the dispatcher, K units, the frame-buffer writer (top.hpp)
  Top<LANES, ScBlocks<LANES>, UNITS> dut{"dut", UNITS};  // (UNITS = 1: the dispatcher's and writer's unit ports plain, I7)
  sc_signal<bool> in_valid{"in_valid"}, in_ready{"in_ready"}, rb_valid{"rb_valid"}, rb_ready{"rb_ready"},
      pass_done{"pass_done"}, frame_done{"frame_done"};
  sc_signal<StreamBeat> in_data{"in_data"};
  sc_signal<ReadbackBeat> rb_data{"rb_data"};
#elif PTP_SYNTH_BLOCK == 12
  // the input port's dispatcher (dispatch.hpp), K unit outputs
  StreamDispatch<UNITS> dut{"dut", UNITS};  // (UNITS = 1: plain unit ports, I7)
  sc_signal<bool> in_valid{"in_valid"}, in_ready{"in_ready"}, pass_done{"pass_done"};
  sc_signal<StreamBeat> in_data{"in_data"};
  sc_vector<sc_signal<bool>> out_valid{"out_valid", UNITS}, out_ready{"out_ready", UNITS}, chunk_done{"chunk_done", UNITS};
  sc_vector<sc_signal<StreamBeat>> out_data{"out_data", UNITS};
  sc_signal<DispatchCounts> counts{"counts"};
#else
#error "PTP_SYNTH_BLOCK: 1 vertex, 2 index, 3 splitter, 4 tn, 5 fact, 6 ray_index, 7 ray_index_pipe, 8 fb_bank, 9 fb_writer, 10 decoder, 11 top, 12 dispatch"
#endif
  SC_CTOR(Tb) {
#if PTP_SYNTH_BLOCK == 6 || PTP_SYNTH_BLOCK == 7
    dut.clk(clk);
    dut.rst(s.rst);
#if PTP_SYNTH_BLOCK == 7
    dut.en(en);
    dut.in_valid(in_valid);
    dut.out_valid(out_valid);
#endif
    dut.l(l);
    dut.d_z(d_z);
    dut.d_y(d_y);
    dut.n_z(n_z);
    dut.n_y(n_y);
#elif PTP_SYNTH_BLOCK == 8
    dut.clk(clk);
    dut.rst(s.rst);
    dut.op_v(op_v);
    dut.op_clear(op_clear);
    dut.op_word(op_word);
    dut.op_key(op_key);
    dut.rd_v(rd_v);
    dut.repl(repl);
    dut.rd_data(rd_data);
#elif PTP_SYNTH_BLOCK == 12
    dut.clk(clk);
    dut.rst(s.rst);
    dut.pass_done(pass_done);
    dut.in_valid(in_valid);
    dut.in_data(in_data);
    dut.in_ready(in_ready);
    for (int u = 0; u < UNITS; ++u) {
      dut.out_valid_at(u)(out_valid[u]);
      dut.out_data_at(u)(out_data[u]);
      dut.out_ready_at(u)(out_ready[u]);
      dut.chunk_done_at(u)(chunk_done[u]);
    }
    dut.counts(counts);
#elif PTP_SYNTH_BLOCK >= 9
    dut.clk(clk);
    dut.rst(s.rst);
    dut.cfg(s.cfg);
#if PTP_SYNTH_BLOCK == 9
    for (int u = 0; u < UNITS; ++u) {
      dut.in_valid_at(u)(in_valid[u]);
      dut.in_data_at(u)(in_data[u]);
      dut.in_ready_at(u)(in_ready[u]);
    }
    dut.count_en(count_en);
    dut.counts(counts);
#else
    dut.in_valid(in_valid);
    dut.in_data(in_data);
    dut.in_ready(in_ready);
#endif
#if PTP_SYNTH_BLOCK == 10
    dut.out_valid(out_valid);
    dut.out_data(out_data);
    dut.out_ready(out_ready);
    dut.chunk_done(chunk_done);
    dut.status(status);
#else
    dut.rb_valid(rb_valid);
    dut.rb_data(rb_data);
    dut.rb_ready(rb_ready);
    dut.pass_done(pass_done);
    dut.frame_done(frame_done);
#endif
#else
    s.bind(dut, clk);
#endif
#if PTP_SYNTH_BLOCK == 1 || PTP_SYNTH_BLOCK == 2 || PTP_SYNTH_BLOCK == 5
    dut.in_data(in_data);
    dut.out_data(out_data);
#if PTP_SYNTH_BLOCK == 5
    dut.counts(counts);
#endif
#elif PTP_SYNTH_BLOCK == 3
    dut.in_data(in_data);
    dut.out_hdr(out_hdr);
    for (int q = 0; q < LANES; ++q) lane_port(dut.out_lane, q)(out_lane[q]);
    dut.counts(counts);
#elif PTP_SYNTH_BLOCK == 4
    dut.in_hdr(in_hdr);
    for (int q = 0; q < LANES; ++q) lane_port(dut.in_lane, q)(in_lane[q]);
    dut.out_data(out_data);
#endif
  }
};

}  // namespace ptp::hw::synth

int sc_main(int, char*[]) {
  ptp::hw::synth::Tb tb{"tb"};
  sc_start(SC_ZERO_TIME);
  return 0;
}

#pragma once
// The special processor of Fig. 3 (Unit: the stream decoder and five blocks in a pipeline) and the
// top that holds K of them behind one stream dispatcher, sharing one frame buffer.
//
//   packets -> [StreamDispatch] -> [StreamDecoder] -> [1 VertexUnit] -> [IndexUnit] -> [2 Splitter]
//              -> [3 TNUnit] -> [4 FactUnit] -> [5 FbWriter + RAM]
//
// Each arrow is a valid/ready channel (channels.hpp), one register per block: an unsplit
// triangle goes from its last strip vertex at the vertex unit's input to its frame-buffer write
// in 6 clocks, and a new one can follow every clock.
#include <string>

#include <systemc>

#include "hw/modules/channels.hpp"
#include "hw/modules/decoder.hpp"
#include "hw/modules/dispatch.hpp"
#include "hw/modules/fact_unit.hpp"
#include "hw/modules/fb_writer.hpp"
#include "hw/modules/index_unit.hpp"
#include "hw/modules/splitter.hpp"
#include "hw/modules/tn_unit.hpp"
#include "hw/modules/vertex_unit.hpp"

namespace ptp::hw {

// The blocks a unit and the top are built of: these SystemC modules, or another set with the same
// ports and status registers (models/rtl/rtl_blocks.hpp: the Verilated hw/rtl/*.sv, `--model rtl`).
// Dispatch and Writer are the top's, for at most KMAX units.
template <int LANES>
struct ScBlocks {
  template <int KMAX>
  using Dispatch = StreamDispatch<KMAX>;
  template <int KMAX>
  using Writer = FbWriter<LANES, KMAX>;
  using Decoder = StreamDecoder;
  using Vertex = VertexUnit;
  using Index = IndexUnit;
  using Split = Splitter<LANES>;
  using TN = TNUnit<LANES>;
  using Fact = FactUnit<LANES>;
};

template <int LANES, class B = ScBlocks<LANES>>
struct Unit : sc_core::sc_module {
  sc_core::sc_in<bool> clk;
  sc_core::sc_in<bool> rst;
  sc_core::sc_in<FrameCfg> cfg;
  sc_core::sc_in<bool> count_en;

  sc_core::sc_in<bool> in_valid;  // the unit's chunks of the stream, from the dispatcher
  sc_core::sc_in<StreamBeat> in_data;
  sc_core::sc_out<bool> in_ready;
  sc_core::sc_out<bool> chunk_done;

  sc_core::sc_out<bool> out_valid;  // writes to the frame buffer
  sc_core::sc_out<WBundle<LANES>> out_data;
  sc_core::sc_in<bool> out_ready;

  typename B::Decoder decoder;
  typename B::Vertex vertex;
  typename B::Index index;
  typename B::Split splitter;
  typename B::TN tn;
  typename B::Fact fact;

  // the links between the blocks
  link<DecStatus> d_status;  // the decoder's phase, FIFO level, idle and starve
  link<bool> d_valid, d_ready;
  link<SrcVertex> d_data;
  link<bool> v_valid, v_ready;
  link<StageVertex> v_data;
  link<bool> i_valid, i_ready;
  link<StageVertex> i_data;
  link<bool> s_valid, s_ready;
  link<SplitHeader> s_hdr;
  sc_core::sc_vector<link<TriLane>> s_lane;
  link<SplitCounts> s_counts;  // the splitter's status registers
  link<bool> t_valid, t_ready;
  link<TBundle<LANES>> t_data;
  link<FactCounts> f_counts;  // the fact unit's status registers

  explicit Unit(sc_core::sc_module_name n)
      : sc_core::sc_module(n), decoder("decoder"), vertex("vertex"), index("index"), splitter("splitter"), tn("tn"), fact("fact"),
        d_status("d_status"), d_valid("d_valid"), d_ready("d_ready"), d_data("d_data"), v_valid("v_valid"), v_ready("v_ready"), v_data("v_data"), i_valid("i_valid"), i_ready("i_ready"),
        i_data("i_data"), s_valid("s_valid"), s_ready("s_ready"), s_hdr("s_hdr"), s_lane("s_lane", LANES), s_counts("s_counts"),
        t_valid("t_valid"), t_ready("t_ready"), t_data("t_data"), f_counts("f_counts") {
    decoder.clk(clk);
    decoder.rst(rst);
    decoder.cfg(cfg);
    decoder.in_valid(in_valid);
    decoder.in_data(in_data);
    decoder.in_ready(in_ready);
    decoder.out_valid(d_valid);
    decoder.out_data(d_data);
    decoder.out_ready(d_ready);
    decoder.chunk_done(chunk_done);
    decoder.status(d_status);

    vertex.clk(clk);
    vertex.rst(rst);
    vertex.cfg(cfg);
    vertex.count_en(count_en);
    vertex.in_valid(d_valid);
    vertex.in_data(d_data);
    vertex.in_ready(d_ready);
    vertex.out_valid(v_valid);
    vertex.out_data(v_data);
    vertex.out_ready(v_ready);

    index.clk(clk);
    index.rst(rst);
    index.cfg(cfg);
    index.count_en(count_en);
    index.in_valid(v_valid);
    index.in_data(v_data);
    index.in_ready(v_ready);
    index.out_valid(i_valid);
    index.out_data(i_data);
    index.out_ready(i_ready);

    splitter.clk(clk);
    splitter.rst(rst);
    splitter.cfg(cfg);
    splitter.count_en(count_en);
    splitter.in_valid(i_valid);
    splitter.in_data(i_data);
    splitter.in_ready(i_ready);
    splitter.out_valid(s_valid);
    splitter.out_hdr(s_hdr);
    for (int q = 0; q < LANES; ++q) lane_port(splitter.out_lane, q)(s_lane[q]);
    splitter.out_ready(s_ready);
    splitter.counts(s_counts);

    tn.clk(clk);
    tn.rst(rst);
    tn.cfg(cfg);
    tn.count_en(count_en);
    tn.in_valid(s_valid);
    tn.in_hdr(s_hdr);
    for (int q = 0; q < LANES; ++q) lane_port(tn.in_lane, q)(s_lane[q]);
    tn.in_ready(s_ready);
    tn.out_valid(t_valid);
    tn.out_data(t_data);
    tn.out_ready(t_ready);

    fact.clk(clk);
    fact.rst(rst);
    fact.cfg(cfg);
    fact.count_en(count_en);
    fact.in_valid(t_valid);
    fact.in_data(t_data);
    fact.in_ready(t_ready);
    fact.out_valid(out_valid);
    fact.out_data(out_data);
    fact.out_ready(out_ready);
    fact.counts(f_counts);
  }
};

// KMAX, the most units K (set at elaboration) the top takes: the dispatcher's and the writer's
// (KMAX = 1, what synthesis gets of a one-unit top: their unit ports plain, I7; KMAX = 2 two named
// ports each; dispatch.hpp, fb_writer.hpp), bound through their out_valid_at(u), in_valid_at(u), ...
template <int LANES, class B = ScBlocks<LANES>, int KMAX = MAX_UNITS>
struct Top : sc_core::sc_module {
  sc_core::sc_in<bool> clk;
  sc_core::sc_in<bool> rst;
  sc_core::sc_in<FrameCfg> cfg;

  sc_core::sc_in<bool> in_valid;  // the processor's input port: the host's packets
  sc_core::sc_in<StreamBeat> in_data;
  sc_core::sc_out<bool> in_ready;

  sc_core::sc_out<bool> rb_valid;
  sc_core::sc_out<ReadbackBeat> rb_data;
  sc_core::sc_in<bool> rb_ready;
  sc_core::sc_out<bool> pass_done;
  sc_core::sc_out<bool> frame_done;

  typename B::template Dispatch<KMAX> dispatch;
  sc_core::sc_vector<Unit<LANES, B>> units;
  typename B::template Writer<KMAX> fb;

  link<bool> count_en;
  link<DispatchCounts> d_counts;  // the dispatcher's and the writer's status registers
  link<FbCounts> fb_counts;
  sc_core::sc_vector<link<bool>> b_valid, b_ready, b_done;
  sc_core::sc_vector<link<StreamBeat>> b_data;
  sc_core::sc_vector<link<bool>> w_valid, w_ready;
  sc_core::sc_vector<link<WBundle<LANES>>> w_data;

  Top(sc_core::sc_module_name n, int k)
      : sc_core::sc_module(n), dispatch("dispatch", k), units("u", k), fb("fb", k), count_en("count_en"),
        d_counts("d_counts"), fb_counts("fb_counts"),
        b_valid("b_valid", k), b_ready("b_ready", k), b_done("b_done", k),
        b_data("b_data", k), w_valid("w_valid", k), w_ready("w_ready", k), w_data("w_data", k) {
    dispatch.clk(clk);
    dispatch.rst(rst);
    dispatch.pass_done(pass_done);  // (the frame-buffer writer drives it)
    dispatch.in_valid(in_valid);
    dispatch.in_data(in_data);
    dispatch.in_ready(in_ready);
    dispatch.counts(d_counts);
    for (int u = 0; u < k; ++u) {
      Unit<LANES, B>& x = units[u];
      x.clk(clk);
      x.rst(rst);
      x.cfg(cfg);
      x.count_en(count_en);
      x.in_valid(b_valid[u]);
      x.in_data(b_data[u]);
      x.in_ready(b_ready[u]);
      x.chunk_done(b_done[u]);
      dispatch.out_valid_at(u)(b_valid[u]);
      dispatch.out_data_at(u)(b_data[u]);
      dispatch.out_ready_at(u)(b_ready[u]);
      dispatch.chunk_done_at(u)(b_done[u]);
      x.out_valid(w_valid[u]);
      x.out_data(w_data[u]);
      x.out_ready(w_ready[u]);
      fb.in_valid_at(u)(w_valid[u]);
      fb.in_data_at(u)(w_data[u]);
      fb.in_ready_at(u)(w_ready[u]);
    }
    fb.clk(clk);
    fb.rst(rst);
    fb.cfg(cfg);
    fb.rb_valid(rb_valid);
    fb.rb_data(rb_data);
    fb.rb_ready(rb_ready);
    fb.count_en(count_en);
    fb.pass_done(pass_done);
    fb.frame_done(frame_done);
    fb.counts(fb_counts);
  }
};

}  // namespace ptp::hw

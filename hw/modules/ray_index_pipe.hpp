#pragma once
// The index unit's divider pair (eqs. 4, 6: N_z, N_y of one vertex, sharing the divisor 2l) as a
// pipeline that takes one vertex and gives one index pair per clock (issue 14, item 3): the prep
// stage (dp::div_prep: the signs, the rounding offset, the saturation compare) and STAGES = 15 / K
// stages of K restoring steps (dp::div_stage), a register after each (hw/datapath/div_pipe.hpp):
// STAGES + 1 registers from the ports to n_z, n_y. A fixed-latency valid chain: a vertex whose l,
// d_z, d_y are on the ports with in_valid at enabled rising edge e is on n_z, n_y with out_valid
// after enabled edge e + STAGES: LATENCY = STAGES + 1 clocks (the one-clock form, blocks.cpp's
// RayIndex, has 1), one vertex per clock. en low holds every register (the stall of a valid/ready
// stage: in_ready = en, en = out_ready || !out_valid outside).
//
// Structure, for the synthesizers: the prep and the last stage (with the result) are RayIndexPipe's
// two threads; the STAGES - 1 stages between are DivStage modules in a chain (DivChain, recursive
// over the count), each one clocked thread with scalar registers and one wait() per loop iteration.
// Not one thread with arrays of stage registers: ICSC writes a register array's next state as one
// array assignment (`d__next = d_;`), which Yosys 0.55 does not read ("Insufficient number of
// array indices").
// The divider pair alone, for the cost table and the iCE40 runs: the cycle model's index unit
// (hw/modules/index_unit.hpp) runs the same steps (hw/datapath/div_pipe.hpp, P = 4) inside its own
// stage thread; docs/hw.md "A pipelined divider" says why P = 4.
#include <systemc>

#include "hw/datapath/div_pipe.hpp"

namespace ptp::hw {

// The stage-boundary ports of every module of the chain: inputs X_i, outputs X_o, X in v (valid),
// d (the shifted divisor of the next step), zr, zq, zn, zs and yr, yq, yn, ys (dp::DivState's r, q,
// neg, sat of the two quotients). Scalar ports only.
struct DivLink : sc_core::sc_module {
  sc_core::sc_in<bool> clk{"clk"}, rst{"rst"}, en{"en"};
  sc_core::sc_in<bool> v_i{"v_i"}, zn_i{"zn_i"}, zs_i{"zs_i"}, yn_i{"yn_i"}, ys_i{"ys_i"};
  sc_core::sc_in<uint64_t> d_i{"d_i"}, zr_i{"zr_i"}, yr_i{"yr_i"};
  sc_core::sc_in<uint32_t> zq_i{"zq_i"}, yq_i{"yq_i"};
  sc_core::sc_out<bool> v_o{"v_o"}, zn_o{"zn_o"}, zs_o{"zs_o"}, yn_o{"yn_o"}, ys_o{"ys_o"};
  sc_core::sc_out<uint64_t> d_o{"d_o"}, zr_o{"zr_o"}, yr_o{"yr_o"};
  sc_core::sc_out<uint32_t> zq_o{"zq_o"}, yq_o{"yq_o"};
  explicit DivLink(sc_core::sc_module_name n) : sc_core::sc_module(n) {}

  // elaboration: a child link's clock and inputs from this link's ports, or its outputs to them
  void pass_inputs_to(DivLink& c) {
    c.clk(clk), c.rst(rst), c.en(en);
    c.v_i(v_i), c.zn_i(zn_i), c.zs_i(zs_i), c.yn_i(yn_i), c.ys_i(ys_i);
    c.d_i(d_i), c.zr_i(zr_i), c.yr_i(yr_i), c.zq_i(zq_i), c.yq_i(yq_i);
  }
  void pass_outputs_of(DivLink& c) {
    c.v_o(v_o), c.zn_o(zn_o), c.zs_o(zs_o), c.yn_o(yn_o), c.ys_o(ys_o);
    c.d_o(d_o), c.zr_o(zr_o), c.yr_o(yr_o), c.zq_o(zq_o), c.yq_o(yq_o);
  }
};

// The signals of one stage boundary, as members of a module (ICSC takes no record of signals), and
// their binding to a link's inputs or outputs.
#define PTP_DIV_WIRES(S)                                                                           \
  sc_core::sc_signal<bool> v##S{"v" #S}, zn##S{"zn" #S}, zs##S{"zs" #S}, yn##S{"yn" #S}, ys##S{"ys" #S}; \
  sc_core::sc_signal<uint64_t> d##S{"d" #S}, zr##S{"zr" #S}, yr##S{"yr" #S};                      \
  sc_core::sc_signal<uint32_t> zq##S{"zq" #S}, yq##S{"yq" #S}
#define PTP_DIV_FEED(C, S)                                                 \
  (C).v_i(v##S), (C).zn_i(zn##S), (C).zs_i(zs##S), (C).yn_i(yn##S), (C).ys_i(ys##S); \
  (C).d_i(d##S), (C).zr_i(zr##S), (C).yr_i(yr##S), (C).zq_i(zq##S), (C).yq_i(yq##S)
#define PTP_DIV_DRIVE(C, S)                                                \
  (C).v_o(v##S), (C).zn_o(zn##S), (C).zs_o(zs##S), (C).yn_o(yn##S), (C).ys_o(ys##S); \
  (C).d_o(d##S), (C).zr_o(zr##S), (C).yr_o(yr##S), (C).zq_o(zq##S), (C).yq_o(yq##S)

// One quotient's dp::DivState from its four stage-boundary ports, and into them (port references:
// what ICSC takes in a process's function, as write_on_change in channels.hpp).
template <class R, class Q, class B>
inline void div_state_read(R& r, Q& q, B& neg, B& sat, dp::DivState& x) {
  x.r = r.read();
  x.q = q.read();
  x.neg = neg.read();
  x.sat = sat.read();
}
template <class R, class Q, class B>
inline void div_state_write(R& r, Q& q, B& neg, B& sat, const dp::DivState& x) {
  r.write(x.r);
  q.write(x.q);
  neg.write(x.neg);
  sat.write(x.sat);
}

// One stage of K restoring steps on both quotients, its outputs registered.
template <int K>
struct DivStage : DivLink {
  SC_HAS_PROCESS(DivStage);
  explicit DivStage(sc_core::sc_module_name n) : DivLink(n) {
    SC_CTHREAD(run, clk.pos());
    reset_signal_is(rst, true);
  }
  void run() {
    v_o.write(false);  // the data registers need no reset (v_o says what they hold)
    wait();
    while (true) {
      if (en.read()) {
        dp::DivState z, y;
        div_state_read(zr_i, zq_i, zn_i, zs_i, z);
        div_state_read(yr_i, yq_i, yn_i, ys_i, y);
        const uint64_t d = d_i.read();
        dp::div_stage<K>(d, z);
        dp::div_stage<K>(d, y);
        div_state_write(zr_o, zq_o, zn_o, zs_o, z);
        div_state_write(yr_o, yq_o, yn_o, ys_o, y);
        d_o.write(d >> K);
        v_o.write(v_i.read());
      }
      wait();
    }
  }
};

// N stages in a row (N >= 1): the head, then a chain of N - 1.
template <int K, int N>
struct DivChain : DivLink {
  DivStage<K> head{"head"};
  PTP_DIV_WIRES(_m);
  DivChain<K, N - 1> tail{"tail"};
  explicit DivChain(sc_core::sc_module_name n) : DivLink(n) {
    pass_inputs_to(head);
    PTP_DIV_DRIVE(head, _m);
    tail.clk(clk), tail.rst(rst), tail.en(en);
    PTP_DIV_FEED(tail, _m);
    pass_outputs_of(tail);
  }
};

template <int K>
struct DivChain<K, 1> : DivLink {
  DivStage<K> head{"head"};
  explicit DivChain(sc_core::sc_module_name n) : DivLink(n) {
    pass_inputs_to(head);
    pass_outputs_of(head);
  }
};

template <int K>
struct RayIndexPipe : sc_core::sc_module {
  static_assert(dp::DIV_Q % K == 0, "stages of equal depth: K divides 15");
  static constexpr int STAGES = dp::div_pipe_stages(dp::DIV_Q, K);
  static_assert(STAGES >= 2, "the prep, a chain of stages, the last stage: K <= 5");
  static constexpr int LATENCY = STAGES + 1;

  sc_core::sc_in<bool> clk{"clk"}, rst{"rst"}, en{"en"}, in_valid{"in_valid"};
  sc_core::sc_in<int64_t> l{"l"}, d_z{"d_z"}, d_y{"d_y"};
  sc_core::sc_out<bool> out_valid{"out_valid"};
  sc_core::sc_out<int32_t> n_z{"n_z"}, n_y{"n_y"};

  SC_HAS_PROCESS(RayIndexPipe);
  explicit RayIndexPipe(sc_core::sc_module_name n) : sc_core::sc_module(n) {
    mid.clk(clk), mid.rst(rst), mid.en(en);
    PTP_DIV_FEED(mid, 0);
    PTP_DIV_DRIVE(mid, 1);
    SC_CTHREAD(prep, clk.pos());
    reset_signal_is(rst, true);
    SC_CTHREAD(last, clk.pos());
    reset_signal_is(rst, true);
  }

  // stage 0: the prep of both quotients from the ports (one shifted divisor: b is shared)
  void prep() {
    v0.write(false);
    wait();
    while (true) {
      if (en.read()) {
        const int64_t ll = l.read();
        const uint64_t b = uint64_t(2 * ll);
        dp::DivState z, y;
        d0.write(dp::div_prep<dp::DIV_Q>(2 * d_z.read() + ll, b, z));
        dp::div_prep<dp::DIV_Q>(2 * d_y.read() + ll, b, y);
        div_state_write(zr0, zq0, zn0, zs0, z);
        div_state_write(yr0, yq0, yn0, ys0, y);
        v0.write(in_valid.read());
      }
      wait();
    }
  }

  // the last stage's steps straight into the output registers
  void last() {
    out_valid.write(false);
    n_z.write(0);
    n_y.write(0);
    wait();
    while (true) {
      if (en.read()) {
        dp::DivState z, y;
        div_state_read(zr1, zq1, zn1, zs1, z);
        div_state_read(yr1, yq1, yn1, ys1, y);
        const uint64_t d = d1.read();
        dp::div_stage<K>(d, z);
        dp::div_stage<K>(d, y);
        n_z.write(dp::div_result<dp::DIV_Q>(z));
        n_y.write(dp::div_result<dp::DIV_Q>(y));
        out_valid.write(v1.read());
      }
      wait();
    }
  }

 private:
  PTP_DIV_WIRES(0);  // after the prep
  PTP_DIV_WIRES(1);  // after the chain of the STAGES - 1 middle stages
  DivChain<K, STAGES - 1> mid{"mid"};
};

}  // namespace ptp::hw

#undef PTP_DIV_WIRES
#undef PTP_DIV_FEED
#undef PTP_DIV_DRIVE

#pragma once
// Fig. 3 block 5, the frame-buffer write block, with the internal RAM (fb_ram.hpp), shared by
// the K special processors of a top.
//
// RAM: FB_BANKS banks interleaved 2 x 2 in screen space (fb_ram.hpp), each an FbBank
// (fb_bank_ram.hpp): the bank's memory macro (a simple dual-port RAM, an ICSC black box, not flip-flops)
// behind a read-modify-write port taking one operation per clock: a depth write keeps the smaller
// stored word, i.e. the smaller key dp::fb_key(t, code) (the min-key rule of docs/conventions.md, so
// the result does not depend on arrival order or on K); a read-and-clear gives the word to the
// read-back and leaves it empty. Writes from all units' lanes compete for the banks; each clock every
// bank takes at most one, the unit order rotating each clock; what is left waits (the unit's input
// stalls). An operation issued at a clock has its result three clocks later (the bank's port samples
// it, the macro reads, the port compares; its two-entry bypass covers the writes still in flight), so
// the read-back keeps up to RB_SLOTS beats in flight or waiting in a small queue, one beat a clock.
//
// Tiling: the RAM holds FB_CAPACITY_SAMPLES; a frame of more samples is rendered in passes over
// the stream, each pass owning a band of tile_rows whole rows, [base, base + tile) in sample
// addresses, and dropping the others. A pass ends when every unit's end-of-pass marker has arrived
// and no write is pending; then the tile is read back to the host one 2 x 2 block (a word of each
// bank) per clock, each word cleared as it is read (so
// the RAM is empty for the next pass and the next frame), and the stream is replayed for the next
// tile (pass_done). After the last tile frame_done rises. The power-on contents are empty (the RAM's
// initial value, like an FPGA block RAM's); cfg.clear_first sweeps it empty first instead.
//
// What synthesis gets (issue 14, docs/hw.md findings I7, I14): no array ICSC would write as an
// unpacked array port or copy whole (`x_next = x;`, which Yosys 0.55 rejects). KMAX, the most units
// the writer serves, is a template parameter: with KMAX = 1 (scripts/synth/blocks.cpp) the unit
// ports and per-unit registers are plain members (UnitPorts<P, KMAX>; unit_get/unit_set on x_ and
// xk_[KMAX]: channels.hpp), with KMAX = 2 (fb_writer_k2, top_k2) two of each, named (unit 1's with a
// 1: in_valid1, pend1_; FbWriterPorts<LANES, 2>), with KMAX > 2 (Top in the cycle model, K set at
// elaboration) arrays and sc_vectors as before. The banks' operation
// signals are named per bank (b0_op_v ... b3_op_key), the read-back queue is four records
// (rbq0_ ... rbq3_), the dirty flags one FB_DIRTY_TILES-bit vector (sc_biguint: a packed vector),
// op_q_ a bit mask; the trace registers r_we, r_word, r_data are the simulation's.
#include <ostream>
#include <string>

#include <systemc>

#include "hw/modules/channels.hpp"
#include "hw/modules/fb_bank_ram.hpp"
#include "hw/modules/fb_ram.hpp"

namespace ptp::hw {

// The writer's status registers as one flat record (the `counts` port, written every clock): a
// synthesizer keeps a register only when a port reads it, and the host reads these (the RTL in
// --model rtl, models/rtl). in and idle are act.in and act.idle (act.out is writes; the writer has no
// stall), phase and pass the trace's r_phase and r_pass.
struct FbCounts {
  uint64_t writes = 0, replaced = 0, dropped_tile = 0, combined = 0, conflict_cycles = 0;
  uint64_t cycles_clear = 0, cycles_stream = 0, cycles_readback = 0, beats = 0, tiles_skipped = 0;
  uint64_t in = 0, idle = 0;
  uint32_t phase = 0, pass = 0;
};
inline bool operator==(const FbCounts& a, const FbCounts& b) {
  return a.writes == b.writes && a.replaced == b.replaced && a.dropped_tile == b.dropped_tile &&
         a.combined == b.combined && a.conflict_cycles == b.conflict_cycles && a.cycles_clear == b.cycles_clear &&
         a.cycles_stream == b.cycles_stream && a.cycles_readback == b.cycles_readback && a.beats == b.beats &&
         a.tiles_skipped == b.tiles_skipped && a.in == b.in && a.idle == b.idle && a.phase == b.phase &&
         a.pass == b.pass;
}
inline std::ostream& operator<<(std::ostream& o, const FbCounts& x) {
  return o << "FbCounts{" << x.writes << " " << x.phase << "}";
}
inline void sc_trace(sc_core::sc_trace_file* tf, const FbCounts& x, const std::string& n) {
  sc_core::sc_trace(tf, x.writes, n + ".writes");
}

// The writer's unit inputs: KMAX = 1 plain ports, KMAX > 2 sc_vectors (UnitPorts), KMAX = 2 two
// named ports each (unit 0's the plain name, unit 1's with a 1), as the dispatcher's (dispatch.hpp:
// an sc_vector port is an unpacked array port to ICSC, which Yosys 0.55 does not read, I7). The
// process reaches unit u's through these functions; elaboration binds in_valid_at(u) ...
template <int LANES, int KMAX>
struct FbWriterPorts : sc_core::sc_module {
  UnitPorts<sc_core::sc_in<bool>, KMAX> in_valid;  // (KMAX = 1: plain ports)
  UnitPorts<sc_core::sc_in<WBundle<LANES>>, KMAX> in_data;
  UnitPorts<sc_core::sc_out<bool>, KMAX> in_ready;
  FbWriterPorts(sc_core::sc_module_name n, int units)
      : sc_core::sc_module(n), in_valid("in_valid"), in_data("in_data"), in_ready("in_ready") {
    if constexpr (KMAX > 1) {
      in_valid.init(units);
      in_data.init(units);
      in_ready.init(units);
    }
  }
  sc_core::sc_in<bool>& in_valid_at(int u) { return lane_port(in_valid, u); }
  sc_core::sc_in<WBundle<LANES>>& in_data_at(int u) { return lane_port(in_data, u); }
  sc_core::sc_out<bool>& in_ready_at(int u) { return lane_port(in_ready, u); }
  void read_valid(int u, bool& x) { lane_read(in_valid, u, x); }
  void read_data(int u, WBundle<LANES>& x) { lane_read(in_data, u, x); }
  void write_ready(int u, bool x) { lane_write(in_ready, u, x); }
};
template <int LANES>
struct FbWriterPorts<LANES, 2> : sc_core::sc_module {
  sc_core::sc_in<bool> in_valid, in_valid1;
  sc_core::sc_in<WBundle<LANES>> in_data, in_data1;
  sc_core::sc_out<bool> in_ready, in_ready1;
  FbWriterPorts(sc_core::sc_module_name n, int units)
      : sc_core::sc_module(n), in_valid("in_valid"), in_valid1("in_valid1"), in_data("in_data"),
        in_data1("in_data1"), in_ready("in_ready"), in_ready1("in_ready1") {}
  sc_core::sc_in<bool>& in_valid_at(int u) { return u == 0 ? in_valid : in_valid1; }
  sc_core::sc_in<WBundle<LANES>>& in_data_at(int u) { return u == 0 ? in_data : in_data1; }
  sc_core::sc_out<bool>& in_ready_at(int u) { return u == 0 ? in_ready : in_ready1; }
  void read_valid(int u, bool& x) {
    if (u == 0) {
      x = in_valid.read();
    } else {
      x = in_valid1.read();
    }
  }
  void read_data(int u, WBundle<LANES>& x) {
    if (u == 0) {
      x = in_data.read();
    } else {
      x = in_data1.read();
    }
  }
  void write_ready(int u, bool x) {
    if (u == 0) {
      in_ready.write(x);
    } else {
      in_ready1.write(x);
    }
  }
};

template <int LANES, int KMAX = MAX_UNITS>
struct FbWriter : FbWriterPorts<LANES, KMAX> {
  static_assert(KMAX >= 1 && KMAX <= MAX_UNITS, "1 to MAX_UNITS units");
  sc_core::sc_in<bool> clk;
  sc_core::sc_in<bool> rst;
  sc_core::sc_in<FrameCfg> cfg;

  sc_core::sc_out<bool> rb_valid;  // read-back to the host
  sc_core::sc_out<ReadbackBeat> rb_data;
  sc_core::sc_in<bool> rb_ready;

  sc_core::sc_out<bool> count_en;    // high during the first pass: the units count only then
  sc_core::sc_out<bool> pass_done;   // one-clock pulse: replay the stream for the next tile
  sc_core::sc_out<bool> frame_done;
  sc_core::sc_out<FbCounts> counts;  // the status registers below, as the host reads them

  enum Phase { CLEAR = 0, STREAM = 1, READBACK = 2, DONE = 3 };
  static constexpr uint32_t RB_SLOTS = 4;  // read-back beats in the banks' pipelines or queued (3 + 1: one a clock)

  // the four banks (memory macro + read-modify-write port) and their operation / result signals
  // (the operations the process writes are named per bank: an sc_vector of signals written by a
  // thread is a register array ICSC copies whole, I14; the results, written by the banks, are read only)
  sc_core::sc_vector<FbBank<FB_BANK_WORD_BITS>> bank;
  static_assert(FB_BANKS == 4, "the banks' operation signals are b0_ .. b3_");
  sc_core::sc_signal<bool> b0_op_v{"b0_op_v"}, b1_op_v{"b1_op_v"}, b2_op_v{"b2_op_v"}, b3_op_v{"b3_op_v"};
  sc_core::sc_signal<bool> b0_op_clear{"b0_op_clear"}, b1_op_clear{"b1_op_clear"}, b2_op_clear{"b2_op_clear"},
      b3_op_clear{"b3_op_clear"};
  sc_core::sc_signal<uint32_t> b0_op_word{"b0_op_word"}, b1_op_word{"b1_op_word"}, b2_op_word{"b2_op_word"},
      b3_op_word{"b3_op_word"};
  sc_core::sc_signal<uint64_t> b0_op_key{"b0_op_key"}, b1_op_key{"b1_op_key"}, b2_op_key{"b2_op_key"},
      b3_op_key{"b3_op_key"};
  sc_core::sc_vector<sc_core::sc_signal<bool>> b_rd_v, b_repl;
  sc_core::sc_vector<sc_core::sc_signal<uint64_t>> b_rd_data;

  // status registers
  uint64_t writes = 0;          // read-modify-writes performed
  uint64_t replaced = 0;        // ... that stored a nearer key
  uint64_t dropped_tile = 0;    // writes outside the pass's tile
  uint64_t combined = 0;        // writes folded into another lane's write to the same sample
  uint64_t conflict_cycles = 0; // cycles a write waited for its bank
#ifndef __SC_TOOL__
  uint64_t bank_writes[FB_BANKS] = {};  // (the simulation's: ICSC drops a counter no port reads)
#endif
  uint64_t cycles_clear = 0, cycles_stream = 0, cycles_readback = 0;
  uint64_t beats = 0;
  uint64_t tiles_skipped = 0;   // clean runs of FB_DIRTY_WORDS words the read-back passed over in a clock
  StageActivity act;
  // registers exposed to the trace
  int r_phase = CLEAR;
  uint32_t r_pass = 0;
#ifndef __SC_TOOL__
  bool r_we[FB_BANKS] = {};  // (the simulation's: the banks' op_v, op_word, op_key show the same)
  uint32_t r_word[FB_BANKS] = {};
  uint64_t r_data[FB_BANKS] = {};
#endif

  SC_HAS_PROCESS(FbWriter);
  FbWriter(sc_core::sc_module_name n, int units)
      : FbWriterPorts<LANES, KMAX>(n, units), bank("bank", FB_BANKS), b_rd_v("b_rd_v", FB_BANKS), b_repl("b_repl", FB_BANKS),
        b_rd_data("b_rd_data", FB_BANKS), units_(units) {
    check_units("FbWriter", "writer", units, KMAX);
    sc_core::sc_signal<bool>* op_v[FB_BANKS] = {&b0_op_v, &b1_op_v, &b2_op_v, &b3_op_v};
    sc_core::sc_signal<bool>* op_clear[FB_BANKS] = {&b0_op_clear, &b1_op_clear, &b2_op_clear, &b3_op_clear};
    sc_core::sc_signal<uint32_t>* op_word[FB_BANKS] = {&b0_op_word, &b1_op_word, &b2_op_word, &b3_op_word};
    sc_core::sc_signal<uint64_t>* op_key[FB_BANKS] = {&b0_op_key, &b1_op_key, &b2_op_key, &b3_op_key};
    for (int b = 0; b < FB_BANKS; ++b) {  // (the macros' power-on contents are empty)
      bank[b].clk(clk);
      bank[b].rst(rst);
      bank[b].op_v(*op_v[b]);
      bank[b].op_clear(*op_clear[b]);
      bank[b].op_word(*op_word[b]);
      bank[b].op_key(*op_key[b]);
      bank[b].rd_v(b_rd_v[b]);
      bank[b].repl(b_repl[b]);
      bank[b].rd_data(b_rd_data[b]);
    }
    SC_CTHREAD(run, clk.pos());
    this->reset_signal_is(rst, true);
  }

#ifndef __SC_TOOL__
  // Host back door for testbenches (not used by the model's own read-back path).
  uint64_t peek(uint32_t b, uint32_t word) const { return bank[b].ram.peek(word); }
#endif

 private:
  const int units_;
  // per-unit input registers (unit u's lane q at u * LANES + q): the scalar x_ at KMAX = LANES = 1,
  // else the array xk_ (both declared, the process touches its form's: unit_get, channels.hpp)
  static constexpr int NL = KMAX * LANES;
  // (and x1_ beside x_ at two: unit 1's, or lane 1's; unit_get, channels.hpp)
  uint32_t pend_ = 0, pend1_ = 0, pendk_[KMAX] = {};
  uint32_t bank_ = 0, bank1_ = 0, bankk_[NL] = {};
  uint32_t word_ = 0, word1_ = 0, wordk_[NL] = {};
  uint64_t key_ = 0, key1_ = 0, keyk_[NL] = {};
  bool rdy_ = false, rdy1_ = false, rdyk_[KMAX] = {};
  // a write touched this run of words since the last read-back: FB_DIRTY_TILES flags, one packed
  // vector (a member array would be a register array ICSC copies whole, I14)
  sc_dt::sc_biguint<FB_DIRTY_TILES> dirty_;
  bool rdy_q_ = false, rdy_q1_ = false, rdy_qk_[KMAX] = {};
  uint32_t op_q_ = 0;  // what b0_op_v .. b3_op_v hold, bit b
  // the read-back queue: a slot is taken when its beat's reads are issued (its address), filled when
  // the banks answer (in order; its words), freed when the beat goes out
  static_assert(RB_SLOTS == 4, "the read-back queue's slots are rbq0_ .. rbq3_");
  ReadbackBeat rbq0_, rbq1_, rbq2_, rbq3_;
  FrameCfg cfg_;

  // one operation on bank b this clock (op_v is written on a change, the rest only with an
  // operation); bit b of `we` marks it
  void issue(uint32_t b, bool clear, uint32_t word, uint64_t key, uint32_t& we) {
    if (b == 0) {
      b0_op_clear.write(clear);
      b0_op_word.write(word);
      b0_op_key.write(key);
    } else if (b == 1) {
      b1_op_clear.write(clear);
      b1_op_word.write(word);
      b1_op_key.write(key);
    } else if (b == 2) {
      b2_op_clear.write(clear);
      b2_op_word.write(word);
      b2_op_key.write(key);
    } else {
      b3_op_clear.write(clear);
      b3_op_word.write(word);
      b3_op_key.write(key);
    }
    we |= 1u << b;
#ifndef __SC_TOOL__
    r_word[b] = word;
    r_data[b] = key;
#endif
  }
  // bank b's op_v follows bit b of `we` (written on a change: op_q_ holds what it is)
  void op_v_follow(sc_core::sc_signal<bool>& op_v, uint32_t b, uint32_t we) {
    const bool v = ((we >> b) & 1u) != 0;
    if (v != (((op_q_ >> b) & 1u) != 0)) op_v.write(v);
  }
  void set_words(ReadbackBeat& s, uint64_t d0, uint64_t d1, uint64_t d2, uint64_t d3) {
    s.w0 = d0;
    s.w1 = d1;
    s.w2 = d2;
    s.w3 = d3;
  }

  // The reset section's per-unit registers, by name (not through lane_set: ICSC writes an assignment
  // through a reference parameter in a reset section as a blocking one, which Verilator rejects
  // beside the register's non-blocking ones, BLKANDNBLK). One unit, the synthesised form:
  template <int N = KMAX>
  std::enable_if_t<N == 1> reset_units(bool ready) {
    pend_ = 0;
    rdy_ = ready;
    rdy_q_ = ready;
    this->in_ready.write(ready);
  }
  template <int N = KMAX>
  std::enable_if_t<N == 2> reset_units(bool ready) {  // (two units, the synthesised K = 2 form)
    pend_ = 0;
    pend1_ = 0;
    rdy_ = ready;
    rdy1_ = ready;
    rdy_q_ = ready;
    rdy_q1_ = ready;
    this->in_ready.write(ready);
    this->in_ready1.write(ready);
  }
  template <int N = KMAX>
  std::enable_if_t<(N > 2)> reset_units(bool ready) {
    for (int u = 0; u < KMAX; ++u) {  // (a static bound: Verilator unrolls it)
      pendk_[u] = 0;
      if (u < units_) {
        rdyk_[u] = ready;
        this->in_ready[u].write(ready);
        rdy_qk_[u] = ready;
      }
    }
  }

  void set_ready(bool v) {
    for (int u = 0; u < KMAX; ++u) {  // (no break or continue in a loop: Yosys 0.55 reads neither)
      if (u < units_) unit_set(rdy_, rdy1_, rdyk_, u, v);
    }
  }

 public:
  void run() {
    int phase = STREAM;
    uint32_t pass = 0, base = 0, row0 = 0, w = 0, eop_seen = 0, rr = 0;
    uint32_t rb_r = 0, rb_c = 0;  // the read-back's 2 x 2 block: row pair and column pair
    bool rb_v = false;
    uint32_t rbq_take = 0, rbq_fill = 0, rbq_out = 0, rbq_used = 0, rbq_ready = 0;  // the queue's pointers and counts
    const uint32_t all_units = units_ >= 32 ? ~0u : ((1u << units_) - 1);
    writes = 0;
    replaced = 0;
    dropped_tile = 0;
    conflict_cycles = 0;
    combined = 0;
#ifndef __SC_TOOL__
    for (int b = 0; b < FB_BANKS; ++b) bank_writes[b] = 0;  // (a status counter no port reads: the simulation's)
#endif
    b0_op_v.write(false);
    b1_op_v.write(false);
    b2_op_v.write(false);
    b3_op_v.write(false);
    b0_op_clear.write(false);
    b1_op_clear.write(false);
    b2_op_clear.write(false);
    b3_op_clear.write(false);
    b0_op_word.write(0);
    b1_op_word.write(0);
    b2_op_word.write(0);
    b3_op_word.write(0);
    b0_op_key.write(0);
    b1_op_key.write(0);
    b2_op_key.write(0);
    b3_op_key.write(0);
    op_q_ = 0;
#ifndef __SC_TOOL__
    for (int b = 0; b < FB_BANKS; ++b) {
      r_we[b] = false;
      r_word[b] = 0;
      r_data[b] = 0;
    }
#endif
    cycles_clear = 0;
    cycles_stream = 0;
    cycles_readback = 0;
    beats = 0;
    tiles_skipped = 0;
    dirty_ = 0;  // reset: the RAM is empty
    act.clear();
    const FrameCfg c0 = cfg.read();  // the frame registers are stable from reset to frame_done
    cfg_ = c0;
    const bool stream0 = !c0.clear_first;  // (a local: the reset section reads no register)
    phase = stream0 ? STREAM : CLEAR;
    reset_units(stream0);
    bool rb_q = false, pulse_q = false;  // what the output signals hold (written only on a change)
    rb_valid.write(false);
    count_en.write(true);
    pass_done.write(false);
    frame_done.write(false);
    r_phase = stream0 ? STREAM : CLEAR;
    r_pass = 0;
    FbCounts k0;  // (all zero but the phase; not from the registers just reset: ICSC's I12)
    k0.phase = uint32_t(stream0 ? STREAM : CLEAR);
    counts.write(k0);
    this->wait();
    while (true) {
      const FrameCfg& c = cfg_;
      bool pulse = false;
      uint32_t we = 0;  // the banks given an operation this clock (bit b)
      for (int b = 0; b < FB_BANKS; ++b) {
        if (b_repl[b].read()) ++replaced;  // a depth write of three clocks ago stored its key
      }
      if (phase == CLEAR) {
        ++cycles_clear;
        for (int b = 0; b < FB_BANKS; ++b) issue(uint32_t(b), true, w, 0, we);  // read-and-clear, the word unused
        ++w;
        if (w >= (c.tile_rows >> 1) * (c.ws >> 1)) {
          w = 0;
          phase = STREAM;
          set_ready(true);
        }
      } else if (phase == STREAM) {
        ++cycles_stream;
        bool any_in = false;
        // take the bundles offered to ready inputs
        for (int u = 0; u < KMAX; ++u) {
          bool rdy = false, v = false;
          if (u < units_) {
            unit_get(rdy_, rdy1_, rdyk_, u, rdy);
            this->read_valid(u, v);
          }
          if (rdy && v) {
            WBundle<LANES> x;  // (a copy: ICSC finds no record for a member call through a reference to a read)
            this->read_data(u, x);
            any_in = true;
            ++act.in;
            if (x.eop) eop_seen |= 1u << u;
            for (int q = 0; q < LANES; ++q) {
              if ((x.mask >> q) & 1u) {
                if (x.addr(q) - base < c.tile_samples) {
                  // write combining: a lane to the sample of an earlier lane of the bundle folds
                  // into it (the smaller key; the rule is a minimum)
                  bool merged = false;
                  uint32_t pend = 0;
                  unit_get(pend_, pend1_, pendk_, u, pend);
                  for (int p = 0; p < LANES; ++p) {
                    if (p < q && !merged && ((pend >> p) & 1u) && x.addr(p) == x.addr(q)) {
                      const uint64_t k = fb_pack(x.key(q));
                      uint64_t kp = 0;
                      unit_get(key_, key1_, keyk_, u * LANES + p, kp);
                      if (k < kp) unit_set(key_, key1_, keyk_, u * LANES + p, k);
                      merged = true;
                    }
                  }
                  if (merged) {
                    ++combined;
                  } else {
                    uint32_t pb = 0, pw = 0;  // (locals: ICSC takes no reference to a variable-index element)
                    fb_place(x.addr(q) - base, c.ws, c.ws_magic, pb, pw);
                    unit_set(bank_, bank1_, bankk_, u * LANES + q, pb);
                    unit_set(word_, word1_, wordk_, u * LANES + q, pw);
                    const uint32_t run = pw >> FB_DIRTY_SHIFT;
                    dirty_[int(run)] = true;
                    const uint64_t k = fb_pack(x.key(q));
                    unit_set(key_, key1_, keyk_, u * LANES + q, k);
                    unit_set(pend_, pend1_, pendk_, u, pend | (1u << q));
                  }
                } else {
                  ++dropped_tile;
                }
              }
            }
          }
        }
        // serve the pending writes, one per bank, starting at unit rr
        uint32_t used = 0, left = 0, pending = 0;
        for (int u = 0; u < KMAX; ++u) {
          uint32_t pend = 0;
          if (u < units_) unit_get(pend_, pend1_, pendk_, u, pend);
          pending |= pend;
        }
        const bool any_pend = pending != 0;
        for (int i = 0; i < KMAX; ++i) {
          int u = int(rr) + i;
          if (u >= units_) u -= units_;
          uint32_t pend = 0;
          if (any_pend && i < units_) unit_get(pend_, pend1_, pendk_, u, pend);
          for (int q = 0; q < LANES; ++q) {  // (a unit with nothing pending: pend = 0)
            if ((pend >> q) & 1u) {
              uint32_t bank = 0, word = 0;
              uint64_t key = 0;
              unit_get(bank_, bank1_, bankk_, u * LANES + q, bank);
              unit_get(word_, word1_, wordk_, u * LANES + q, word);
              unit_get(key_, key1_, keyk_, u * LANES + q, key);
              if (!((used >> bank) & 1u)) {
                issue(bank, false, word, key, we);
                ++writes;
                ++act.out;
#ifndef __SC_TOOL__
                ++bank_writes[bank];
#endif
                used |= 1u << bank;
                pend &= ~(1u << q);
              }
            }
          }
          if (any_pend && i < units_) unit_set(pend_, pend1_, pendk_, u, pend);
          left |= pend;
        }
        if (left) ++conflict_cycles;
        if (!any_in && !any_pend) ++act.idle;
        ++rr;
        if (int(rr) >= units_) rr = 0;
        for (int u = 0; u < KMAX; ++u) {
          if (u < units_) {
            uint32_t pend = 0;
            unit_get(pend_, pend1_, pendk_, u, pend);
            unit_set(rdy_, rdy1_, rdyk_, u, pend == 0 && !((eop_seen >> u) & 1u));
          }
        }
        if (eop_seen == all_units && left == 0) {
          phase = READBACK;
          w = 0;
          rb_r = 0;
          rb_c = 0;
          set_ready(false);
        }
      } else if (phase == READBACK) {
        ++cycles_readback;
        if (rb_v && rb_ready.read()) {
          rb_v = false;
          ++beats;
        }
        if (b_rd_v[0].read()) {  // the banks answer a beat's reads (all four in step), in issue order
          const uint64_t d0 = b_rd_data[0].read(), d1 = b_rd_data[1].read(), d2 = b_rd_data[2].read(),
                         d3 = b_rd_data[3].read();
          if (rbq_fill == 0) {
            set_words(rbq0_, d0, d1, d2, d3);
          } else if (rbq_fill == 1) {
            set_words(rbq1_, d0, d1, d2, d3);
          } else if (rbq_fill == 2) {
            set_words(rbq2_, d0, d1, d2, d3);
          } else {
            set_words(rbq3_, d0, d1, d2, d3);
          }
          rbq_fill = rbq_fill + 1 == RB_SLOTS ? 0 : rbq_fill + 1;
          ++rbq_ready;
        }
        if (!rb_v && rbq_ready != 0) {
          ReadbackBeat beat;  // (scalar fields: I7)
          if (rbq_out == 0) {
            beat = rbq0_;
          } else if (rbq_out == 1) {
            beat = rbq1_;
          } else if (rbq_out == 2) {
            beat = rbq2_;
          } else {
            beat = rbq3_;
          }
          rb_data.write(beat);
          rb_v = true;
          rbq_out = rbq_out + 1 == RB_SLOTS ? 0 : rbq_out + 1;
          --rbq_ready;
          --rbq_used;
        }
        const uint32_t rows_left = c.hs - row0;
        const uint32_t rows = rows_left < c.tile_rows ? rows_left : c.tile_rows;
        const uint32_t n_beats = (rows >> 1) * (c.ws >> 1);
        const uint32_t run = w >> FB_DIRTY_SHIFT;
        const bool run_dirty = dirty_[int(run & (FB_DIRTY_TILES - 1))] != 0;
        if (w < n_beats && !c.read_all && !run_dirty) {
          // an untouched run: still empty, nothing to read or clear; the next run's first word
          w = (w | (FB_DIRTY_WORDS - 1)) + 1;
          ++tiles_skipped;
        } else if (w < n_beats) {
          if (rbq_used < RB_SLOTS) {  // read and clear word w of every bank
            rb_r = uint32_t((uint64_t(w) * c.ws2_magic) >> FB_DIV_SHIFT);  // the row pair: w / (ws / 2)
            rb_c = w - rb_r * (c.ws >> 1);
            const uint32_t a = base + (2 * rb_r) * c.ws + 2 * rb_c;
            if (rbq_take == 0) {
              rbq0_.addr = a;
            } else if (rbq_take == 1) {
              rbq1_.addr = a;
            } else if (rbq_take == 2) {
              rbq2_.addr = a;
            } else {
              rbq3_.addr = a;
            }
            rbq_take = rbq_take + 1 == RB_SLOTS ? 0 : rbq_take + 1;
            ++rbq_used;
            for (int b = 0; b < FB_BANKS; ++b) issue(uint32_t(b), true, w, 0, we);
            ++w;
          }
        } else if (rbq_used == 0 && !rb_v) {
          ++pass;
          w = 0;
          rb_r = 0;
          rb_c = 0;
          dirty_ = 0;  // all read back: empty
          if (pass < c.passes) {
            base += c.tile_samples;
            row0 += c.tile_rows;
            eop_seen = 0;
            pulse = true;
            phase = STREAM;
            set_ready(true);
            count_en.write(false);
          } else {
            phase = DONE;
            frame_done.write(true);
          }
        }
      }
      r_phase = phase;
      r_pass = pass;
      for (int u = 0; u < KMAX; ++u) {
        bool rdy = false, rq = false;
        if (u < units_) {
          unit_get(rdy_, rdy1_, rdyk_, u, rdy);
          unit_get(rdy_q_, rdy_q1_, rdy_qk_, u, rq);
        }
        if (rdy != rq) {  // (write_on_change, inline: ICSC takes no reference to a variable-index element)
          this->write_ready(u, rdy);
          unit_set(rdy_q_, rdy_q1_, rdy_qk_, u, rdy);
        }
      }
      op_v_follow(b0_op_v, 0, we);
      op_v_follow(b1_op_v, 1, we);
      op_v_follow(b2_op_v, 2, we);
      op_v_follow(b3_op_v, 3, we);
      op_q_ = we;
#ifndef __SC_TOOL__
      for (int b = 0; b < FB_BANKS; ++b) r_we[b] = ((we >> b) & 1u) != 0;
#endif
      write_on_change(rb_valid, rb_v, rb_q);
      write_on_change(pass_done, pulse, pulse_q);
      FbCounts k;
      k.writes = writes;
      k.replaced = replaced;
      k.dropped_tile = dropped_tile;
      k.combined = combined;
      k.conflict_cycles = conflict_cycles;
      k.cycles_clear = cycles_clear;
      k.cycles_stream = cycles_stream;
      k.cycles_readback = cycles_readback;
      k.beats = beats;
      k.tiles_skipped = tiles_skipped;
      k.in = act.in;
      k.idle = act.idle;
      k.phase = uint32_t(phase);
      k.pass = pass;
      counts.write(k);
      this->wait();
    }
  }
};

}  // namespace ptp::hw

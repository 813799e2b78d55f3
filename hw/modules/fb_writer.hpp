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
#include <systemc>

#include "hw/modules/channels.hpp"
#include "hw/modules/fb_bank_ram.hpp"
#include "hw/modules/fb_ram.hpp"

namespace ptp::hw {

template <int LANES>
struct FbWriter : sc_core::sc_module {
  sc_core::sc_in<bool> clk;
  sc_core::sc_in<bool> rst;
  sc_core::sc_in<FrameCfg> cfg;

  sc_core::sc_vector<sc_core::sc_in<bool>> in_valid;
  sc_core::sc_vector<sc_core::sc_in<WBundle<LANES>>> in_data;
  sc_core::sc_vector<sc_core::sc_out<bool>> in_ready;

  sc_core::sc_out<bool> rb_valid;  // read-back to the host
  sc_core::sc_out<ReadbackBeat> rb_data;
  sc_core::sc_in<bool> rb_ready;

  sc_core::sc_out<bool> count_en;    // high during the first pass: the units count only then
  sc_core::sc_out<bool> pass_done;   // one-clock pulse: replay the stream for the next tile
  sc_core::sc_out<bool> frame_done;

  enum Phase { CLEAR = 0, STREAM = 1, READBACK = 2, DONE = 3 };
  static constexpr uint32_t RB_SLOTS = 4;  // read-back beats in the banks' pipelines or queued (3 + 1: one a clock)

  // the four banks (memory macro + read-modify-write port) and their operation / result signals
  sc_core::sc_vector<FbBank<FB_BANK_WORD_BITS>> bank;
  sc_core::sc_vector<sc_core::sc_signal<bool>> b_op_v, b_op_clear, b_rd_v, b_repl;
  sc_core::sc_vector<sc_core::sc_signal<uint32_t>> b_op_word;
  sc_core::sc_vector<sc_core::sc_signal<uint64_t>> b_op_key, b_rd_data;

  // status registers
  uint64_t writes = 0;          // read-modify-writes performed
  uint64_t replaced = 0;        // ... that stored a nearer key
  uint64_t dropped_tile = 0;    // writes outside the pass's tile
  uint64_t combined = 0;        // writes folded into another lane's write to the same sample
  uint64_t conflict_cycles = 0; // cycles a write waited for its bank
  uint64_t bank_writes[FB_BANKS] = {};
  uint64_t cycles_clear = 0, cycles_stream = 0, cycles_readback = 0;
  uint64_t beats = 0;
  uint64_t tiles_skipped = 0;   // clean runs of FB_DIRTY_WORDS words the read-back passed over in a clock
  StageActivity act;
  // registers exposed to the trace
  int r_phase = CLEAR;
  uint32_t r_pass = 0;
  bool r_we[FB_BANKS] = {};
  uint32_t r_word[FB_BANKS] = {};
  uint64_t r_data[FB_BANKS] = {};

  SC_HAS_PROCESS(FbWriter);
  FbWriter(sc_core::sc_module_name n, int units)
      : sc_core::sc_module(n), in_valid("in_valid", units), in_data("in_data", units), in_ready("in_ready", units),
        bank("bank", FB_BANKS), b_op_v("b_op_v", FB_BANKS), b_op_clear("b_op_clear", FB_BANKS),
        b_rd_v("b_rd_v", FB_BANKS), b_repl("b_repl", FB_BANKS), b_op_word("b_op_word", FB_BANKS),
        b_op_key("b_op_key", FB_BANKS), b_rd_data("b_rd_data", FB_BANKS), units_(units) {
    for (int b = 0; b < FB_BANKS; ++b) {  // (the macros' power-on contents are empty)
      bank[b].clk(clk);
      bank[b].rst(rst);
      bank[b].op_v(b_op_v[b]);
      bank[b].op_clear(b_op_clear[b]);
      bank[b].op_word(b_op_word[b]);
      bank[b].op_key(b_op_key[b]);
      bank[b].rd_v(b_rd_v[b]);
      bank[b].repl(b_repl[b]);
      bank[b].rd_data(b_rd_data[b]);
    }
    SC_CTHREAD(run, clk.pos());
    reset_signal_is(rst, true);
  }

#ifndef __SC_TOOL__
  // Host back door for testbenches (not used by the model's own read-back path).
  uint64_t peek(uint32_t b, uint32_t word) const { return bank[b].ram.peek(word); }
#endif

 private:
  const int units_;
  // per-unit input registers
  uint32_t pend_[MAX_UNITS] = {};
  uint32_t bank_[MAX_UNITS][LANES] = {};
  uint32_t word_[MAX_UNITS][LANES] = {};
  uint64_t key_[MAX_UNITS][LANES] = {};
  bool rdy_[MAX_UNITS] = {};
  // a write touched this run of words since the last read-back: FB_DIRTY_TILES flags packed 64 to a
  // word (a reset or clear loop of 64, which Verilator unrolls; of 4,096 single flags it does not)
  static constexpr uint32_t DIRTY_WORDS = FB_DIRTY_TILES / 64;
  uint64_t dirty_[DIRTY_WORDS];
  bool rdy_q_[MAX_UNITS] = {};
  bool op_q_[FB_BANKS] = {};  // what b_op_v holds
  // the read-back queue: a slot is taken when its beat's reads are issued, filled when the banks
  // answer (in order), freed when the beat goes out
  uint32_t rbq_addr_[RB_SLOTS] = {};
  uint64_t rbq_word_[RB_SLOTS][FB_BANKS] = {};
  FrameCfg cfg_;

  // one operation on bank b this clock (op_v is written on a change, the rest only with an operation)
  void issue(int b, bool clear, uint32_t word, uint64_t key) {
    b_op_clear[b].write(clear);
    b_op_word[b].write(word);
    b_op_key[b].write(key);
    r_we[b] = true;
    r_word[b] = word;
    r_data[b] = key;
  }

  void set_ready(bool v) {
    for (int u = 0; u < MAX_UNITS; ++u) {
      if (u >= units_) break;
      rdy_[u] = v;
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
    for (int b = 0; b < FB_BANKS; ++b) {
      bank_writes[b] = 0;
      b_op_v[b].write(false);
      b_op_clear[b].write(false);
      b_op_word[b].write(0);
      b_op_key[b].write(0);
      op_q_[b] = false;
      r_we[b] = false;
      r_word[b] = 0;
      r_data[b] = 0;
    }
    cycles_clear = 0;
    cycles_stream = 0;
    cycles_readback = 0;
    beats = 0;
    tiles_skipped = 0;
    for (uint32_t t = 0; t < DIRTY_WORDS; ++t) dirty_[t] = 0;  // reset: the RAM is empty
    act.clear();
    for (int u = 0; u < MAX_UNITS; ++u) pend_[u] = 0;
    const FrameCfg c0 = cfg.read();  // the frame registers are stable from reset to frame_done
    cfg_ = c0;
    const bool stream0 = !c0.clear_first;  // (a local: the reset section reads no register)
    phase = stream0 ? STREAM : CLEAR;
    for (int u = 0; u < MAX_UNITS; ++u) {  // (a static bound and no break: Verilator unrolls it)
      if (u < units_) {
        rdy_[u] = stream0;
        in_ready[u].write(stream0);
        rdy_q_[u] = stream0;
      }
    }
    bool rb_q = false, pulse_q = false;  // what the output signals hold (written only on a change)
    rb_valid.write(false);
    count_en.write(true);
    pass_done.write(false);
    frame_done.write(false);
    r_phase = stream0 ? STREAM : CLEAR;
    r_pass = 0;
    wait();
    while (true) {
      const FrameCfg& c = cfg_;
      bool pulse = false;
      for (int b = 0; b < FB_BANKS; ++b) {
        r_we[b] = false;
        if (b_repl[b].read()) ++replaced;  // a depth write of three clocks ago stored its key
      }
      if (phase == CLEAR) {
        ++cycles_clear;
        for (int b = 0; b < FB_BANKS; ++b) issue(b, true, w, 0);  // read-and-clear, the word unused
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
        for (int u = 0; u < MAX_UNITS; ++u) {
          if (u >= units_) break;
          if (rdy_[u] && in_valid[u].read()) {
            const WBundle<LANES> x = in_data[u].read();  // (a copy: ICSC finds no record for a member call through a reference to a read)
            any_in = true;
            ++act.in;
            if (x.eop) eop_seen |= 1u << u;
            for (int q = 0; q < LANES; ++q) {
              if ((x.mask >> q) & 1u) {
                if (x.addr(q) - base < c.tile_samples) {
                  // write combining: a lane to the sample of an earlier lane of the bundle folds
                  // into it (the smaller key; the rule is a minimum)
                  bool merged = false;
                  for (int p = 0; p < LANES; ++p) {
                    if (p < q && !merged && ((pend_[u] >> p) & 1u) && x.addr(p) == x.addr(q)) {
                      const uint64_t k = fb_pack(x.key(q));
                      if (k < key_[u][p]) key_[u][p] = k;
                      merged = true;
                    }
                  }
                  if (merged) {
                    ++combined;
                  } else {
                    uint32_t pb = 0, pw = 0;  // (locals: ICSC takes no reference to a variable-index element)
                    fb_place(x.addr(q) - base, c.ws, c.ws_magic, pb, pw);
                    bank_[u][q] = pb;
                    word_[u][q] = pw;
                    const uint32_t run = pw >> FB_DIRTY_SHIFT;
                    dirty_[run >> 6] |= uint64_t(1) << (run & 63u);
                    key_[u][q] = fb_pack(x.key(q));
                    pend_[u] |= 1u << q;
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
        for (int u = 0; u < MAX_UNITS; ++u) {
          if (u >= units_) break;
          pending |= pend_[u];
        }
        const bool any_pend = pending != 0;
        for (int i = 0; i < MAX_UNITS; ++i) {
          if (!any_pend) break;
          if (i >= units_) break;
          int u = int(rr) + i;
          if (u >= units_) u -= units_;
          if (pend_[u] == 0) continue;
          for (int q = 0; q < LANES; ++q) {
            if ((pend_[u] >> q) & 1u) {
              const uint32_t bank = bank_[u][q];
              if (!((used >> bank) & 1u)) {
                issue(int(bank), false, word_[u][q], key_[u][q]);
                ++writes;
                ++act.out;
                ++bank_writes[bank];
                used |= 1u << bank;
                pend_[u] &= ~(1u << q);
              }
            }
          }
          left |= pend_[u];
        }
        if (left) ++conflict_cycles;
        if (!any_in && !any_pend) ++act.idle;
        ++rr;
        if (int(rr) >= units_) rr = 0;
        for (int u = 0; u < MAX_UNITS; ++u) {
          if (u >= units_) break;
          rdy_[u] = pend_[u] == 0 && !((eop_seen >> u) & 1u);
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
          for (int b = 0; b < FB_BANKS; ++b) rbq_word_[rbq_fill][b] = b_rd_data[b].read();
          rbq_fill = rbq_fill + 1 == RB_SLOTS ? 0 : rbq_fill + 1;
          ++rbq_ready;
        }
        if (!rb_v && rbq_ready != 0) {
          ReadbackBeat beat;
          beat.addr = rbq_addr_[rbq_out];
          beat.w0 = rbq_word_[rbq_out][0];  // (scalar fields: I7)
          beat.w1 = rbq_word_[rbq_out][1];
          beat.w2 = rbq_word_[rbq_out][2];
          beat.w3 = rbq_word_[rbq_out][3];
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
        const bool run_dirty = ((dirty_[(run >> 6) & (DIRTY_WORDS - 1)] >> (run & 63u)) & 1u) != 0;
        if (w < n_beats && !c.read_all && !run_dirty) {
          // an untouched run: still empty, nothing to read or clear; the next run's first word
          w = (w | (FB_DIRTY_WORDS - 1)) + 1;
          ++tiles_skipped;
        } else if (w < n_beats) {
          if (rbq_used < RB_SLOTS) {  // read and clear word w of every bank
            rb_r = uint32_t((uint64_t(w) * c.ws2_magic) >> FB_DIV_SHIFT);  // the row pair: w / (ws / 2)
            rb_c = w - rb_r * (c.ws >> 1);
            rbq_addr_[rbq_take] = base + (2 * rb_r) * c.ws + 2 * rb_c;
            rbq_take = rbq_take + 1 == RB_SLOTS ? 0 : rbq_take + 1;
            ++rbq_used;
            for (int b = 0; b < FB_BANKS; ++b) issue(b, true, w, 0);
            ++w;
          }
        } else if (rbq_used == 0 && !rb_v) {
          ++pass;
          w = 0;
          rb_r = 0;
          rb_c = 0;
          for (uint32_t t = 0; t < DIRTY_WORDS; ++t) dirty_[t] = 0;  // all read back: empty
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
      for (int u = 0; u < MAX_UNITS; ++u) {
        if (u >= units_) break;
        if (rdy_[u] != rdy_q_[u]) {  // (write_on_change, inline: ICSC takes no reference to a variable-index element)
          in_ready[u].write(rdy_[u]);
          rdy_q_[u] = rdy_[u];
        }
      }
      for (int b = 0; b < FB_BANKS; ++b) {
        if (r_we[b] != op_q_[b]) {
          b_op_v[b].write(r_we[b]);
          op_q_[b] = r_we[b];
        }
      }
      write_on_change(rb_valid, rb_v, rb_q);
      write_on_change(pass_done, pulse, pulse_q);
      wait();
    }
  }
};

}  // namespace ptp::hw

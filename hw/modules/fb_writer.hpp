#pragma once
// Fig. 3 block 5, the frame-buffer write block, with the internal RAM (fb_ram.hpp), shared by
// the K special processors of a top.
//
// RAM: FB_BANKS banks interleaved 2 x 2 in screen space (fb_ram.hpp), each a simple dual-port RAM
// doing one read-modify-write per clock: the depth compare keeps the smaller stored word, i.e. the smaller
// key dp::fb_key(t, code) (the min-key rule of docs/conventions.md, so the result does not depend
// on arrival order or on K). Writes from all units' lanes compete for the banks; each clock every
// bank takes at most one, the unit order rotating each clock; what is left waits (the unit's input
// stalls). Modelled in one clock; in RTL read and write are a clock apart with a one-entry bypass.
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
        units_(units) {
    for (uint32_t b = 0; b < FB_BANKS; ++b)
      for (uint32_t w = 0; w < FB_BANK_WORDS; ++w) ram_[b][w] = FB_WORD_EMPTY;  // power-on contents
    SC_CTHREAD(run, clk.pos());
    reset_signal_is(rst, true);
  }

  // Host back door for testbenches (not used by the model's own read-back path).
  uint64_t peek(uint32_t bank, uint32_t word) const { return ram_[bank][word]; }

 private:
  const int units_;
  uint64_t ram_[FB_BANKS][FB_BANK_WORDS];
  // per-unit input registers
  uint32_t pend_[MAX_UNITS] = {};
  uint32_t bank_[MAX_UNITS][LANES] = {};
  uint32_t word_[MAX_UNITS][LANES] = {};
  uint64_t key_[MAX_UNITS][LANES] = {};
  bool rdy_[MAX_UNITS] = {};
  bool dirty_[FB_DIRTY_TILES];  // a write touched this run of words since the last read-back
  bool rdy_q_[MAX_UNITS] = {};
  FrameCfg cfg_;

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
    const uint32_t all_units = units_ >= 32 ? ~0u : ((1u << units_) - 1);
    writes = replaced = dropped_tile = conflict_cycles = combined = 0;
    for (int b = 0; b < FB_BANKS; ++b) {
      bank_writes[b] = 0;
      r_we[b] = false;
      r_word[b] = 0;
      r_data[b] = 0;
    }
    cycles_clear = cycles_stream = cycles_readback = beats = tiles_skipped = 0;
    for (uint32_t t = 0; t < FB_DIRTY_TILES; ++t) dirty_[t] = false;  // reset: the RAM is empty
    act.clear();
    for (int u = 0; u < MAX_UNITS; ++u) pend_[u] = 0;
    cfg_ = cfg.read();  // the frame registers are stable from reset to frame_done
    phase = cfg_.clear_first ? CLEAR : STREAM;
    set_ready(phase == STREAM);
    for (int u = 0; u < MAX_UNITS; ++u) {
      if (u >= units_) break;
      in_ready[u].write(rdy_[u]);
      rdy_q_[u] = rdy_[u];
    }
    bool rb_q = false, pulse_q = false;  // what the output signals hold (written only on a change)
    rb_valid.write(false);
    count_en.write(true);
    pass_done.write(false);
    frame_done.write(false);
    r_phase = phase;
    r_pass = 0;
    wait();
    while (true) {
      const FrameCfg& c = cfg_;
      bool pulse = false;
      for (int b = 0; b < FB_BANKS; ++b) r_we[b] = false;
      if (phase == CLEAR) {
        ++cycles_clear;
        for (int b = 0; b < FB_BANKS; ++b) ram_[b][w] = FB_WORD_EMPTY;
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
            const WBundle<LANES>& x = in_data[u].read();
            any_in = true;
            ++act.in;
            if (x.eop) eop_seen |= 1u << u;
            for (int q = 0; q < LANES; ++q) {
              if ((x.mask >> q) & 1u) {
                if (x.addr[q] - base < c.tile_samples) {
                  // write combining: a lane to the sample of an earlier lane of the bundle folds
                  // into it (the smaller key; the rule is a minimum)
                  bool merged = false;
                  for (int p = 0; p < LANES; ++p) {
                    if (p < q && !merged && ((pend_[u] >> p) & 1u) && x.addr[p] == x.addr[q]) {
                      const uint64_t k = fb_pack(x.key[q]);
                      if (k < key_[u][p]) key_[u][p] = k;
                      merged = true;
                    }
                  }
                  if (merged) {
                    ++combined;
                  } else {
                    fb_place(x.addr[q] - base, c.ws, c.ws_magic, &bank_[u][q], &word_[u][q]);
                    dirty_[word_[u][q] >> FB_DIRTY_SHIFT] = true;
                    key_[u][q] = fb_pack(x.key[q]);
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
                const uint32_t word = word_[u][q];
                const uint64_t k = key_[u][q];
                if (k < ram_[bank][word]) {
                  ram_[bank][word] = k;
                  ++replaced;
                }
                ++writes;
                ++act.out;
                ++bank_writes[bank];
                r_we[bank] = true;
                r_word[bank] = word;
                r_data[bank] = k;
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
          w = rb_r = rb_c = 0;
          set_ready(false);
        }
      } else if (phase == READBACK) {
        ++cycles_readback;
        if (rb_v && rb_ready.read()) {
          rb_v = false;
          ++w;
          ++beats;
        }
        const uint32_t rows_left = c.hs - row0;
        const uint32_t rows = rows_left < c.tile_rows ? rows_left : c.tile_rows;
        const uint32_t n_beats = (rows >> 1) * (c.ws >> 1);
        if (!rb_v) {
          if (w < n_beats && !c.read_all && !dirty_[w >> FB_DIRTY_SHIFT]) {
            // an untouched run: still empty, nothing to read or clear; the next run's first word
            w = (w | (FB_DIRTY_WORDS - 1)) + 1;
            ++tiles_skipped;
          } else if (w < n_beats) {
            rb_r = uint32_t((uint64_t(w) * c.ws2_magic) >> FB_DIV_SHIFT);  // the row pair: w / (ws / 2)
            rb_c = w - rb_r * (c.ws >> 1);
            ReadbackBeat beat;
            beat.addr = base + (2 * rb_r) * c.ws + 2 * rb_c;
            for (int b = 0; b < FB_BANKS; ++b) {
              beat.word[b] = ram_[b][w];
              ram_[b][w] = FB_WORD_EMPTY;  // read and clear: the write port clears what the read port read
            }
            rb_data.write(beat);
            rb_v = true;
          } else {
            ++pass;
            w = rb_r = rb_c = 0;
            for (uint32_t t = 0; t < FB_DIRTY_TILES; ++t) dirty_[t] = false;  // all read back: empty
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
      }
      r_phase = phase;
      r_pass = pass;
      for (int u = 0; u < MAX_UNITS; ++u) {
        if (u >= units_) break;
        write_on_change(in_ready[u], rdy_[u], rdy_q_[u]);
      }
      write_on_change(rb_valid, rb_v, rb_q);
      write_on_change(pass_done, pulse, pulse_q);
      wait();
    }
  }
};

}  // namespace ptp::hw

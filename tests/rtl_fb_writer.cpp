// The generated RTL of the frame-buffer writer (hw/rtl/fb_writer.sv: FbWriter<1, 1> of
// hw/modules/fb_writer.hpp with one unit input, through ICSC, scripts/synth.sh, on its four bank
// macros' behavioural model scripts/synth/ptp_fb_bank_ram.sv) compiled by Verilator, against two
// references independent of each other:
//   - the software frame buffer: every sample the minimum of the keys written to it (the min-key rule
//     of docs/conventions.md), empty where nothing was written, as the RTL's read-back beats give it
//     (each pass's tile of rows, 2 x 2 blocks, as models/cycle/readback_sink.hpp unpacks them);
//   - the SystemC module itself (hw::FbWriter<1, 1> under Debian's SystemC, on the same inputs in
//     the same clocks): every output (in_ready, rb_valid, rb_data while valid, count_en, pass_done,
//     frame_done) equal in every clock; and the cycle model's form of it (hw::FbWriter<1>: KMAX =
//     MAX_UNITS, sc_vector unit ports and per-unit register arrays) beside it, its outputs and status
//     counters equal to the synthesised form's, so the RTL is the cycle model's writer clock for clock.
// The frame is tiled (four passes over the writes, each keeping its band of rows and dropping the
// rest), with random gaps on in_valid and stalls on rb_ready, and at full rate; with and without the
// clear sweep (clear_first) and with the read-back reading every word (read_all) or skipping the
// untouched runs.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <random>
#include <vector>

#include "Vfb_writer.h"  // before SystemC's headers: Verilator's C++ output then takes no SystemC time

#include <systemc>

#include "hw/modules/fb_writer.hpp"
#include "sc_clocked.hpp"

using namespace ptp;

namespace {

// The SystemC writer (one unit input), clocked by hand beside the Verilated one (elaborated once per process).
struct ScSide {
  sc_core::sc_signal<bool> clk{"clk"}, rst{"rst"}, rb_valid{"rb_valid"}, rb_ready{"rb_ready"},
      count_en{"count_en"}, pass_done{"pass_done"}, frame_done{"frame_done"};
  sc_core::sc_signal<hw::FrameCfg> cfg{"cfg"};
  sc_core::sc_signal<bool> in_valid{"in_valid"}, in_ready{"in_ready"};
  sc_core::sc_signal<hw::WBundle<1>> in_data{"in_data"};
  sc_core::sc_signal<hw::ReadbackBeat> rb_data{"rb_data"};
  sc_core::sc_signal<hw::FbCounts> counts{"counts"}, k_counts{"k_counts"};
  hw::FbWriter<1, 1> dut{"dut", 1};  // (one unit, as synthesised: plain unit ports)
  // the same writer in the cycle model's form (KMAX = MAX_UNITS: sc_vector unit ports and per-unit
  // register arrays, here with one unit) on the same inputs: its outputs must equal dut's
  sc_core::sc_vector<sc_core::sc_signal<bool>> k_in_ready{"k_in_ready", 1};
  sc_core::sc_signal<bool> k_rb_valid{"k_rb_valid"}, k_count_en{"k_count_en"}, k_pass_done{"k_pass_done"},
      k_frame_done{"k_frame_done"};
  sc_core::sc_signal<hw::ReadbackBeat> k_rb_data{"k_rb_data"};
  hw::FbWriter<1> dut_k{"dut_k", 1};
  ScSide() {
    dut_k.clk(clk);
    dut_k.rst(rst);
    dut_k.cfg(cfg);
    dut_k.in_valid[0](in_valid);
    dut_k.in_data[0](in_data);
    dut_k.in_ready[0](k_in_ready[0]);
    dut_k.rb_valid(k_rb_valid);
    dut_k.rb_data(k_rb_data);
    dut_k.rb_ready(rb_ready);
    dut_k.count_en(k_count_en);
    dut_k.pass_done(k_pass_done);
    dut_k.frame_done(k_frame_done);
    dut_k.counts(k_counts);
    dut.clk(clk);
    dut.rst(rst);
    dut.cfg(cfg);
    dut.in_valid(in_valid);
    dut.in_data(in_data);
    dut.in_ready(in_ready);
    dut.rb_valid(rb_valid);
    dut.rb_data(rb_data);
    dut.rb_ready(rb_ready);
    dut.count_en(count_en);
    dut.pass_done(pass_done);
    dut.frame_done(frame_done);
    dut.counts(counts);
  }
  void settle() { test::sc_settle(); }
  void edge() { test::sc_edge(clk); }
  // the two SystemC forms agree (rb_data while valid)
  bool forms_agree() const {
    return in_ready.read() == k_in_ready[0].read() && rb_valid.read() == k_rb_valid.read() &&
           (!rb_valid.read() || rb_data.read() == k_rb_data.read()) && count_en.read() == k_count_en.read() &&
           pass_done.read() == k_pass_done.read() && frame_done.read() == k_frame_done.read() &&
           counts.read() == k_counts.read();
  }
};
ScSide& sc_side() { return test::sc_side_of<ScSide>(); }

// The writer's frame registers (the others are the blocks' and do not reach it).
void set_cfg(Vfb_writer& m, const hw::FrameCfg& c) {
  m.cfg_total_samples = c.total_samples;
  m.cfg_ws = c.ws;
  m.cfg_hs = c.hs;
  m.cfg_ws_magic = c.ws_magic;
  m.cfg_ws2_magic = c.ws2_magic;
  m.cfg_tile_rows = c.tile_rows;
  m.cfg_tile_samples = c.tile_samples;
  m.cfg_passes = c.passes;
  m.cfg_clear_first = c.clear_first;
  m.cfg_read_all = c.read_all;
}

hw::ReadbackBeat rtl_beat(const Vfb_writer& m) {
  hw::ReadbackBeat b;
  b.addr = m.rb_data_addr;
  b.w0 = m.rb_data_w0;
  b.w1 = m.rb_data_w1;
  b.w2 = m.rb_data_w2;
  b.w3 = m.rb_data_w3;
  return b;
}

// The RTL's status registers (its `counts` port).
hw::FbCounts rtl_counts(const Vfb_writer& m) {
  hw::FbCounts k;
  k.writes = m.counts_writes;
  k.replaced = m.counts_replaced;
  k.dropped_tile = m.counts_dropped_tile;
  k.combined = m.counts_combined;
  k.conflict_cycles = m.counts_conflict_cycles;
  k.cycles_clear = m.counts_cycles_clear;
  k.cycles_stream = m.counts_cycles_stream;
  k.cycles_readback = m.counts_cycles_readback;
  k.beats = m.counts_beats;
  k.tiles_skipped = m.counts_tiles_skipped;
  k.in = m.counts_in;
  k.idle = m.counts_idle;
  k.phase = m.counts_phase;
  k.pass = m.counts_pass;
  return k;
}

struct RunStats {
  uint64_t clocks = 0, mismatched_clocks = 0, forms_differ = 0, protocol_errors = 0, beats = 0, passes = 0,
           writes_in = 0;
  bool done = false;
};

// Both writers on the bundles (replayed every pass, each pass ended by an eop bundle); the RTL's
// read-back goes into fb (one key a sample, FB_EMPTY before).
void run_both(Vfb_writer& m, ScSide& sc, const hw::FrameCfg& cfg, const std::vector<hw::WBundle<1>>& items,
              std::mt19937_64& rng, bool stalls, std::vector<uint64_t>& fb, RunStats& st) {
  sc.cfg.write(cfg);
  set_cfg(m, cfg);
  m.in_valid = 0;
  m.rb_ready = 0;
  test::rtl_reset(m);
  sc.in_valid.write(false);
  sc.rb_ready.write(false);
  test::sc_reset(sc.rst, sc.clk);
  std::size_t next = 0;
  bool held = false;
  hw::ReadbackBeat last;
  const uint64_t limit = 40 * uint64_t(cfg.passes) * (items.size() + cfg.tile_samples) + 10000;
  for (uint64_t cyc = 0; cyc < limit && !st.done; ++cyc) {
    if (!m.in_valid && next < items.size() && (!stalls || rng() % 4 != 0)) {
      const hw::WBundle<1>& w = items[next];
      m.in_data_mask = w.mask;
      m.in_data_eop = w.eop;
      m.in_data_addr0 = w.addr0;
      m.in_data_key0 = w.key0;
      m.in_valid = 1;
      sc.in_data.write(w);
    }
    m.rb_ready = !stalls || rng() % 3 != 0;
    sc.in_valid.write(m.in_valid);
    sc.rb_ready.write(m.rb_ready);
    m.clk = 0;
    m.eval();
    sc.settle();
    const hw::ReadbackBeat b = rtl_beat(m);
    const bool same = bool(m.in_ready) == sc.in_ready.read() && bool(m.rb_valid) == sc.rb_valid.read() &&
                      (!m.rb_valid || b == sc.rb_data.read()) && bool(m.count_en) == sc.count_en.read() &&
                      bool(m.pass_done) == sc.pass_done.read() && bool(m.frame_done) == sc.frame_done.read() &&
                      rtl_counts(m) == sc.counts.read();
    st.mismatched_clocks += !same;
    st.forms_differ += !sc.forms_agree();
    const bool in_xfer = m.in_valid && m.in_ready;
    if (held && m.rb_valid && !(b == last)) ++st.protocol_errors;  // a held beat never changes
    if (m.rb_valid && m.rb_ready) {
      ++st.beats;
      for (int q = 0; q < hw::FB_BANKS; ++q) {  // bank q: row + q / 2, column + q % 2
        const uint64_t a = uint64_t(b.addr) + uint64_t(q >> 1) * cfg.ws + uint64_t(q & 1);
        if (a < fb.size()) fb[a] = hw::fb_unpack(b.word(q));
      }
    }
    held = m.rb_valid && !m.rb_ready;
    last = b;
    const bool pulse = m.pass_done;
    st.done = m.frame_done;
    m.clk = 1;
    m.eval();
    sc.edge();
    ++st.clocks;
    if (in_xfer) {
      ++next;
      ++st.writes_in;
      m.in_valid = 0;
    }
    if (pulse) {  // the next tile: the stream again from its start (what is held is the last pass's eop)
      ++st.passes;
      next = 0;
    }
  }
}

}  // namespace

TEST_CASE("rtl: hw/rtl/fb_writer.sv keeps the min-key rule over tiled passes as the SystemC writer does",
          "[rtl][fb_writer]") {
  std::mt19937_64 rng(1415);
  // a 24 x 16 frame at S = 4: 96 x 64 samples in passes of 18 rows (4 passes, the last of 10 rows)
  hw::FrameCfg cfg;
  cfg.half_w = 24 * 4 / 2;
  cfg.half_h = 16 * 4 / 2;
  cfg.ws = 96;
  cfg.hs = 64;
  cfg.total_samples = cfg.ws * cfg.hs;
  cfg.ws_magic = hw::fb_row_magic(cfg.ws);
  cfg.ws2_magic = hw::fb_row_magic(cfg.ws / 2);
  cfg.tile_rows = 18;
  cfg.tile_samples = cfg.tile_rows * cfg.ws;
  cfg.passes = (cfg.hs + cfg.tile_rows - 1) / cfg.tile_rows;
  Vfb_writer m;
  ScSide& sc = sc_side();
  int run = 0;
  for (const bool clear_first : {false, true})
    for (const bool read_all : {false, true})
      for (const bool stalls : {true, false}) {
        cfg.clear_first = clear_first;
        cfg.read_all = read_all;
        // writes clustered in a few rows of every band (untouched runs for the read-back to skip),
        // neighbouring samples (bank conflicts, the same sample again: the minimum), a small t range
        std::vector<hw::WBundle<1>> items;
        std::vector<uint64_t> want(cfg.total_samples, dp::FB_EMPTY);
        uint64_t offered = 0;
        for (int i = 0; i < 3000; ++i) {
          hw::WBundle<1> w;
          w.mask = rng() % 8 != 0 ? 1u : 0u;
          const uint32_t row = uint32_t(rng() % 4) * 18 + uint32_t(rng() % 5);
          const uint32_t a = (row % cfg.hs) * cfg.ws + uint32_t(rng() % 40) + 20 * uint32_t(run % 2);
          w.set_write(0, a, dp::fb_key(uint32_t(rng() % 64), uint32_t(rng() & ((1u << 30) - 1))));
          if (w.mask) {
            want[a] = std::min(want[a], w.key0);
            ++offered;
          }
          items.push_back(w);
        }
        hw::WBundle<1> e;
        e.eop = true;
        items.push_back(e);
        std::vector<uint64_t> fb(cfg.total_samples, dp::FB_EMPTY);
        RunStats st;
        run_both(m, sc, cfg, items, rng, stalls, fb, st);
        INFO("clear_first " << clear_first << ", read_all " << read_all << ", stalls " << stalls);
        REQUIRE(st.done);
        std::size_t bad = 0, written = 0;
        for (std::size_t a = 0; a < want.size(); ++a) {
          bad += fb[a] != want[a];
          written += want[a] != dp::FB_EMPTY;
        }
        CHECK(bad == 0);
        CHECK(st.mismatched_clocks == 0);
        CHECK(st.forms_differ == 0);
        CHECK(st.protocol_errors == 0);
        CHECK(st.passes == cfg.passes - 1);  // a pass_done pulse between passes, frame_done after the last
        // every write taken once a pass, each kept or dropped by the pass's tile
        CHECK(sc.dut.writes + sc.dut.combined + sc.dut.dropped_tile == offered * cfg.passes);
        CHECK(sc.dut.dropped_tile == offered * (cfg.passes - 1));
        // the RTL's status registers (its counts port, equal to the SystemC module's in every clock
        // above) against this run: every write taken once a pass, the read-back beats, the clocks
        const hw::FbCounts k = rtl_counts(m);
        CHECK(k.writes + k.combined + k.dropped_tile == offered * cfg.passes);
        CHECK(k.beats == st.beats);
        CHECK(k.in == st.writes_in);
        CHECK(k.pass == cfg.passes);
        CHECK(k.phase == uint32_t(hw::FbWriter<1, 1>::DONE));
        CHECK(k.writes == sc.dut.writes);
        CHECK(k.replaced == sc.dut.replaced);
        // the cycle model's form counted the same
        CHECK(sc.dut_k.writes == sc.dut.writes);
        CHECK(sc.dut_k.replaced == sc.dut.replaced);
        CHECK(sc.dut_k.combined == sc.dut.combined);
        CHECK(sc.dut_k.dropped_tile == sc.dut.dropped_tile);
        CHECK(sc.dut_k.tiles_skipped == sc.dut.tiles_skipped);
        CHECK(sc.dut_k.conflict_cycles == sc.dut.conflict_cycles);
        CHECK(sc.dut_k.cycles_stream == sc.dut.cycles_stream);
        CHECK(sc.dut_k.cycles_readback == sc.dut.cycles_readback);
        if (read_all) {
          CHECK(st.beats == cfg.total_samples / 4);
        } else {
          CHECK(st.beats < cfg.total_samples / 4);  // untouched runs skipped
          CHECK(sc.dut.tiles_skipped > 0);
        }
        std::printf("rtl.fb_writer: clear_first %d, read_all %d, %s: %llu writes a pass (%zu samples), %llu passes, "
                    "%llu read-back beats, %llu clocks, %llu clocks differing from the SystemC module (%llu between "
                    "its two forms), %zu samples differing from the software frame buffer\n",
                    int(clear_first), int(read_all), stalls ? "gaps and stalls" : "full rate",
                    (unsigned long long)offered, written, (unsigned long long)cfg.passes,
                    (unsigned long long)st.beats, (unsigned long long)st.clocks,
                    (unsigned long long)st.mismatched_clocks, (unsigned long long)st.forms_differ, bad);
        ++run;
      }
  m.final();
}

// libsystemc wants an sc_main; this binary's entry is Catch's main (tests/main.cpp), so it is never called.
int sc_main(int, char*[]) { return 0; }

// The generated RTL of the stream decoder (hw/rtl/decoder.sv: StreamDecoder of hw/modules/decoder.hpp
// through ICSC, scripts/synth.sh, on its FIFO macro scripts/synth/ptp_dec_fifo_ram.sv) compiled by
// Verilator, against the C++ on real encoded streams: the host's encoder on surfaces of different
// stream formats (n_off, the residual classes' widths and reuse word, base and n_v as the encoder
// chose them), sent as the cycle model sends them (models/cycle/input_port.hpp: packets of merged
// chunks, so chunk boundaries inside a packet and the history carried across them, or one packet
// per chunk; three passes, each ended by an end packet), with random gaps on in_valid and stalls on
// out_ready, at full rate, and with a slow consumer that fills the FIFO. Two references, independent of each other:
//   - the software decoder (dp::read_strip_start, dp::read_step, dp::code_vertex on the stream in
//     memory, chunk by chunk with a fresh history): every strip vertex in order, an eop per pass;
//     the streams hold attached starts, history reuses and long starts, and their formats differ;
//   - the SystemC module itself (hw::StreamDecoder under Debian's SystemC, on the same inputs in the
//     same clocks): every output signal (in_ready, out_valid, out_data, chunk_done, status) equal in every
//     clock, so the RTL is the cycle model's decoder clock for clock.
#include <catch2/catch.hpp>

#include <array>
#include <cstdint>
#include <cstdio>
#include <random>
#include <vector>

#include "Vdecoder.h"  // before SystemC's headers: Verilator's C++ output then takes no SystemC time

#include <systemc>

#include "host/encode.hpp"
#include "host/scene.hpp"
#include "hw/modules/decoder.hpp"
#include "models/cycle/input_port.hpp"
#include "tb/cycle/decoder_golden.hpp"
#include "sc_clocked.hpp"

using namespace ptp;

namespace {

// The SystemC decoder, clocked by hand beside the Verilated one (elaborated once per process).
struct ScSide {
  sc_core::sc_signal<bool> clk{"clk"}, rst{"rst"}, in_valid{"in_valid"}, in_ready{"in_ready"},
      out_valid{"out_valid"}, out_ready{"out_ready"}, chunk_done{"chunk_done"};
  sc_core::sc_signal<hw::FrameCfg> cfg{"cfg"};
  sc_core::sc_signal<hw::StreamBeat> in_data{"in_data"};
  sc_core::sc_signal<hw::SrcVertex> out_data{"out_data"};
  sc_core::sc_signal<hw::DecStatus> status{"status"};
  hw::StreamDecoder dut{"dut"};
  ScSide() {
    dut.clk(clk);
    dut.rst(rst);
    dut.cfg(cfg);
    dut.in_valid(in_valid);
    dut.in_data(in_data);
    dut.in_ready(in_ready);
    dut.out_valid(out_valid);
    dut.out_data(out_data);
    dut.out_ready(out_ready);
    dut.chunk_done(chunk_done);
    dut.status(status);
  }
  void settle() { test::sc_settle(); }
  void edge() { test::sc_edge(clk); }
};
ScSide& sc_side() { return test::sc_side_of<ScSide>(); }

// the status port (phase, FIFO level, this clock's idle and starve flags: --model rtl counts from it)
hw::DecStatus rtl_status(const Vdecoder& m) {
  hw::DecStatus x;
  x.phase = int(int32_t(m.status_phase));
  x.level = uint32_t(m.status_level);
  x.idle = m.status_idle;
  x.starve = m.status_starve;
  return x;
}

hw::SrcVertex rtl_out(const Vdecoder& m) {
  hw::SrcVertex x;
  x.v0 = int32_t(m.out_data_v0);
  x.v1 = int32_t(m.out_data_v1);
  x.v2 = int32_t(m.out_data_v2);
  x.first = m.out_data_first;
  x.swap = m.out_data_swap;
  x.eop = m.out_data_eop;
  return x;
}

void set_format(Vdecoder& m, const dp::StreamFormat& f) {
  m.cfg_n_v = uint32_t(f.n_v);
  m.cfg_n_off = uint32_t(f.n_off);
  m.cfg_base0 = uint32_t(f.base[0]);
  m.cfg_base1 = uint32_t(f.base[1]);
  m.cfg_base2 = uint32_t(f.base[2]);
  m.cfg_res_w0 = uint32_t(f.res_w[0]);
  m.cfg_res_w1 = uint32_t(f.res_w[1]);
  m.cfg_res_w2 = uint32_t(f.res_w[2]);
  m.cfg_res_w3 = uint32_t(f.res_w[3]);
  m.cfg_reuse_code = uint32_t(f.reuse_code);
}

struct RunStats {
  uint64_t clocks = 0, mismatched_clocks = 0, protocol_errors = 0, chunk_done_toggles = 0, fifo_max = 0;
  uint64_t idle = 0, starve = 0;  // clocks the RTL's status flagged (the SystemC module's act counts them too)
};

// How the two sides are driven: random gaps on in_valid and stalls on out_ready; full rate (valid
// whenever a beat is left, ready always); a slow consumer (valid always, ready one clock in eight:
// the FIFO fills up to its 4,096 beats and its addresses wrap).
enum Drive { GAPS_AND_STALLS = 0, FULL_RATE = 1, SLOW_CONSUMER = 2 };
const char* drive_name(int d) { return d == GAPS_AND_STALLS ? "gaps and stalls" : d == FULL_RATE ? "full rate" : "slow consumer"; }

// Both decoders on the beats (all passes); returns the RTL's output transfers.
std::vector<hw::SrcVertex> run_both(Vdecoder& m, ScSide& sc, const dp::StreamFormat& f,
                                    const std::vector<hw::StreamBeat>& beats, std::mt19937_64& rng, Drive drive,
                                    uint64_t expect_outputs, RunStats& st) {
  hw::FrameCfg cfg;
  cfg.set_fmt(f);
  sc.cfg.write(cfg);
  set_format(m, f);
  // reset: the decoder loads the stream registers in its reset section
  m.in_valid = 0;
  m.out_ready = 0;
  test::rtl_reset(m);
  sc.in_valid.write(false);
  sc.out_ready.write(false);
  test::sc_reset(sc.rst, sc.clk);
  std::vector<hw::SrcVertex> got;
  std::size_t next = 0;
  bool held = false, cd_q = false;
  hw::SrcVertex last;
  const uint64_t limit = 40 * beats.size() + 20 * expect_outputs + 1000;
  const bool stalls = drive == GAPS_AND_STALLS;
  for (uint64_t cyc = 0; cyc < limit && (next < beats.size() || got.size() < expect_outputs); ++cyc) {
    if (!m.in_valid && next < beats.size() && (!stalls || rng() % 4 != 0)) {
      m.in_data_w0 = beats[next].w0;
      m.in_data_w1 = beats[next].w1;
      m.in_valid = 1;
      sc.in_data.write(beats[next]);
    }
    m.out_ready = drive == SLOW_CONSUMER ? rng() % 8 == 0 : !stalls || rng() % 3 != 0;
    sc.in_valid.write(m.in_valid);
    sc.out_ready.write(m.out_ready);
    m.clk = 0;
    m.eval();
    sc.settle();
    const hw::SrcVertex w = rtl_out(m);
    // the SystemC module's outputs in this clock (its out_data matters only while out_valid)
    const bool same = bool(m.in_ready) == sc.in_ready.read() && bool(m.out_valid) == sc.out_valid.read() &&
                      bool(m.chunk_done) == sc.chunk_done.read() && (!m.out_valid || w == sc.out_data.read()) &&
                      rtl_status(m) == sc.status.read();
    st.mismatched_clocks += !same;
    const bool in_xfer = m.in_valid && m.in_ready;
    const bool out_xfer = m.out_valid && m.out_ready;
    if (held && m.out_valid && !(w == last)) ++st.protocol_errors;
    if (out_xfer) got.push_back(w);
    if (bool(m.chunk_done) != cd_q) {
      ++st.chunk_done_toggles;
      cd_q = m.chunk_done;
    }
    held = m.out_valid && !m.out_ready;
    last = w;
    m.clk = 1;
    m.eval();
    sc.edge();
    ++st.clocks;
    st.idle += m.status_idle;
    st.starve += m.status_starve;
    st.fifo_max = sc.dut.max_level;
    if (in_xfer) {
      ++next;
      m.in_valid = 0;
    }
  }
  return got;
}

struct Case {
  const char* name;
  host::EncodedStream es;
  uint64_t max_packet_triangles;
};

}  // namespace

TEST_CASE("rtl: hw/rtl/decoder.sv decodes real streams as the software decoder and the SystemC module do",
          "[rtl][decoder]") {
  std::mt19937_64 rng(1414);
  std::vector<Case> cases;
  {
    host::EncodeOptions eo;
    eo.chunk_triangles = 97;  // many chunks: boundaries inside the merged packets
    cases.push_back({"rows, n_off 6, chunks of 97", host::encode(cycle::rows_mesh(rng, 3000), eo), cycle::PACKET_TRIANGLES});
    eo.n_off = 3;  // most starts long
    eo.chunk_triangles = 400;
    cases.push_back({"rows, n_off 3, chunks of 400, a packet per chunk", host::encode(cycle::rows_mesh(rng, 3000), eo), 1});
  }
  {
    host::SceneOptions so;
    host::CameraSpec cam;
    cam.width = 64;
    cam.height = 48;
    so.chunk_triangles = 1000;
    host::PreparedScene sc = host::prepare_scene(so, cam);
    cases.push_back({"default scene, 64x48, chunks of 1000", std::move(sc.stream), cycle::PACKET_TRIANGLES});
  }
  Vdecoder m;
  ScSide& sc = sc_side();
  uint64_t attached_all = 0, reuses_all = 0, long_all = 0, fifo_full_runs = 0;
  std::vector<std::array<int, 6>> formats;
  for (const Case& c : cases) {
    const dp::StreamView sv = c.es.view();
    cycle::DecodeCounts dc;
    std::vector<hw::SrcVertex> chunks;  // every chunk's vertices in stream order (a pass)
    for (uint64_t ch = 0; ch < sv.n_chunks; ++ch) cycle::chunk_vertices(sv, ch, chunks, dc);
    const uint64_t attached = dc.attached_starts, reuses = dc.reuses, long_starts = dc.long_starts;
    attached_all += attached;
    reuses_all += reuses;
    long_all += long_starts;
    formats.push_back({sv.fmt.n_off, sv.fmt.res_w[0], sv.fmt.res_w[1], sv.fmt.res_w[2], sv.fmt.res_w[3], sv.fmt.reuse_code});
    const std::vector<hw::StreamBeat> pk = cycle::make_packets(sv, c.max_packet_triangles);
    uint64_t packets = 0;
    for (std::size_t i = 0; i < pk.size() && (pk[i].w0 & 3u) != hw::PKT_END; i += 1 + std::size_t(pk[i].w1)) ++packets;
    std::vector<hw::StreamBeat> beats;
    std::vector<hw::SrcVertex> want;
    hw::SrcVertex eop;
    eop.eop = true;
    for (int pass = 0; pass < 3; ++pass) {  // three passes: the scene's beats then outnumber the FIFO's
      beats.insert(beats.end(), pk.begin(), pk.end());
      want.insert(want.end(), chunks.begin(), chunks.end());
      want.push_back(eop);
    }
    for (const Drive drive : {GAPS_AND_STALLS, FULL_RATE, SLOW_CONSUMER}) {
      INFO(c.name << ", " << drive_name(drive) << ": " << sv.n_chunks << " chunks, " << packets << " packets, "
                  << chunks.size() << " vertices a pass");
      RunStats st;
      const std::vector<hw::SrcVertex> got = run_both(m, sc, sv.fmt, beats, rng, drive, want.size(), st);
      REQUIRE(got.size() == want.size());
      std::size_t first_bad = got.size();
      for (std::size_t i = 0; i < got.size() && first_bad == got.size(); ++i)
        if (!(got[i] == want[i])) first_bad = i;
      INFO("first differing vertex " << first_bad);
      CHECK(first_bad == got.size());
      CHECK(st.mismatched_clocks == 0);
      CHECK(st.protocol_errors == 0);
      CHECK(st.chunk_done_toggles == 3 * packets);
      // the flags on the status port, clock by clock, are the module's idle and starve counts
      CHECK(st.idle == sc.dut.act.idle);
      CHECK(st.starve == sc.dut.act.starve);
      CHECK(st.idle + st.starve > 0);
      if (drive == SLOW_CONSUMER) fifo_full_runs += st.fifo_max == uint64_t(hw::DEC_FIFO_BEATS);
      std::printf("rtl.decoder: %s, %s: %llu chunks, %llu packets (%zu beats, three passes), %zu vertices a pass "
                  "(%llu attached starts, %llu reuses, %llu long starts), %llu clocks, FIFO up to %llu beats, %llu "
                  "clocks differing from the SystemC module\n",
                  c.name, drive_name(drive), (unsigned long long)sv.n_chunks, (unsigned long long)packets,
                  beats.size(), chunks.size(), (unsigned long long)attached, (unsigned long long)reuses,
                  (unsigned long long)long_starts, (unsigned long long)st.clocks, (unsigned long long)st.fifo_max,
                  (unsigned long long)st.mismatched_clocks);
    }
  }
  // the streams cover what the decoder does: attached starts, history reuses, long starts, and
  // formats that differ
  CHECK(attached_all > 0);
  CHECK(reuses_all > 0);
  CHECK(long_all > 0);
  CHECK(fifo_full_runs > 0);  // the FIFO macro full, its addresses wrapped (the bypass at every level)
  CHECK(formats[0] != formats[1]);
  CHECK(formats[1] != formats[2]);
}

// libsystemc wants an sc_main; this binary's entry is Catch's main (tests/main.cpp), so it is never called.
int sc_main(int, char*[]) { return 0; }

// The generated RTL of the input port's dispatcher (hw/rtl/dispatch.sv: StreamDispatch of
// hw/modules/dispatch.hpp with K = 1 unit output, hw/rtl/dispatch_k2.sv with K = 2, through ICSC,
// scripts/synth.sh) compiled by Verilator, against two references independent of each other:
//   - what the packet protocol says (channels.hpp, dispatch.hpp): every chunk packet reaches one
//     unit whole (its descriptor, then its beats, back to back on that unit's channel), each unit's
//     chunks in stream order, every end packet reaches every unit once, and nothing of the next pass
//     leaves the port before the frame buffer's pass_done;
//   - the SystemC module itself (hw::StreamDispatch under Debian's SystemC, on the same inputs in the
//     same clocks): every output (in_ready, each unit's out_valid, out_data while valid) equal in
//     every clock, so the RTL is the cycle model's dispatcher clock for clock, its choice of unit
//     (the fewest chunks outstanding, by the decoders' chunk_done toggles) included.
// Driven with random gaps on in_valid, random stalls on each unit's out_ready, decoders that toggle
// chunk_done a random time after a chunk's last beat, and a pass_done pulse a random time after
// every unit took the end packet; and at full rate (valid and ready always, chunk_done at once).
#include <catch2/catch.hpp>

#include <cstdint>
#include <cstdio>
#include <deque>
#include <random>
#include <string>
#include <vector>

#include "Vdispatch.h"  // before SystemC's headers: Verilator's C++ output then takes no SystemC time
#include "Vdispatch_k2.h"

#include <systemc>

#include "hw/modules/dispatch.hpp"
#include "sc_clocked.hpp"

using namespace ptp;

namespace {

// The SystemC dispatchers (K = 1 and K = 2), clocked by hand beside the Verilated ones (one
// elaboration per process, so both live in it).
template <int K>
struct ScDispatch {
  sc_core::sc_signal<bool> rst, pass_done, in_valid, in_ready;
  sc_core::sc_signal<hw::StreamBeat> in_data;
  sc_core::sc_vector<sc_core::sc_signal<bool>> out_valid, out_ready, chunk_done;
  sc_core::sc_vector<sc_core::sc_signal<hw::StreamBeat>> out_data;
  sc_core::sc_signal<hw::DispatchCounts> counts;
  hw::StreamDispatch<K> dut;  // (K = 1: plain unit ports, as synthesised)
  ScDispatch(const std::string& name, sc_core::sc_signal<bool>& clk)
      : out_valid((name + "_out_valid").c_str(), K), out_ready((name + "_out_ready").c_str(), K),
        chunk_done((name + "_chunk_done").c_str(), K), out_data((name + "_out_data").c_str(), K),
        dut(name.c_str(), K) {
    dut.clk(clk);
    dut.rst(rst);
    dut.pass_done(pass_done);
    dut.in_valid(in_valid);
    dut.in_data(in_data);
    dut.in_ready(in_ready);
    dut.counts(counts);
    for (int u = 0; u < K; ++u) {
      dut.out_valid_at(u)(out_valid[u]);
      dut.out_data_at(u)(out_data[u]);
      dut.out_ready_at(u)(out_ready[u]);
      dut.chunk_done_at(u)(chunk_done[u]);
    }
  }
};
struct ScSide {
  sc_core::sc_signal<bool> clk{"clk"};
  ScDispatch<1> k1{"k1", clk};
  ScDispatch<2> k2{"k2", clk};
  void edge() { test::sc_edge(clk); }
};
ScSide& sc_side() { return test::sc_side_of<ScSide>(); }
ScDispatch<1>& sc_of(ScSide& s, Vdispatch&) { return s.k1; }
ScDispatch<2>& sc_of(ScSide& s, Vdispatch_k2&) { return s.k2; }

// Unit u's signal of a Verilated port: K = 1's ports are scalars (dispatch.sv), K = 2's two named
// ports (dispatch_k2.sv: unit 1's with a 1 after the port's name, out_valid1, out_data1_w0).
#define PTP_UNIT_PORT1(f) \
  auto& f##_of(Vdispatch& m, int) { return m.f; }
#define PTP_UNIT_PORT2(f, f1) \
  auto& f##_of(Vdispatch_k2& m, int u) { return u == 0 ? m.f : m.f1; }
PTP_UNIT_PORT1(out_valid)
PTP_UNIT_PORT1(out_ready)
PTP_UNIT_PORT1(chunk_done)
PTP_UNIT_PORT1(out_data_w0)
PTP_UNIT_PORT1(out_data_w1)
PTP_UNIT_PORT2(out_valid, out_valid1)
PTP_UNIT_PORT2(out_ready, out_ready1)
PTP_UNIT_PORT2(chunk_done, chunk_done1)
PTP_UNIT_PORT2(out_data_w0, out_data1_w0)
PTP_UNIT_PORT2(out_data_w1, out_data1_w1)
#undef PTP_UNIT_PORT1
#undef PTP_UNIT_PORT2

// The RTL's status registers (its `counts` port).
template <class M>
hw::DispatchCounts rtl_counts(const M& m) {
  hw::DispatchCounts k;
  k.in = m.counts_in;
  k.out = m.counts_out;
  k.stall = m.counts_stall;
  k.idle = m.counts_idle;
  k.chunks = m.counts_chunks;
  k.wait_pass = m.counts_wait_pass;
  return k;
}

// One beat as it left the port on one unit's channel.
struct Out {
  int unit;
  hw::StreamBeat b;
};

// A frame's packets: `passes` passes of the same chunks (as the host replays the stream for every
// tile), each pass ended by an end packet. A chunk: its descriptor {PKT_CHUNK | strips << 8, beats}
// and `beats` random beats (0 beats too: a descriptor alone).
std::vector<hw::StreamBeat> make_frame(std::mt19937_64& rng, int chunks, int passes, std::vector<int>& beats_of) {
  std::vector<hw::StreamBeat> pass;
  beats_of.clear();
  for (int c = 0; c < chunks; ++c) {
    const int n = rng() % 8 == 0 ? 0 : int(1 + rng() % (rng() % 4 == 0 ? 40 : 6));
    beats_of.push_back(n);
    hw::StreamBeat d;
    d.w0 = hw::PKT_CHUNK | (uint64_t(c) << 8);
    d.w1 = uint64_t(n);
    pass.push_back(d);
    for (int i = 0; i < n; ++i) {
      hw::StreamBeat w;
      w.w0 = rng();
      w.w1 = rng();
      pass.push_back(w);
    }
  }
  hw::StreamBeat end;
  end.w0 = hw::PKT_END;
  pass.push_back(end);
  std::vector<hw::StreamBeat> all;
  for (int p = 0; p < passes; ++p) all.insert(all.end(), pass.begin(), pass.end());
  return all;
}

struct RunStats {
  uint64_t clocks = 0, mismatched_clocks = 0, protocol_errors = 0, early_beats = 0, pass_pulses = 0;
};

// Both dispatchers (the Verilated M with K outputs, the SystemC one) on the beats; returns the
// RTL's output transfers in order.
template <int K, class M>
std::vector<Out> run_both(M& m, ScSide& side, const std::vector<hw::StreamBeat>& beats, int passes,
                          std::mt19937_64& rng, bool full_rate, RunStats& st) {
  ScDispatch<K>& sc = sc_of(side, m);
  m.in_valid = 0;
  m.pass_done = 0;
  for (int u = 0; u < K; ++u) {
    out_ready_of(m, u) = 0;
    chunk_done_of(m, u) = 0;
    sc.out_ready[u].write(false);
    sc.chunk_done[u].write(false);
  }
  test::rtl_reset(m);
  sc.in_valid.write(false);
  sc.pass_done.write(false);
  test::sc_reset(sc.rst, side.clk);
  std::vector<Out> got;
  std::size_t next = 0;
  // per unit: the beats still to come of the chunk it is taking, the chunk_done level, and the
  // clocks until its decoder toggles it for each finished chunk (a queue: chunks finish in order)
  int left[K] = {}, ends = 0;
  bool cd[K] = {}, held[K] = {};
  hw::StreamBeat last[K];
  std::deque<int> finish[K];
  int pass_wait = -1;
  bool between = false;  // every unit has this pass's end packet and pass_done has not come yet
  const uint64_t limit = 60 * beats.size() + 2000;
  for (uint64_t cyc = 0; cyc < limit && st.pass_pulses < uint64_t(passes); ++cyc) {
    if (!m.in_valid && next < beats.size() && (full_rate || rng() % 4 != 0)) {
      m.in_data_w0 = beats[next].w0;
      m.in_data_w1 = beats[next].w1;
      m.in_valid = 1;
      sc.in_data.write(beats[next]);
    }
    for (int u = 0; u < K; ++u) {
      out_ready_of(m, u) = full_rate || rng() % 3 != 0;
      sc.out_ready[u].write(out_ready_of(m, u));
      // a decoder finishing a chunk: its chunk_done toggles
      if (!finish[u].empty() && --finish[u].front() <= 0) {
        finish[u].pop_front();
        cd[u] = !cd[u];
      }
      chunk_done_of(m, u) = cd[u];
      sc.chunk_done[u].write(cd[u]);
    }
    const bool pulse = pass_wait == 0;
    if (pass_wait >= 0) --pass_wait;
    m.pass_done = pulse;
    sc.pass_done.write(pulse);
    sc.in_valid.write(m.in_valid);
    m.clk = 0;
    m.eval();
    test::sc_settle();
    bool same = bool(m.in_ready) == sc.in_ready.read() && rtl_counts(m) == sc.counts.read();
    for (int u = 0; u < K; ++u) {
      hw::StreamBeat w;
      w.w0 = out_data_w0_of(m, u);
      w.w1 = out_data_w1_of(m, u);
      same = same && bool(out_valid_of(m, u)) == sc.out_valid[u].read() && (!out_valid_of(m, u) || w == sc.out_data[u].read());
      if (held[u] && !(out_valid_of(m, u) && w == last[u])) ++st.protocol_errors;  // a held beat changed or left
      held[u] = out_valid_of(m, u) && !out_ready_of(m, u);
      last[u] = w;
      if (!(out_valid_of(m, u) && out_ready_of(m, u))) continue;
      got.push_back({u, w});
      if (between) ++st.early_beats;
      if (left[u] > 0) {
        if (--left[u] == 0) finish[u].push_back(full_rate ? 0 : int(rng() % 12));
      } else if ((w.w0 & 3u) == hw::PKT_END) {
        if (++ends == K) {  // every unit has the end packet: the frame buffer's pass_done some clocks later
          pass_wait = full_rate ? 0 : int(rng() % 20);
          ends = 0;
          between = true;
        }
      } else {
        left[u] = int(w.w1);
        if (left[u] == 0) finish[u].push_back(full_rate ? 0 : int(rng() % 12));
      }
    }
    if (pulse) {
      between = false;
      ++st.pass_pulses;
    }
    st.mismatched_clocks += !same;
    const bool in_xfer = m.in_valid && m.in_ready;
    m.clk = 1;
    m.eval();
    side.edge();
    ++st.clocks;
    if (in_xfer) {
      ++next;
      m.in_valid = 0;
    }
  }
  return got;
}

// Checks the RTL's output beats against the packets: per unit, whole chunks in stream order; every
// end packet to every unit; returns the chunks each unit took.
template <int K>
std::vector<uint64_t> check_packets(const std::vector<hw::StreamBeat>& beats, const std::vector<Out>& got) {
  std::vector<std::vector<hw::StreamBeat>> per_unit(K);
  for (const Out& o : got) per_unit[std::size_t(o.unit)].push_back(o.b);
  // walk the stream: each chunk packet must be the next thing on exactly one unit's channel
  std::vector<std::size_t> at(K, 0);
  std::vector<uint64_t> chunks(K, 0);
  for (std::size_t i = 0; i < beats.size();) {
    const hw::StreamBeat& d = beats[i];
    if ((d.w0 & 3u) == hw::PKT_END) {
      for (int u = 0; u < K; ++u) {
        REQUIRE(at[u] < per_unit[u].size());
        CHECK(per_unit[u][at[u]] == d);
        ++at[u];
      }
      ++i;
      continue;
    }
    const std::size_t n = 1 + std::size_t(d.w1);
    int taker = -1;
    for (int u = 0; u < K && taker < 0; ++u)
      if (at[u] < per_unit[u].size() && per_unit[u][at[u]] == d) taker = u;
    INFO("chunk packet at beat " << i);
    REQUIRE(taker >= 0);
    for (std::size_t j = 0; j < n; ++j) REQUIRE(per_unit[taker][at[taker] + j] == beats[i + j]);
    at[taker] += n;
    ++chunks[taker];
    i += n;
  }
  for (int u = 0; u < K; ++u) CHECK(at[u] == per_unit[u].size());  // nothing else left the port
  return chunks;
}

template <int K, class M>
void run_cases(M& m, const char* name, std::mt19937_64& rng) {
  ScSide& side = sc_side();
  for (const bool full_rate : {false, true}) {
    std::vector<int> beats_of;
    const int passes = 3;
    const std::vector<hw::StreamBeat> beats = make_frame(rng, 300, passes, beats_of);
    RunStats st;
    const std::vector<Out> got = run_both<K>(m, side, beats, passes, rng, full_rate, st);
    INFO(name << (full_rate ? ", full rate" : ", gaps and stalls"));
    REQUIRE(got.size() == beats.size() + std::size_t(passes * (K - 1)));  // an end packet per unit
    const std::vector<uint64_t> chunks = check_packets<K>(beats, got);
    CHECK(st.mismatched_clocks == 0);
    CHECK(st.protocol_errors == 0);
    CHECK(st.early_beats == 0);
    CHECK(st.pass_pulses == uint64_t(passes));
    for (int u = 0; u < K; ++u) CHECK(chunks[std::size_t(u)] > 0);  // every unit got work
    // the RTL's status registers (its counts port) against the packets: every chunk handed out
    // once, every beat that left the port an output transfer, every beat taken an input transfer
    const hw::DispatchCounts k = rtl_counts(m);
    uint64_t all_chunks = 0;
    for (int u = 0; u < K; ++u) all_chunks += chunks[std::size_t(u)];
    CHECK(k.chunks == all_chunks);
    CHECK(k.out == got.size());
    CHECK(k.in == beats.size());
    std::printf("rtl.dispatch: %s, %s: %zu beats (%d passes of 300 chunks), %llu clocks, chunks per unit",
                name, full_rate ? "full rate" : "gaps and stalls", beats.size(), passes,
                (unsigned long long)st.clocks);
    for (int u = 0; u < K; ++u) std::printf(" %llu", (unsigned long long)chunks[std::size_t(u)]);
    std::printf(", %llu clocks differing from the SystemC module\n", (unsigned long long)st.mismatched_clocks);
  }
}

}  // namespace

TEST_CASE("rtl: hw/rtl/dispatch.sv and dispatch_k2.sv hand out whole chunks as the SystemC module does",
          "[rtl][dispatch]") {
  std::mt19937_64 rng(1415);
  Vdispatch m1;
  run_cases<1>(m1, "K = 1", rng);
  Vdispatch_k2 m2;
  run_cases<2>(m2, "K = 2", rng);
}

// libsystemc wants an sc_main; this binary's entry is Catch's main (tests/main.cpp), so it is never called.
int sc_main(int, char*[]) { return 0; }

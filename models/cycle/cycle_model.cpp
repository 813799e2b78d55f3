#include "models/cycle/cycle_model.hpp"

#include <chrono>
#include <cstring>
#include <functional>
#include <type_traits>
#include <cstdlib>
#include <ctime>
#include <memory>

#include <systemc>

#include <tlm>
#include <tlm_utils/simple_initiator_socket.h>

#include "models/bus/frame_timing.hpp"
#include "models/cycle/core.hpp"
#include "models/cycle/vcd_tracer.hpp"
#include "models/ip/processor_ip.hpp"
#include "models/rtl/rtl_blocks.hpp"
#include "models/util/error.hpp"
#include "models/util/sc_run.hpp"

// libsystemc references sc_main; the executables have their own main(). Weak, so a real sc_main
// elsewhere wins.
__attribute__((weak)) int sc_main(int, char**) { return 0; }

namespace ptp::cycle {

namespace {
double thread_cpu_seconds() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}
using hw::link;
using sc_core::sc_time;
using sc_core::sc_vector;

struct BenchBase {
  int units = 1, lanes = 4;
  double clock_mhz = 200.0;
  bool rtl = false;
  virtual ~BenchBase() = default;
  virtual Result frame(const dp::FrameRegs& regs, FrameBuffer& fb, const Options& opt, const dp::StreamView& enc) = 0;
};

// The cycle model's side of the processor's register map (models/ip/processor_ip.hpp): a host
// initiator whose accesses take no time of their own, and, for a frame from memory, a thread that
// writes the stream's packets into the stream window once per pass (a memory port streaming as
// fast as the input port takes it).
struct MapPort : sc_core::sc_module {
  tlm_utils::simple_initiator_socket<MapPort> isock;
  tlm::tlm_generic_payload t, tf;
  std::vector<uint8_t> feed_bytes;  // one pass
  uint32_t feed_passes = 0;
  std::string feed_error;
  sc_core::sc_event feed_ev;
  SC_HAS_PROCESS(MapPort);
  explicit MapPort(sc_core::sc_module_name n) : sc_core::sc_module(n), isock("isock") {
    SC_THREAD(feed);
    dont_initialize();
    sensitive << feed_ev;
  }
  void access(tlm::tlm_command cmd, uint64_t addr, uint8_t* data, std::size_t n) { access(t, cmd, addr, data, n); }
  void access(tlm::tlm_generic_payload& p, tlm::tlm_command cmd, uint64_t addr, uint8_t* data, std::size_t n) {
    p.set_command(cmd);
    p.set_address(addr);
    p.set_data_ptr(data);
    p.set_data_length(unsigned(n));
    p.set_streaming_width(unsigned(n));
    p.set_byte_enable_ptr(nullptr);
    p.set_dmi_allowed(false);
    p.set_response_status(tlm::TLM_INCOMPLETE_RESPONSE);
    sc_time d = sc_core::SC_ZERO_TIME;
    isock->b_transport(p, d);
    if (!p.is_response_ok())
      throw Error("cycle model: the processor refused an access at " + std::to_string(addr) + " (" +
                  p.get_response_string() + ")");
  }
  void write32(uint32_t off, uint32_t v) {
    uint8_t b[4];
    std::memcpy(b, &v, 4);
    access(tlm::TLM_WRITE_COMMAND, off, b, 4);
  }
  // The frame buffer from its window (in pieces: a transaction's length is 32 bits).
  void read_frame_buffer(FrameBuffer& fb) {
    uint8_t* dst = reinterpret_cast<uint8_t*>(fb.key.data());
    const uint64_t bytes = uint64_t(fb.key.size()) * 8, piece = uint64_t(1) << 30;
    for (uint64_t off = 0; off < bytes; off += piece)
      access(tlm::TLM_READ_COMMAND, ip::FB_BASE + off, dst + off, std::size_t(std::min(piece, bytes - off)));
  }

 private:
  void feed() {
    while (true) {
      try {
        for (uint32_t k = 0; k < feed_passes; ++k)
          access(tf, tlm::TLM_WRITE_COMMAND, ip::STREAM_BASE, feed_bytes.data(), feed_bytes.size());
      } catch (const std::exception& e) {
        feed_error = e.what();
      }
      wait();
    }
  }
};

// The bus model's consumer in a co-simulation: a burst's bytes are written into the processor's
// stream window (the write returns when the input port has taken them, all but the beat it
// offers, so the bus's FIFO holds the rest); a read-back burst is read from the frame-buffer
// window (the read waits until the hardware has read back the rows it covers).
// The bus model accounts for it as for its rate consumer (one account of a frame, docs/bus.md):
// its busy time is the hardware's demand, the stream-phase clocks in which the busiest unit's
// decoder was neither idle nor starved for bits (what the pipeline needs when never starved), and
// in LT each burst is synchronised to its arrival and queued in the target's FIFO (timed()).
struct CosimSink : bus::StreamSink {
  MapPort& map;
  std::function<uint64_t()> demand;  // clocks
  double clock_hz;
  CosimSink(MapPort& m, std::function<uint64_t()> d, double hz) : map(m), demand(std::move(d)), clock_hz(hz) {}
  bool timed() const override { return true; }
  uint64_t cycles() const override { return demand(); }
  double busy_seconds() const override { return double(demand()) / clock_hz; }
  double consume(const uint8_t* data, std::size_t bytes) override {
    if (!data) throw Error("cycle co-simulation: the bus must carry the stream's bytes");
    map.access(tlm::TLM_WRITE_COMMAND, ip::STREAM_BASE, const_cast<uint8_t*>(data), bytes);
    return 0.0;
  }
  void read_frame_buffer(uint64_t offset, uint8_t* dst, std::size_t bytes) override {
    if (bytes) map.access(tlm::TLM_READ_COMMAND, ip::FB_BASE + offset, dst, bytes);
  }
};

template <int L, class B = hw::ScBlocks<L>>
struct Bench : BenchBase {
  ip::Processor ip;
  Core<L, B>& core;
  MapPort map;
  link<bool> irq;
  VcdTracer tracer;
  sc_time period;
  std::vector<hw::StreamBeat> packets_;
  // (the VCD probes name the core's parts as before)
  hw::Top<L, B>& top;
  link<bool>&in_valid, &in_ready, &rb_valid, &rb_ready, &pass_done, &frame_done;
  link<hw::StreamBeat>& in_data;
  link<hw::ReadbackBeat>& rb_data;

  Bench(int k, double mhz)
      : ip("ip", ip::Config{k, L, mhz, std::is_same_v<B, rtl::Blocks>}), core(static_cast<Core<L, B>&>(ip.core())), map("host"), irq("irq"),
        tracer("tracer"), top(core.top), in_valid(core.in_valid), in_ready(core.in_ready), rb_valid(core.rb_valid),
        rb_ready(core.rb_ready), pass_done(core.pass_done), frame_done(core.done), in_data(core.in_data),
        rb_data(core.rb_data) {
    units = k;
    lanes = L;
    clock_mhz = mhz;
    rtl = std::is_same_v<B, rtl::Blocks>;
    period = core.clk.period();
    map.isock.bind(ip.tsock);
    ip.irq(irq);
    tracer.clk(core.clk.sig);
    add_probes(k);
  }

  // --- what the VCD can show -------------------------------------------------------------------
  template <class T, class F>
  void probe(const std::string& scope, const std::string& name, int width, const link<T>& s, F field) {
    tracer.add(Probe{scope, name, width, [&s, field]() { return uint64_t(field(s.read())); }});
  }
  void probe_bool(const std::string& scope, const std::string& name, const link<bool>& s) {
    tracer.add(Probe{scope, name, 1, [&s]() { return uint64_t(s.read()); }});
  }
  template <class F>
  void probe_reg(const std::string& scope, const std::string& name, int width, F get) {
    tracer.add(Probe{scope, name, width, [get]() { return uint64_t(get()); }});
  }

  void add_probes(int k) {
    constexpr int D = dp::D.width(), N = dp::INDEX.width(), V = dp::VERTEX.width();
    {  // the input port and the dispatcher
      probe_bool("top.port", "valid", in_valid);
      probe_bool("top.port", "ready", in_ready);
      probe("top.port", "w0", 64, in_data, [](const hw::StreamBeat& a) { return a.w0; });
      probe("top.port", "w1", 64, in_data, [](const hw::StreamBeat& a) { return a.w1; });
      auto* d = &top.dispatch;
      probe_reg("top.dispatch", "r_target", 4, [d]() { return d->r_target; });
    }
    for (int u = 0; u < k; ++u) {
      const std::string us = "top.u_" + std::to_string(u);
      hw::Unit<L, B>& x = top.units[u];
      {  // the stream decoder
        const std::string s = us + ".decoder";
        auto* dec = &x.decoder;
        probe_bool(s, "in_valid", top.b_valid[u]);
        probe_bool(s, "in_ready", top.b_ready[u]);
        probe_bool(s, "out_valid", x.d_valid);
        probe_bool(s, "out_ready", x.d_ready);
        probe_bool(s, "chunk_done", top.b_done[u]);
        probe_reg(s, "r_phase", 3, [dec]() { return dec->r_phase; });
        probe_reg(s, "r_level", 13, [dec]() { return dec->r_level; });
      }
      {
        const std::string s = us + ".vertex";
        probe_bool(s, "in_valid", x.d_valid);
        probe_bool(s, "in_ready", x.d_ready);
        for (int q = 0; q < 3; ++q)
          probe(s, "in_v" + std::to_string(q), V, x.d_data, [q](const hw::SrcVertex& a) { return q == 0 ? a.v0 : q == 1 ? a.v1 : a.v2; });
        probe(s, "in_first", 1, x.d_data, [](const hw::SrcVertex& a) { return a.first; });
        probe(s, "in_swap", 1, x.d_data, [](const hw::SrcVertex& a) { return a.swap; });
        probe(s, "in_eop", 1, x.d_data, [](const hw::SrcVertex& a) { return a.eop; });
        probe_bool(s, "out_valid", x.v_valid);
        probe_bool(s, "out_ready", x.v_ready);
        probe(s, "out_l", D, x.v_data, [](const hw::StageVertex& a) { return a.l; });
        probe(s, "out_d_z", D, x.v_data, [](const hw::StageVertex& a) { return a.d_z; });
        probe(s, "out_d_y", D, x.v_data, [](const hw::StageVertex& a) { return a.d_y; });
      }
      {
        const std::string s = us + ".index";
        probe_bool(s, "out_valid", x.i_valid);
        probe_bool(s, "out_ready", x.i_ready);
        probe(s, "out_n_z", N, x.i_data, [](const hw::StageVertex& a) { return a.n_z; });
        probe(s, "out_n_y", N, x.i_data, [](const hw::StageVertex& a) { return a.n_y; });
        probe(s, "out_first", 1, x.i_data, [](const hw::StageVertex& a) { return a.first; });
        probe(s, "out_eop", 1, x.i_data, [](const hw::StageVertex& a) { return a.eop; });
      }
      {
        const std::string s = us + ".splitter";
        auto* sp = &x.splitter;
        probe_bool(s, "out_valid", x.s_valid);
        probe_bool(s, "out_ready", x.s_ready);
        probe(s, "out_mask", L, x.s_hdr, [](const hw::SplitHeader& a) { return a.mask; });
        probe(s, "out_k0", 1, x.s_hdr, [](const hw::SplitHeader& a) { return a.k0; });
        probe(s, "out_eop", 1, x.s_hdr, [](const hw::SplitHeader& a) { return a.eop; });
        probe_reg(s, "r_busy", 1, [sp]() { return sp->r_busy; });
        if constexpr (std::is_same_v<typename B::Split, hw::Splitter<L>>)  // (the RTL's is no port)
          probe_reg(s, "r_k", 4, [sp]() { return sp->r_k; });
        for (int q = 0; q < L; ++q)
          for (int c = 0; c < 3; ++c) {
            const std::string ln = "lane" + std::to_string(q) + "_";
            probe(s, ln + "n_z" + std::to_string(c), N, x.s_lane[q], [c](const hw::TriLane& a) { return a.index(c).n_z; });
            probe(s, ln + "n_y" + std::to_string(c), N, x.s_lane[q], [c](const hw::TriLane& a) { return a.index(c).n_y; });
          }
      }
      {
        const std::string s = us + ".tn";
        probe_bool(s, "out_valid", x.t_valid);
        probe_bool(s, "out_ready", x.t_ready);
        probe(s, "out_mask", L, x.t_data, [](const hw::TBundle<L>& a) { return a.mask; });
        probe(s, "out_code", hw::FB_CODE_BITS, x.t_data, [](const hw::TBundle<L>& a) { return a.code; });
        probe(s, "out_zero", 1, x.t_data, [](const hw::TBundle<L>& a) { return a.zero; });
        for (int q = 0; q < L; ++q) {
          probe(s, "lane" + std::to_string(q) + "_t", dp::T_BITS, x.t_data,
                [q](const hw::TBundle<L>& a) { return a.lane(q).t; });
          probe(s, "lane" + std::to_string(q) + "_sat", 1, x.t_data,
                [q](const hw::TBundle<L>& a) { return a.lane(q).sat; });
        }
      }
      {
        const std::string s = us + ".fact";
        probe_bool(s, "out_valid", top.w_valid[u]);
        probe_bool(s, "out_ready", top.w_ready[u]);
        probe(s, "out_eop", 1, top.w_data[u], [](const hw::WBundle<L>& a) { return a.eop; });
        for (int q = 0; q < L; ++q) {
          const std::string ln = "lane" + std::to_string(q) + "_";
          probe(s, ln + "hit", 1, top.w_data[u], [q](const hw::WBundle<L>& a) { return (a.mask >> q) & 1u; });
          probe(s, ln + "addr", 32, top.w_data[u], [q](const hw::WBundle<L>& a) { return a.addr(q); });
          probe(s, ln + "key", 64, top.w_data[u], [q](const hw::WBundle<L>& a) { return a.key(q); });
        }
      }
    }
    {
      const std::string s = "top.fb";
      auto* f = &top.fb;
      for (int u = 0; u < k; ++u) {
        probe_bool(s, "in" + std::to_string(u) + "_valid", top.w_valid[u]);
        probe_bool(s, "in" + std::to_string(u) + "_ready", top.w_ready[u]);
      }
      probe_reg(s, "r_phase", 2, [f]() { return f->r_phase; });
      probe_reg(s, "r_pass", 16, [f]() { return f->r_pass; });
      if constexpr (!std::is_same_v<B, rtl::Blocks>) {  // (the SystemC writer's trace registers: not the RTL's ports)
        for (int b = 0; b < hw::FB_BANKS; ++b) {
          const std::string bn = "bank" + std::to_string(b) + "_";
          probe_reg(s, bn + "we", 1, [f, b]() { return f->r_we[b]; });
          probe_reg(s, bn + "word", hw::FB_BANK_WORD_BITS, [f, b]() { return f->r_word[b]; });
          probe_reg(s, bn + "data", hw::FB_WORD_BITS, [f, b]() { return f->r_data[b]; });
        }
      }
      probe_bool(s, "count_en", top.count_en);
      probe_bool(s, "pass_done", pass_done);
      probe_bool(s, "frame_done", frame_done);
    }
    {
      const std::string s = "top.readback";
      probe_bool(s, "valid", rb_valid);
      probe_bool(s, "ready", rb_ready);
      probe(s, "addr", 32, rb_data, [](const hw::ReadbackBeat& a) { return a.addr; });
    }
  }

  // The stream-phase clocks the busiest unit had work: the frame-buffer writer's stream clocks
  // less the clocks its decoder was idle (no chunk) or starved (bits not yet arrived).
  uint64_t demand_cycles() const {
    const uint64_t stream = top.fb.cycles_stream;
    uint64_t most = 0;
    for (int u = 0; u < units; ++u) {
      const hw::StageActivity& a = top.units[u].decoder.act;
      const uint64_t waited = std::min(stream, a.idle + a.starve);
      most = std::max(most, stream - waited);
    }
    return most;
  }

  // --- one frame -------------------------------------------------------------------------------
  Result frame(const dp::FrameRegs& regs, FrameBuffer& fb, const Options& opt, const dp::StreamView& enc) override {
    const uint64_t total = fb.key.size();
    if (total == 0 || total != uint64_t(4) * uint64_t(regs.half_w) * uint64_t(regs.half_h))
      throw Error("cycle model: the frame buffer (" + std::to_string(total) +
                  " samples) does not match the frame registers (W*S x H*S = " +
                  std::to_string(uint64_t(4) * uint64_t(regs.half_w) * uint64_t(regs.half_h)) + ")");
    const uint32_t ws = uint32_t(2 * regs.half_w), hs = uint32_t(2 * regs.half_h);
    if (uint32_t(fb.ws()) != ws || uint32_t(fb.hs()) != hs)
      throw Error("cycle model: the frame buffer is " + std::to_string(fb.ws()) + " x " + std::to_string(fb.hs()) +
                  " samples, the frame registers say " + std::to_string(ws) + " x " + std::to_string(hs));
    // Passes: bands of an even number of whole rows that fit the RAM (or the requested tile).
    const hw::FrameCfg c = frame_cfg(regs, enc.fmt, opt.fb_tile_samples, opt.clear_first, opt.fb_read_all);
    const uint32_t tile = c.tile_samples;
    std::fill(fb.key.begin(), fb.key.end(), dp::FB_EMPTY);
    packets_ = make_packets(enc);
    const bool cosim = opt.bus != nullptr;
    if (!opt.vcd.empty())  // (throws on a bad file or filter before anything runs)
      tracer.open(opt.vcd, opt.vcd_from, opt.vcd_to, opt.vcd_modules, period, &core.sink.released, &core.sink.t_release);
    const auto e0 = std::chrono::steady_clock::now();
    // One way in: the frame goes to the processor through its register map, as any platform's
    // host drives it (models/ip/processor_ip.hpp); the stream and the read-back through its
    // windows: from the bus model (co-simulation) or from memory (MapPort's feed).
    if (sc_core::sc_get_status() == sc_core::SC_ELABORATION) sc_run(sc_core::SC_ZERO_TIME);
    ip.keep_clock(cosim && opt.keep_clock);
    for (const auto& w : ip::frame_register_writes(regs, enc.fmt)) map.write32(w.first, w.second);
    map.write32(ip::reg::TILE_SAMPLES, opt.fb_tile_samples);
    map.write32(ip::reg::CTRL, ip::ctrl::START | (opt.clear_first ? ip::ctrl::CLEAR_FIRST : 0u) |
                                   (opt.fb_read_all ? ip::ctrl::READ_ALL : 0u) |
                                   (regs.coverage_exact ? ip::ctrl::COVERAGE_EXACT : 0u));
    if (!cosim) {
      // From memory the port never waits for a bus: no sleeping through idle clocks.
      core.sleep_when_idle(false);
      map.feed_bytes = packet_bytes(packets_, 1);
      map.feed_passes = c.passes;
      map.feed_error.clear();
      map.feed_ev.notify(sc_core::SC_ZERO_TIME);
    }
    sc_run(3 * period);  // (the first call elaborates) a few clocks in reset
    const auto w0 = std::chrono::steady_clock::now();
    const double c0 = thread_cpu_seconds();
    bus::FrameTiming ft;
    std::vector<uint8_t> bytes;
    if (cosim) {
      // One SystemC simulation: the bus model's host streams the packets' bytes (every pass) into
      // the AT target's bounded FIFO; its consumer writes each burst into the stream window
      // (CosimSink); the read-back reads the frame-buffer window into the host's frame buffer.
      // The bus host's sc_pause ends the segment.
      static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__, "the window's bytes are the keys' little-endian bytes");
      bytes = packet_bytes(packets_, c.passes);
      CosimSink cs(map, [this]() { return demand_cycles(); }, clock_mhz * 1e6);
      bus::TimingOptions to = opt.bus_timing;
      to.sink = &cs;
      to.stream_data = bytes.data();
      to.fb_data = reinterpret_cast<uint8_t*>(fb.key.data());
      ft = bus::simulate_frame(*opt.bus, bytes.size(), total * 8, to);
    } else {
      // Until the read-back sink sees frame_done (the clock stops there), in slices of 2^22 clocks:
      // a slice in which nothing moved anywhere is a deadlock, reported instead of hanging.
      uint64_t last = ~uint64_t(0);
      while (!core.sink.done) {
        sc_run(period * double(uint64_t(1) << 22));
        const uint64_t now = core.progress();
        if (!core.sink.done && now == last) {
          core.clk.stop();
          if (tracer.active()) tracer.close();
          throw Error("cycle model: the pipeline made no progress for 2^22 clocks (internal error)");
        }
        last = now;
      }
      if (!map.feed_error.empty()) throw Error(map.feed_error);
      map.read_frame_buffer(fb);
    }
    const auto w1 = std::chrono::steady_clock::now();
    core.clk.stop();  // an idle processor schedules nothing
    const double c1 = thread_cpu_seconds();
    Result r;
    r.cpu_seconds = c1 - c0;
    r.cosim = cosim;
    if (cosim) {
      r.bus = ft;
      r.port_bytes = bytes.size();
    }
    r.port_empty_cycles = core.port.empty_cycles;
    r.clocks_skipped = core.port.clocks_skipped;
    r.port_stall_cycles = core.port.stall_cycles;
    r.dispatch_wait_pass = top.dispatch.wait_pass;
    if (tracer.active()) r.vcd_bytes = tracer.close();
    const ReadbackSink& sink = core.sink;
    if (!sink.done) throw Error("cycle model: the simulation stopped before frame_done (internal error)");
    r.units = units;
    r.lanes = L;
    if (rtl) r.rtl_blocks = rtl::block_names();
    r.clock_mhz = clock_mhz;
    r.cycles = uint64_t((sink.t_done - sink.t_release) / period + 0.5);
    r.sim_seconds = double(r.cycles) / (clock_mhz * 1e6);
    r.wall_seconds = std::chrono::duration<double>(w1 - w0).count();
    r.elaboration_seconds = std::chrono::duration<double>(w0 - e0).count();
    r.passes = c.passes;
    r.tile_samples = tile;
    r.fb_ram_bits = hw::FB_RAM_BITS;
    const auto& f = top.fb;
    r.cycles_clear = f.cycles_clear;
    r.cycles_stream = f.cycles_stream;
    r.cycles_readback = f.cycles_readback;
    r.fb_writes = f.writes;
    r.fb_replaced = f.replaced;
    r.fb_conflict_cycles = f.conflict_cycles;
    r.fb_dropped_tile = f.dropped_tile;
    r.fb_combined = f.combined;
    r.fb_tiles_skipped = f.tiles_skipped;
    r.vertices_in = 0;
    for (int u = 0; u < units; ++u) r.vertices_in += top.units[u].decoder.vertices;
    dp::Counters& n = r.counters;
    const char* names[] = {"decoder", "vertex", "index", "splitter", "tn", "fact", "fb"};
    r.stages.resize(7);
    for (int s = 0; s < 7; ++s) r.stages[s].name = names[s];
    auto add = [&](StageStats& to, const hw::StageActivity& a) {
      to.in += a.in;
      to.out += a.out;
      to.stall += a.stall;
      to.idle += a.idle;
      to.starve += a.starve;
      to.cycles += r.cycles;
    };
    for (int u = 0; u < units; ++u) {
      const hw::Unit<L, B>& x = top.units[u];
      n.triangles_in += x.splitter.triangles_in;
      n.culled_near += x.splitter.culled_near;
      n.culled_degenerate += x.splitter.culled_degenerate + x.fact.culled_degenerate;
      n.triangles_split += x.splitter.triangles_split;
      n.split_limited += x.splitter.split_limited;
      n.split_children += x.splitter.split_children;
      n.off_screen += x.fact.off_screen;
      n.hits += x.fact.hits;
      n.exact_rejected += x.fact.exact_rejected;
      n.t_saturations += x.fact.t_saturations;
      n.index_saturations += x.fact.index_saturations;
      n.vertices_stage1 += x.vertex.vertices + x.splitter.split_vertices;
      if (x.splitter.max_depth > n.max_depth) n.max_depth = x.splitter.max_depth;
      r.splitter_child_cycles += x.splitter.child_cycles;
      std::vector<StageStats> pu(6);
      const hw::StageActivity* acts[] = {&x.decoder.act, &x.vertex.act, &x.index.act, &x.splitter.act, &x.tn.act,
                                         &x.fact.act};
      for (int s = 0; s < 6; ++s) {
        pu[s].name = names[s];
        add(pu[s], *acts[s]);
        add(r.stages[s], *acts[s]);
      }
      r.per_unit.push_back(pu);
    }
    add(r.stages[6], f.act);
    for (StageStats& s : r.stages) s.set_utilisation();
    for (auto& pu : r.per_unit)
      for (StageStats& s : pu) s.set_utilisation();
    return r;
  }
};

BenchBase* g_bench = nullptr;  // never destroyed: SystemC objects outlive main's statics otherwise

BenchBase* make_bench(const Options& opt) {
  if (opt.rtl) {
    rtl::check_config(opt.lanes, opt.units);
    return new Bench<1, rtl::Blocks>(opt.units, opt.clock_mhz);
  }
  switch (opt.lanes) {
    case 1: return new Bench<1>(opt.units, opt.clock_mhz);
    case 2: return new Bench<2>(opt.units, opt.clock_mhz);
    case 4: return new Bench<4>(opt.units, opt.clock_mhz);
    case 8: return new Bench<8>(opt.units, opt.clock_mhz);
    case 16: return new Bench<16>(opt.units, opt.clock_mhz);
    default: throw Error("--lanes must be 1, 2, 4, 8 or 16 (got " + std::to_string(opt.lanes) + ")");
  }
}

BenchBase& bench(const Options& opt) {
  if (opt.units < 1 || opt.units > hw::MAX_UNITS)
    throw Error("--units must be 1.." + std::to_string(hw::MAX_UNITS) + " (got " + std::to_string(opt.units) + ")");
  if (!(opt.clock_mhz > 0.0) || opt.clock_mhz > 1e5) throw Error("--clock-mhz must be in (0, 100000]");
  if (!g_bench) {
    if (sc_core::sc_get_status() != sc_core::SC_ELABORATION)
      throw Error("cycle model: SystemC has already elaborated another design in this process");
    setenv("SYSTEMC_DISABLE_COPYRIGHT_MESSAGE", "1", 0);  // before the kernel exists
    g_bench = make_bench(opt);
    bus::elaborate();  // the bus model's top too, so any frame may be co-simulated
  }
  BenchBase& b = *g_bench;
  if (b.units != opt.units || b.lanes != opt.lanes || b.clock_mhz != opt.clock_mhz || b.rtl != opt.rtl)
    throw Error("cycle model: this process elaborated the hardware with " + std::to_string(b.units) + " units, " +
                std::to_string(b.lanes) + " lanes at " + std::to_string(b.clock_mhz) + " MHz" +
                (b.rtl ? " as RTL" : "") + "; SystemC elaborates once per process, so run other settings in a new process");
  return b;
}
}  // namespace

Result run(const dp::FrameRegs& regs, const dp::StreamView& stream, FrameBuffer& fb, const Options& opt) {
  return bench(opt).frame(regs, fb, opt, stream);
}

bool elaborated(int* units, int* lanes, double* clock_mhz, bool* rtl) {
  if (!g_bench) return false;
  if (rtl) *rtl = g_bench->rtl;
  if (units) *units = g_bench->units;
  if (lanes) *lanes = g_bench->lanes;
  if (clock_mhz) *clock_mhz = g_bench->clock_mhz;
  return true;
}

uint64_t port_bytes(const dp::StreamView& stream) { return make_packets(stream).size() * BEAT_BYTES; }

uint64_t fb_ram_bits() { return hw::FB_RAM_BITS; }
uint32_t fb_capacity_samples() { return hw::FB_CAPACITY_SAMPLES; }

}  // namespace ptp::cycle

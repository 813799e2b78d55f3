#include "models/cycle/cycle_model.hpp"

#include <chrono>
#include <cstdlib>
#include <ctime>
#include <memory>

#include <systemc>

#include "hw/modules/top.hpp"
#include "models/cycle/gated_clock.hpp"
#include "models/bus/frame_timing.hpp"
#include "models/cycle/input_port.hpp"
#include "models/cycle/readback_sink.hpp"
#include "models/cycle/vcd_tracer.hpp"
#include "models/util/error.hpp"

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
  virtual ~BenchBase() = default;
  virtual Result frame(const dp::FrameRegs& regs, FrameBuffer& fb, const Options& opt, const dp::StreamView& enc) = 0;
};

// The bus model's consumer in a co-simulation: a burst's bytes go to the input port, and the
// bus target's consumer thread waits until the port has taken them (all but the beat it offers),
// so the bus's FIFO holds the rest; a read-back burst waits until the hardware has read back the
// rows it covers (their samples are then in the host's frame buffer) and carries their bytes.
struct CosimSink : bus::StreamSink {
  InputPort& port;
  ReadbackSink& rb;
  const FrameBuffer& fb;
  uint32_t ws;
  CosimSink(InputPort& p, ReadbackSink& r, const FrameBuffer& f, uint32_t w) : port(p), rb(r), fb(f), ws(w) {}
  double consume(const uint8_t* data, std::size_t bytes) override {
    if (!data) throw Error("cycle co-simulation: the bus must carry the stream's bytes");
    port.push(data, bytes);
    while (!port.drained()) sc_core::wait(port.drained_event());
    return 0.0;
  }
  void read_frame_buffer(uint64_t offset, uint8_t* dst, std::size_t bytes) override {
    if (bytes == 0) return;
    const uint64_t need_rows = (offset + bytes - 1) / 8 / ws + 1;
    while (!rb.done && rb.rows_done < need_rows) sc_core::wait(rb.progress_event());
    for (std::size_t i = 0; i < bytes; ++i) {
      const uint64_t a = offset + i;
      dst[i] = uint8_t(fb.key[a / 8] >> (8 * (a % 8)));
    }
  }
};

template <int L>
struct Bench : BenchBase {
  GatedClock clk;
  link<bool> rst;
  link<hw::FrameCfg> cfg;
  link<bool> in_valid, in_ready;
  link<hw::StreamBeat> in_data;
  link<bool> rb_valid, rb_ready, pass_done, frame_done;
  link<hw::ReadbackBeat> rb_data;
  hw::Top<L> top;
  InputPort port;
  ReadbackSink sink;
  VcdTracer tracer;
  sc_time period;
  bool started = false;
  std::vector<hw::StreamBeat> packets_;

  Bench(int k, double mhz)
      : clk("clk", sc_time(1e6 / mhz, sc_core::SC_PS)), rst("rst"), cfg("cfg"), in_valid("in_valid"),
        in_ready("in_ready"), in_data("in_data"), rb_valid("rb_valid"), rb_ready("rb_ready"),
        pass_done("pass_done"), frame_done("frame_done"), rb_data("rb_data"), top("top", k), port("port"),
        sink("sink"), tracer("tracer") {
    units = k;
    lanes = L;
    clock_mhz = mhz;
    period = clk.period();
    top.clk(clk.sig);
    top.rst(rst);
    top.cfg(cfg);
    port.clk(clk.sig);
    port.rst(rst);
    port.out_valid(in_valid);
    port.out_data(in_data);
    port.out_ready(in_ready);
    top.in_valid(in_valid);
    top.in_data(in_data);
    top.in_ready(in_ready);
    top.rb_valid(rb_valid);
    top.rb_data(rb_data);
    top.rb_ready(rb_ready);
    top.pass_done(pass_done);
    top.frame_done(frame_done);
    sink.clk(clk.sig);
    sink.rst(rst);
    sink.rb_valid(rb_valid);
    sink.rb_data(rb_data);
    sink.rb_ready(rb_ready);
    sink.frame_done(frame_done);
    tracer.clk(clk.sig);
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
      probe("top.port", "w0", 64, in_data, [](const hw::StreamBeat& a) { return a.w[0]; });
      probe("top.port", "w1", 64, in_data, [](const hw::StreamBeat& a) { return a.w[1]; });
      hw::StreamDispatch* d = &top.dispatch;
      probe_reg("top.dispatch", "r_target", 4, [d]() { return d->r_target; });
    }
    for (int u = 0; u < k; ++u) {
      const std::string us = "top.u_" + std::to_string(u);
      hw::Unit<L>& x = top.units[u];
      {  // the stream decoder
        const std::string s = us + ".decoder";
        hw::StreamDecoder* dec = &x.decoder;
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
          probe(s, "in_v" + std::to_string(q), V, x.d_data, [q](const hw::SrcVertex& a) { return a.v[q]; });
        probe(s, "in_first", 1, x.d_data, [](const hw::SrcVertex& a) { return a.first; });
        probe(s, "in_swap", 1, x.d_data, [](const hw::SrcVertex& a) { return a.swap; });
        probe(s, "in_eop", 1, x.d_data, [](const hw::SrcVertex& a) { return a.eop; });
        probe_bool(s, "out_valid", x.v_valid);
        probe_bool(s, "out_ready", x.v_ready);
        probe(s, "out_l", D, x.v_data, [](const hw::StageVertex& a) { return a.s.l; });
        probe(s, "out_d_z", D, x.v_data, [](const hw::StageVertex& a) { return a.s.d_z; });
        probe(s, "out_d_y", D, x.v_data, [](const hw::StageVertex& a) { return a.s.d_y; });
      }
      {
        const std::string s = us + ".index";
        probe_bool(s, "out_valid", x.i_valid);
        probe_bool(s, "out_ready", x.i_ready);
        probe(s, "out_n_z", N, x.i_data, [](const hw::StageVertex& a) { return a.idx.n_z; });
        probe(s, "out_n_y", N, x.i_data, [](const hw::StageVertex& a) { return a.idx.n_y; });
        probe(s, "out_first", 1, x.i_data, [](const hw::StageVertex& a) { return a.first; });
        probe(s, "out_eop", 1, x.i_data, [](const hw::StageVertex& a) { return a.eop; });
      }
      {
        const std::string s = us + ".splitter";
        hw::Splitter<L>* sp = &x.splitter;
        probe_bool(s, "out_valid", x.s_valid);
        probe_bool(s, "out_ready", x.s_ready);
        probe(s, "out_mask", L, x.s_hdr, [](const hw::SplitHeader& a) { return a.mask; });
        probe(s, "out_k0", 1, x.s_hdr, [](const hw::SplitHeader& a) { return a.k0; });
        probe(s, "out_eop", 1, x.s_hdr, [](const hw::SplitHeader& a) { return a.eop; });
        probe_reg(s, "r_busy", 1, [sp]() { return sp->r_busy; });
        probe_reg(s, "r_k", 4, [sp]() { return sp->r_k; });
        for (int q = 0; q < L; ++q)
          for (int c = 0; c < 3; ++c) {
            const std::string ln = "lane" + std::to_string(q) + "_";
            probe(s, ln + "n_z" + std::to_string(c), N, x.s_lane[q], [c](const hw::TriLane& a) { return a.idx[c].n_z; });
            probe(s, ln + "n_y" + std::to_string(c), N, x.s_lane[q], [c](const hw::TriLane& a) { return a.idx[c].n_y; });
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
                [q](const hw::TBundle<L>& a) { return a.lane[q].t; });
          probe(s, "lane" + std::to_string(q) + "_sat", 1, x.t_data,
                [q](const hw::TBundle<L>& a) { return a.lane[q].sat; });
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
          probe(s, ln + "addr", 32, top.w_data[u], [q](const hw::WBundle<L>& a) { return a.addr[q]; });
          probe(s, ln + "key", 64, top.w_data[u], [q](const hw::WBundle<L>& a) { return a.key[q]; });
        }
      }
    }
    {
      const std::string s = "top.fb";
      hw::FbWriter<L>* f = &top.fb;
      for (int u = 0; u < k; ++u) {
        probe_bool(s, "in" + std::to_string(u) + "_valid", top.w_valid[u]);
        probe_bool(s, "in" + std::to_string(u) + "_ready", top.w_ready[u]);
      }
      probe_reg(s, "r_phase", 2, [f]() { return f->r_phase; });
      probe_reg(s, "r_pass", 16, [f]() { return f->r_pass; });
      for (int b = 0; b < hw::FB_BANKS; ++b) {
        const std::string bn = "bank" + std::to_string(b) + "_";
        probe_reg(s, bn + "we", 1, [f, b]() { return f->r_we[b]; });
        probe_reg(s, bn + "word", hw::FB_BANK_WORD_BITS, [f, b]() { return f->r_word[b]; });
        probe_reg(s, bn + "data", hw::FB_WORD_BITS, [f, b]() { return f->r_data[b]; });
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

  // Everything that moves, summed: unchanged over a slice of clocks means a deadlock.
  uint64_t progress() const {
    uint64_t p = port.beats_sent + top.dispatch.act.out + top.fb.act.in + top.fb.writes + top.fb.beats + top.fb.cycles_clear;
    for (int u = 0; u < units; ++u) {
      const hw::Unit<L>& x = top.units[u];
      p += x.decoder.act.in + x.decoder.act.out + x.vertex.act.out + x.index.act.out + x.splitter.act.out + x.tn.act.out + x.fact.act.in;
    }
    return p;
  }

  // --- sleeping through idle clocks (co-simulation) ---------------------------------------------
  // Every block counts an idle clock (the decoders also a starved one) exactly when it is empty
  // and has nothing arriving: when each of them counted one in each of the last two clocks, the
  // decoders' FIFOs are empty and the port has nothing, the hardware stays as it is until the bus
  // delivers. The port then stops the clock; on waking the skipped clocks go to the counters
  // they would have gone to.
  uint64_t idle_sum() const {
    uint64_t s = top.dispatch.act.idle + top.fb.act.idle;
    for (int u = 0; u < units; ++u) {
      const hw::Unit<L>& x = top.units[u];
      s += x.decoder.act.idle + x.decoder.act.starve + x.vertex.act.idle + x.index.act.idle + x.splitter.act.idle +
           x.tn.act.idle + x.fact.act.idle;
    }
    return s;
  }
  uint64_t idle_last_ = 0, idle_tick_ = 0;
  int idle_run_ = 0;
  bool asleep_ok(uint64_t tick) {
    const uint64_t s = idle_sum(), blocks = 2 + 6 * uint64_t(units);
    const bool all = tick == idle_tick_ + 1 && s - idle_last_ == blocks;
    idle_last_ = s;
    idle_tick_ = tick;
    idle_run_ = all ? idle_run_ + 1 : 0;
    if (idle_run_ < 2) return false;
    for (int u = 0; u < units; ++u)
      if (top.units[u].decoder.r_level != 0) return false;
    return true;
  }
  void woke(uint64_t n) {
    top.dispatch.act.idle += n;
    top.fb.act.idle += n;
    top.fb.cycles_stream += n;  // (the writer counts idle clocks only in the stream phase)
    for (int u = 0; u < units; ++u) {
      hw::Unit<L>& x = top.units[u];
      if (x.decoder.r_phase == hw::StreamDecoder::DESC) x.decoder.act.idle += n;
      else x.decoder.act.starve += n;
      x.vertex.act.idle += n;
      x.index.act.idle += n;
      x.splitter.act.idle += n;
      x.tn.act.idle += n;
      x.fact.act.idle += n;
    }
    idle_run_ = 0;
    idle_tick_ = 0;
  }

  // --- one frame -------------------------------------------------------------------------------
  Result frame(const dp::FrameRegs& regs, FrameBuffer& fb, const Options& opt, const dp::StreamView& enc) override {
    const uint64_t total = fb.key.size();
    if (total == 0 || total != uint64_t(4) * uint64_t(regs.half_w) * uint64_t(regs.half_h))
      throw Error("cycle model: the frame buffer (" + std::to_string(total) +
                  " samples) does not match the frame registers (W*S x H*S = " +
                  std::to_string(uint64_t(4) * uint64_t(regs.half_w) * uint64_t(regs.half_h)) + ")");
    if (total >= (uint64_t(1) << 32)) throw Error("cycle model: frames of 2^32 samples or more are not supported");
    // Passes: bands of an even number of whole rows that fit the RAM (or the requested tile).
    const uint32_t ws = uint32_t(2 * regs.half_w), hs = uint32_t(2 * regs.half_h);
    if (uint32_t(fb.ws()) != ws || uint32_t(fb.hs()) != hs)
      throw Error("cycle model: the frame buffer is " + std::to_string(fb.ws()) + " x " + std::to_string(fb.hs()) +
                  " samples, the frame registers say " + std::to_string(ws) + " x " + std::to_string(hs));
    const uint32_t want = opt.fb_tile_samples ? opt.fb_tile_samples : hw::FB_CAPACITY_SAMPLES;
    if (want > hw::FB_CAPACITY_SAMPLES)
      throw Error("cycle model: the frame-buffer tile can hold at most " + std::to_string(hw::FB_CAPACITY_SAMPLES) +
                  " samples (the on-chip RAM)");
    uint32_t tile_rows = (want / ws) & ~1u;
    if (tile_rows < 2)
      throw Error("cycle model: a frame-buffer tile of " + std::to_string(want) + " samples holds less than two rows of " +
                  std::to_string(ws) + " samples");
    if (tile_rows > hs) tile_rows = hs;
    hw::FrameCfg c;
    c.regs = regs;
    c.total_samples = uint32_t(total);
    c.ws = ws;
    c.hs = hs;
    c.ws_magic = hw::fb_row_magic(ws);
    c.ws2_magic = hw::fb_row_magic(ws / 2);
    c.tile_rows = tile_rows;
    c.tile_samples = tile_rows * ws;
    c.passes = (hs + tile_rows - 1) / tile_rows;
    const uint32_t tile = c.tile_samples;
    c.clear_first = opt.clear_first;
    c.read_all = opt.fb_read_all;
    c.fmt = enc.fmt;
    std::fill(fb.key.begin(), fb.key.end(), dp::FB_EMPTY);
    packets_ = make_packets(enc);
    const bool cosim = opt.bus != nullptr;
    if (cosim) port.feed_bus();
    else port.feed_memory(&packets_, c.passes);
    idle_run_ = 0;
    idle_tick_ = 0;
    if (cosim && !opt.keep_clock)
      port.sleep_when_idle(&clk, [this](uint64_t t) { return asleep_ok(t); }, [this](uint64_t n) { woke(n); });
    else
      port.sleep_when_idle(nullptr, nullptr, nullptr);
    sink.arm(&fb);
    sink.pause_at_done = !cosim;  // co-simulation: the bus host ends the simulation segment
    sink.stop_clock = cosim && !opt.keep_clock ? &clk : nullptr;
    if (!opt.vcd.empty())  // (throws on a bad file or filter before anything runs)
      tracer.open(opt.vcd, opt.vcd_from, opt.vcd_to, opt.vcd_modules, period, &sink.released, &sink.t_release);
    cfg.write(c);
    rst.write(true);
    clk.start();
    const auto e0 = std::chrono::steady_clock::now();
    sc_core::sc_start(3 * period);  // (the first call elaborates) a few clocks in reset
    const auto w0 = std::chrono::steady_clock::now();
    const double c0 = thread_cpu_seconds();
    rst.write(false);
    bus::FrameTiming ft;
    std::vector<uint8_t> bytes;
    if (cosim) {
      // One SystemC simulation: the bus model's host streams the packets' bytes (every pass) into
      // the AT target's bounded FIFO; its consumer hands each burst to the input port and waits
      // until the port has taken it (CosimSink); the read-back requests wait for the rows the
      // hardware has read back. The bus host's sc_pause ends the segment.
      bytes = packet_bytes(packets_, c.passes);
      CosimSink cs(port, sink, fb, ws);
      bus::TimingOptions to = opt.bus_timing;
      to.sink = &cs;
      to.stream_data = bytes.data();
      to.fb_data = nullptr;
      ft = bus::simulate_frame(*opt.bus, bytes.size(), total * 8, to);
    } else {
      // Until the read-back sink sees frame_done (it pauses the simulation there), in slices of 2^22
      // clocks: a slice in which nothing moved anywhere is a deadlock, reported instead of hanging.
      uint64_t last = ~uint64_t(0);
      while (!sink.done) {
        sc_core::sc_start(period * double(uint64_t(1) << 22));
        const uint64_t now = progress();
        if (!sink.done && now == last) {
          clk.stop();
          if (tracer.active()) tracer.close();
          throw Error("cycle model: the pipeline made no progress for 2^22 clocks (internal error)");
        }
        last = now;
      }
    }
    const auto w1 = std::chrono::steady_clock::now();
    clk.stop();  // an idle processor schedules nothing
    const double c1 = thread_cpu_seconds();
    Result r;
    r.cpu_seconds = c1 - c0;
    r.cosim = cosim;
    if (cosim) {
      r.bus = ft;
      r.port_bytes = bytes.size();
    }
    r.port_empty_cycles = port.empty_cycles;
    r.clocks_skipped = port.clocks_skipped;
    r.port_stall_cycles = port.stall_cycles;
    r.dispatch_wait_pass = top.dispatch.wait_pass;
    if (tracer.active()) r.vcd_bytes = tracer.close();
    if (!sink.done) throw Error("cycle model: the simulation stopped before frame_done (internal error)");
    r.units = units;
    r.lanes = L;
    r.clock_mhz = clock_mhz;
    r.cycles = uint64_t((sink.t_done - sink.t_release) / period + 0.5);
    r.sim_seconds = double(r.cycles) / (clock_mhz * 1e6);
    r.wall_seconds = std::chrono::duration<double>(w1 - w0).count();
    r.elaboration_seconds = std::chrono::duration<double>(w0 - e0).count();
    r.passes = c.passes;
    r.tile_samples = tile;
    r.fb_ram_bits = hw::FB_RAM_BITS;
    const hw::FbWriter<L>& f = top.fb;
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
      const hw::Unit<L>& x = top.units[u];
      n.triangles_in += x.splitter.triangles_in;
      n.culled_near += x.splitter.culled_near;
      n.culled_degenerate += x.splitter.culled_degenerate + x.fact.culled_degenerate;
      n.triangles_split += x.splitter.triangles_split;
      n.split_limited += x.splitter.split_limited;
      n.split_children += x.splitter.split_children;
      n.off_screen += x.fact.off_screen;
      n.hits += x.fact.hits;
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
    auto util = [](StageStats& s) {
      s.utilisation = s.cycles ? double(s.cycles - std::min(s.cycles, s.idle)) / double(s.cycles) : 0.0;
    };
    for (StageStats& s : r.stages) util(s);
    for (auto& pu : r.per_unit)
      for (StageStats& s : pu) util(s);
    return r;
  }
};

BenchBase* g_bench = nullptr;  // never destroyed: SystemC objects outlive main's statics otherwise

BenchBase* make_bench(const Options& opt) {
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
  if (b.units != opt.units || b.lanes != opt.lanes || b.clock_mhz != opt.clock_mhz)
    throw Error("cycle model: this process elaborated the hardware with " + std::to_string(b.units) + " units, " +
                std::to_string(b.lanes) + " lanes at " + std::to_string(b.clock_mhz) +
                " MHz; SystemC elaborates once per process, so run other settings in a new process");
  return b;
}
}  // namespace

Result run(const dp::FrameRegs& regs, const dp::StreamView& stream, FrameBuffer& fb, const Options& opt) {
  return bench(opt).frame(regs, fb, opt, stream);
}

bool elaborated(int* units, int* lanes, double* clock_mhz) {
  if (!g_bench) return false;
  if (units) *units = g_bench->units;
  if (lanes) *lanes = g_bench->lanes;
  if (clock_mhz) *clock_mhz = g_bench->clock_mhz;
  return true;
}

uint64_t port_bytes(const dp::StreamView& stream) { return make_packets(stream).size() * BEAT_BYTES; }

uint64_t fb_ram_bits() { return hw::FB_RAM_BITS; }
uint32_t fb_capacity_samples() { return hw::FB_CAPACITY_SAMPLES; }

}  // namespace ptp::cycle

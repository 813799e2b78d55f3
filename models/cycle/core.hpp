#pragma once
// The processor core as the simulation sees it: hw::Top (K units, the dispatcher, the frame
// buffer) with its gated clock, reset and configuration signals, the input port that offers the
// host's packets one beat per clock, and the read-back sink that unpacks the frame buffer. The
// cycle model (cycle_model.cpp) and the TLM-2.0 target (models/ip/processor_ip.hpp) both hold one:
// the same hardware and the same glue, driven from memory, from the bus model, or through the
// target's register map.
#include <cstdint>
#include <string>
#include <vector>

#include <systemc>

#include "hw/modules/top.hpp"
#include "models/cycle/gated_clock.hpp"
#include "models/cycle/input_port.hpp"
#include "models/cycle/readback_sink.hpp"
#include "models/fb/framebuffer.hpp"
#include "models/util/error.hpp"

namespace ptp::cycle {

// The per-frame configuration the host's registers amount to (docs/hw.md "Tiling"): the frame
// registers, the sample grid, the passes of a frame larger than the RAM. Throws ptp::Error naming
// the problem (sizes that do not fit, a tile of less than two rows).
inline hw::FrameCfg frame_cfg(const dp::FrameRegs& regs, const dp::StreamFormat& fmt, uint32_t tile_samples,
                              bool clear_first, bool read_all) {
  if (regs.half_w <= 0 || regs.half_h <= 0)
    throw Error("cycle model: the frame size must be positive (W*S/2 = " + std::to_string(regs.half_w) +
                ", H*S/2 = " + std::to_string(regs.half_h) + ")");
  const uint64_t total = uint64_t(4) * uint64_t(regs.half_w) * uint64_t(regs.half_h);
  if (total >= (uint64_t(1) << 32)) throw Error("cycle model: frames of 2^32 samples or more are not supported");
  const uint32_t ws = uint32_t(2 * regs.half_w), hs = uint32_t(2 * regs.half_h);
  const uint32_t want = tile_samples ? tile_samples : hw::FB_CAPACITY_SAMPLES;
  if (want > hw::FB_CAPACITY_SAMPLES)
    throw Error("cycle model: the frame-buffer tile can hold at most " + std::to_string(hw::FB_CAPACITY_SAMPLES) +
                " samples (the on-chip RAM)");
  uint32_t tile_rows = (want / ws) & ~1u;
  if (tile_rows < 2)
    throw Error("cycle model: a frame-buffer tile of " + std::to_string(want) + " samples holds less than two rows of " +
                std::to_string(ws) + " samples");
  if (tile_rows > hs) tile_rows = hs;
  hw::FrameCfg c;
  c.set_regs(regs);
  c.total_samples = uint32_t(total);
  c.ws = ws;
  c.hs = hs;
  c.ws_magic = hw::fb_row_magic(ws);
  c.ws2_magic = hw::fb_row_magic(ws / 2);
  c.tile_rows = tile_rows;
  c.tile_samples = tile_rows * ws;
  c.passes = (hs + tile_rows - 1) / tile_rows;
  c.clear_first = clear_first;
  c.read_all = read_all;
  c.set_fmt(fmt);
  return c;
}

// What the holders of a core reach without knowing its lane count.
struct CoreBase {
  virtual ~CoreBase() = default;
  virtual GatedClock& clock() = 0;
  virtual hw::link<bool>& reset() = 0;
  virtual hw::link<hw::FrameCfg>& config() = 0;
  virtual hw::link<bool>& frame_done() = 0;
  virtual InputPort& input() = 0;
  virtual ReadbackSink& readback() = 0;
  virtual int units() const = 0;
  virtual int lanes() const = 0;
  // Everything that moves, summed: unchanged over a slice of clocks means a deadlock.
  virtual uint64_t progress() const = 0;
  // Co-simulation: stop the clock while the whole processor is empty and the port waits for
  // the bus (docs/hw.md "What the simulator skips"), or keep it running.
  virtual void sleep_when_idle(bool on) = 0;
};

// B: the blocks of a unit (hw::ScBlocks, or models/rtl's Verilated RTL).
template <int L, class B = hw::ScBlocks<L>>
struct Core : CoreBase {
  GatedClock clk;
  hw::link<bool> rst;
  hw::link<hw::FrameCfg> cfg;
  hw::link<bool> in_valid, in_ready;
  hw::link<hw::StreamBeat> in_data;
  hw::link<bool> rb_valid, rb_ready, pass_done, done;
  hw::link<hw::ReadbackBeat> rb_data;
  hw::Top<L, B> top;
  InputPort port;
  ReadbackSink sink;
  int k = 1;

  Core(int units, double mhz)
      : clk("clk", sc_core::sc_time(1e6 / mhz, sc_core::SC_PS)), rst("rst"), cfg("cfg"), in_valid("in_valid"),
        in_ready("in_ready"), in_data("in_data"), rb_valid("rb_valid"), rb_ready("rb_ready"), pass_done("pass_done"),
        done("frame_done"), rb_data("rb_data"), top("top", units), port("port"), sink("sink"), k(units) {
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
    top.frame_done(done);
    sink.clk(clk.sig);
    sink.rst(rst);
    sink.rb_valid(rb_valid);
    sink.rb_data(rb_data);
    sink.rb_ready(rb_ready);
    sink.frame_done(done);
  }

  GatedClock& clock() override { return clk; }
  hw::link<bool>& reset() override { return rst; }
  hw::link<hw::FrameCfg>& config() override { return cfg; }
  hw::link<bool>& frame_done() override { return done; }
  InputPort& input() override { return port; }
  ReadbackSink& readback() override { return sink; }
  int units() const override { return k; }
  int lanes() const override { return L; }

  uint64_t progress() const override {
    uint64_t p = port.beats_sent + top.dispatch.act.out + top.fb.act.in + top.fb.writes + top.fb.beats + top.fb.cycles_clear;
    for (int u = 0; u < k; ++u) {
      const hw::Unit<L, B>& x = top.units[u];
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
    for (int u = 0; u < k; ++u) {
      const hw::Unit<L, B>& x = top.units[u];
      s += x.decoder.act.idle + x.decoder.act.starve + x.vertex.act.idle + x.index.act.idle + x.splitter.act.idle +
           x.tn.act.idle + x.fact.act.idle;
    }
    return s;
  }
  uint64_t idle_last_ = 0, idle_tick_ = 0;
  int idle_run_ = 0;
  bool asleep_ok(uint64_t tick) {
    const uint64_t s = idle_sum(), blocks = 2 + 6 * uint64_t(k);
    const bool all = tick == idle_tick_ + 1 && s - idle_last_ == blocks;
    idle_last_ = s;
    idle_tick_ = tick;
    idle_run_ = all ? idle_run_ + 1 : 0;
    if (idle_run_ < 2) return false;
    for (int u = 0; u < k; ++u)
      if (top.units[u].decoder.r_level != 0) return false;
    return true;
  }
  void woke(uint64_t n) {
    top.dispatch.act.idle += n;
    top.fb.act.idle += n;
    top.fb.cycles_stream += n;  // (the writer counts idle clocks only in the stream phase)
    for (int u = 0; u < k; ++u) {
      hw::Unit<L, B>& x = top.units[u];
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
  void sleep_when_idle(bool on) override {
    idle_run_ = 0;
    idle_tick_ = 0;
    if (on)
      port.sleep_when_idle(&clk, [this](uint64_t t) { return asleep_ok(t); }, [this](uint64_t n) { woke(n); });
    else
      port.sleep_when_idle(nullptr, nullptr, nullptr);
  }
};

}  // namespace ptp::cycle

// How fast one Fig. 3 block simulates inside SystemC three ways (docs/hw.md "--model rtl", why
// Verilator --cc): the SystemC module (hw::VertexUnit), its RTL as Verilator --cc output clocked
// from one SC_METHOD (rtl::VertexUnit, models/rtl, what --model rtl uses), and its RTL as Verilator
// --sc output (an sc_module with one port per record field; built with -DPTP_RTL_SPEED_SC). A
// vertex is offered every clock and the output taken every clock; prints the CPU seconds of
// N clocks (after a reset) and the clocks per CPU second.
// Usage: rtl_speed systemc|cc [CLOCKS], rtl_speed_sc [CLOCKS] (scripts/rtl_speed/run.sh builds both)
#if PTP_RTL_SPEED_SC
#include "Vvu_sc.h"
#endif
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <string>

#include <systemc>

#include "hw/modules/channels.hpp"
#include "hw/modules/vertex_unit.hpp"
#if !PTP_RTL_SPEED_SC
#include "models/rtl/rtl_blocks.hpp"
#endif

using namespace sc_core;
using ptp::hw::SrcVertex;
using ptp::hw::StageVertex;

namespace {
double cpu() {
  timespec ts;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

// A frame's registers (any values: the block's work per vertex does not depend on them).
ptp::hw::FrameCfg frame() {
  ptp::hw::FrameCfg c;
  c.h0 = 123456789;
  c.h1 = -98765432;
  c.h2 = 5555555;
  c.n_z0 = 1 << 20;
  c.n_z1 = 3 << 18;
  c.n_z2 = -(1 << 19);
  c.n_y0 = 7 << 17;
  c.n_y1 = -(5 << 16);
  c.n_y2 = 1 << 21;
  c.f0 = 1 << 22;
  c.f1 = -(1 << 20);
  c.f2 = 3 << 21;
  c.l_near = 1;
  c.half_w = 320;
  c.half_h = 240;
  return c;
}

// Offers a new vertex every clock it can (in_valid high throughout).
struct Source : sc_module {
  sc_in<bool> clk;
  sc_out<SrcVertex> out;
  uint32_t n = 0;
  SC_HAS_PROCESS(Source);
  explicit Source(sc_module_name m) : sc_module(m) {
    SC_METHOD(tick);
    sensitive << clk.pos();
    dont_initialize();
  }
  void tick() {
    SrcVertex v;
    v.v0 = int32_t(n * 7);
    v.v1 = int32_t(n * 13);
    v.v2 = int32_t(n * 29);
    v.first = (n & 7) == 0;
    ++n;
    out.write(v);
  }
};

#if PTP_RTL_SPEED_SC
// The --sc model's ports are the records' fields: the record signals go to them field by field.
struct Split : sc_module {
  sc_in<SrcVertex> in;
  sc_out<uint32_t> v0, v1, v2;
  sc_out<bool> first, swap, eop;
  SC_HAS_PROCESS(Split);
  explicit Split(sc_module_name m) : sc_module(m) {
    SC_METHOD(go);
    sensitive << in;
  }
  void go() {
    const SrcVertex x = in.read();
    v0.write(uint32_t(x.v0));
    v1.write(uint32_t(x.v1));
    v2.write(uint32_t(x.v2));
    first.write(x.first);
    swap.write(x.swap);
    eop.write(x.eop);
  }
};
#endif
}  // namespace

int sc_main(int argc, char** argv) {
#if PTP_RTL_SPEED_SC
  const int a = 1;
#else
  const int a = 2;
  const bool use_rtl = argc > 1 && std::string(argv[1]) == "cc";
#endif
  const uint64_t clocks = argc > a ? std::strtoull(argv[a], nullptr, 10) : 1000000;
  sc_clock clk("clk", 5, SC_NS);
  sc_signal<bool> rst("rst"), count_en("count_en"), in_valid("in_valid"), in_ready("in_ready"),
      out_valid("out_valid"), out_ready("out_ready");
  sc_signal<SrcVertex> in_data("in_data");
  Source src("src");
  src.clk(clk);
  src.out(in_data);
#if PTP_RTL_SPEED_SC
  const char* what = "verilator --sc";
  Vvu_sc dut("dut");
  Split split("split");
  split.in(in_data);
  // every port of the model, one signal each (the frame registers constant)
#define SIG(T, p) sc_signal<T> s_##p(#p); dut.p(s_##p);
  SIG(bool, in_data_first) SIG(bool, in_data_swap) SIG(bool, in_data_eop)
  SIG(uint32_t, in_data_v0) SIG(uint32_t, in_data_v1) SIG(uint32_t, in_data_v2)
  split.v0(s_in_data_v0); split.v1(s_in_data_v1); split.v2(s_in_data_v2);
  split.first(s_in_data_first); split.swap(s_in_data_swap); split.eop(s_in_data_eop);
  SIG(uint32_t, out_data_v0) SIG(uint32_t, out_data_v1) SIG(uint32_t, out_data_v2)
  SIG(uint64_t, out_data_r0) SIG(uint64_t, out_data_r1) SIG(uint64_t, out_data_r2)
  SIG(uint64_t, out_data_l) SIG(uint64_t, out_data_d_z) SIG(uint64_t, out_data_d_y)
  SIG(uint32_t, out_data_n_z) SIG(uint32_t, out_data_n_y)
  SIG(bool, out_data_first) SIG(bool, out_data_swap) SIG(bool, out_data_eop)
  const ptp::hw::FrameCfg c = frame();
#define CFG(T, f) sc_signal<T> s_cfg_##f("cfg_" #f); dut.cfg_##f(s_cfg_##f); s_cfg_##f.write(T(c.f));
  CFG(uint64_t, h0) CFG(uint64_t, h1) CFG(uint64_t, h2) CFG(uint64_t, n_z0) CFG(uint64_t, n_z1) CFG(uint64_t, n_z2)
  CFG(uint64_t, n_y0) CFG(uint64_t, n_y1) CFG(uint64_t, n_y2) CFG(uint64_t, f0) CFG(uint64_t, f1) CFG(uint64_t, f2)
  CFG(uint64_t, l_near) CFG(uint32_t, half_w) CFG(uint32_t, half_h) CFG(uint32_t, t_shift) CFG(uint32_t, k_max)
  CFG(uint32_t, coverage_exact) CFG(uint32_t, n_v) CFG(uint32_t, n_off) CFG(uint32_t, base0) CFG(uint32_t, base1)
  CFG(uint32_t, base2) CFG(uint32_t, res_w0) CFG(uint32_t, res_w1) CFG(uint32_t, res_w2) CFG(uint32_t, res_w3)
  CFG(uint32_t, reuse_code) CFG(uint32_t, total_samples) CFG(uint32_t, ws) CFG(uint32_t, hs)
  CFG(uint64_t, ws_magic) CFG(uint64_t, ws2_magic) CFG(uint32_t, tile_rows) CFG(uint32_t, tile_samples)
  CFG(uint32_t, passes) CFG(bool, clear_first) CFG(bool, read_all)
  dut.clk(clk);
  dut.rst(rst);
  dut.count_en(count_en);
  dut.in_valid(in_valid);
  dut.in_ready(in_ready);
  dut.out_valid(out_valid);
  dut.out_ready(out_ready);
#else
  sc_signal<ptp::hw::FrameCfg> cfg("cfg");
  sc_signal<StageVertex> out_data("out_data");
  cfg.write(frame());
  const char* what = use_rtl ? "verilator --cc (models/rtl)" : "SystemC module";
  sc_module* dut_p = nullptr;
  auto bind = [&](auto& d) {
    d.clk(clk);
    d.rst(rst);
    d.cfg(cfg);
    d.count_en(count_en);
    d.in_valid(in_valid);
    d.in_ready(in_ready);
    d.out_valid(out_valid);
    d.out_ready(out_ready);
    d.in_data(in_data);
    d.out_data(out_data);
  };
  if (use_rtl) {
    auto* d = new ptp::rtl::VertexUnit("dut");
    bind(*d);
    dut_p = d;
  } else {
    auto* d = new ptp::hw::VertexUnit("dut");
    bind(*d);
    dut_p = d;
  }
  (void)dut_p;
#endif
  in_valid.write(true);
  out_ready.write(true);
  count_en.write(true);
  rst.write(true);
  sc_start(sc_time(10, SC_NS));  // two clocks in reset
  rst.write(false);
  const double c0 = cpu();
  sc_start(sc_time(5.0 * double(clocks), SC_NS));
  const double s = cpu() - c0;
  std::printf("%s: %llu clocks in %.3f CPU s, %.3g clocks per CPU s\n", what, (unsigned long long)clocks, s,
              double(clocks) / s);
  return 0;
}

// Per-module testbenches: each block of hw/modules alone, driven with random inputs through
// drivers that withhold valid at random and monitors that withhold ready at random, every output
// checked against a golden model written with the software forms of hw/datapath (dp::ray_index,
// dp::split_depth, ...), and the handshake checked: a held output (valid, not ready) must stay
// valid and unchanged until it is taken.
#include <algorithm>
#include <cmath>
#include <deque>
#include <functional>
#include <map>
#include <random>
#include <sstream>
#include <vector>

#include <systemc>

#include "host/camera.hpp"
#include "host/encode.hpp"
#include "hw/datapath/processor.hpp"
#include "hw/modules/decoder.hpp"
#include "hw/modules/dispatch.hpp"
#include "hw/modules/fact_unit.hpp"
#include "hw/modules/fb_writer.hpp"
#include "hw/modules/index_unit.hpp"
#include "hw/modules/splitter.hpp"
#include "hw/modules/tn_unit.hpp"
#include "hw/modules/vertex_unit.hpp"
#include "models/cycle/input_port.hpp"
#include "models/cycle/readback_sink.hpp"
#include "models/util/error.hpp"
#include "models/util/sc_run.hpp"
#include "tb/cycle/cycle_tb.hpp"
#include "tb/cycle/decoder_golden.hpp"

namespace ptp::cycle_tb {

namespace {
using namespace sc_core;
using nlohmann::json;

// ---- generic random-stall driver and monitor -----------------------------------------------------
template <class T>
struct Driver : sc_module {
  sc_in<bool> clk, rst;
  sc_out<bool> valid;
  sc_out<T> data;
  sc_in<bool> ready;
  std::vector<T> items;
  std::size_t next = 0;
  double p_idle = 0.3;
  std::mt19937_64 rng;
  bool v = false;
  uint64_t sent = 0;
  SC_HAS_PROCESS(Driver);
  Driver(sc_module_name n, uint64_t seed) : sc_module(n), rng(seed) {
    SC_METHOD(tick);
    sensitive << clk.pos();
    dont_initialize();
  }
  void tick() {
    if (rst.read()) {
      v = false;
      valid.write(false);
      return;
    }
    if (v && ready.read()) {
      v = false;
      ++next;
      ++sent;
    }
    if (!v && next < items.size() && std::uniform_real_distribution<double>(0, 1)(rng) >= p_idle) {
      data.write(items[next]);
      v = true;
    }
    valid.write(v);
  }
  bool done() const { return next >= items.size() && !v; }
};

template <class T>
struct Monitor : sc_module {
  sc_in<bool> clk, rst;
  sc_in<bool> valid;
  sc_in<T> data;
  sc_out<bool> ready;
  std::vector<T> got;
  double p_stall = 0.3;
  std::mt19937_64 rng;
  bool r = false, held = false;
  T held_data{};
  uint64_t protocol_errors = 0, stall_cycles = 0;
  SC_HAS_PROCESS(Monitor);
  Monitor(sc_module_name n, uint64_t seed) : sc_module(n), rng(seed) {
    SC_METHOD(tick);
    sensitive << clk.pos();
    dont_initialize();
  }
  void tick() {
    if (rst.read()) {
      r = held = false;
      ready.write(false);
      return;
    }
    const bool vv = valid.read();
    if (held && (!vv || !(data.read() == held_data))) ++protocol_errors;  // a held output changed
    if (vv && r) got.push_back(data.read());
    held = vv && !r;
    if (held) {
      held_data = data.read();
      ++stall_cycles;
    }
    r = std::uniform_real_distribution<double>(0, 1)(rng) >= p_stall;
    ready.write(r);
  }
};

struct Clocked {
  sc_clock clk{"clk", sc_time(5, SC_NS)};
  sc_signal<bool> rst{"rst"};
  sc_signal<hw::FrameCfg> cfg{"cfg"};
  sc_signal<bool> count_en{"count_en"};
};

// A block with one valid/ready input channel and one output channel, between a driver and a
// monitor that stall at random, on the common clock, reset and frame registers (the set-up of the
// vertex, index and fact testbenches).
// Lifetime: SystemC elaborates once per process and its objects must not be destroyed while the
// simulation is only paused (the kernel keeps their processes and events), so a bench is created
// once with new and never deleted. It is a module and owns all its parts as members: the kernel's
// object hierarchy (sc_get_top_level_objects) holds a pointer to it until the process ends, so it
// stays reachable and LeakSanitizer has nothing to report, without any suppression.
template <class Dut, class In, class Out>
struct ChannelBench : sc_module {
  Clocked c;
  Dut dut;
  Driver<In> drv;
  Monitor<Out> mon;
  sc_signal<bool> iv{"iv"}, ir{"ir"}, ov{"ov"}, orr{"or"};
  sc_signal<In> id{"id"};
  sc_signal<Out> od{"od"};
  ChannelBench(sc_module_name n, const char* dut_name, uint64_t seed)
      : sc_module(n), dut(dut_name), drv("drv", seed + 1), mon("mon", seed + 2) {
    dut.clk(c.clk); dut.rst(c.rst); dut.cfg(c.cfg); dut.count_en(c.count_en);
    dut.in_valid(iv); dut.in_data(id); dut.in_ready(ir); dut.out_valid(ov); dut.out_data(od); dut.out_ready(orr);
    drv.clk(c.clk); drv.rst(c.rst); drv.valid(iv); drv.data(id); drv.ready(ir);
    mon.clk(c.clk); mon.rst(c.rst); mon.valid(ov); mon.data(od); mon.ready(orr);
  }
};

// Runs until done() or the cycle limit; returns cycles.
uint64_t run_until(Clocked& c, const std::function<bool()>& done, uint64_t limit) {
  c.rst.write(true);
  sc_run(sc_time(15, SC_NS));
  c.rst.write(false);
  uint64_t cyc = 0;
  while (!done() && cyc < limit) {
    sc_run(sc_time(5 * 64, SC_NS));
    cyc += 64;
  }
  sc_run(sc_time(5 * 64, SC_NS));  // drain
  return cyc;
}

// ---- random frames and vertices ---------------------------------------------------------------
// A camera at ~2000 grid units from the origin looking at it; 64 x 48 pixels, S in {1, 2, 4}.
dp::FrameRegs random_frame(std::mt19937_64& rng, int k_max) {
  host::CameraSpec cam;
  cam.width = 64;
  cam.height = 48;
  const int s_choice[] = {1, 4, 16};
  cam.n_sub = s_choice[rng() % 3];
  std::uniform_real_distribution<double> u(-1, 1);
  cam.eye = {300 * u(rng), 300 * u(rng), 2000 + 200 * u(rng)};
  cam.view = glm::dvec3(0, 0, 0) - cam.eye + glm::dvec3(100 * u(rng), 100 * u(rng), 0);
  cam.fov_deg = 30 + 30 * (u(rng) + 1);
  host::FrameOptions fo;
  fo.near = 250;
  fo.k_max = k_max;
  fo.object_radius = 3000;
  return host::make_frame(cam, host::ObjectTransform{}, fo).regs;
}

// Strips of random triangles near the origin, of every size from sub-pixel to a few pixels, with
// repeated vertices (degenerate triangles) and a few strips through the near plane.
struct TestStrip {
  std::vector<std::array<int32_t, 3>> v;
  std::vector<bool> swap;  // per vertex (steps)
};
std::vector<TestStrip> random_strips(std::mt19937_64& rng, const dp::FrameRegs& g, std::size_t vertices) {
  std::vector<TestStrip> out;
  std::size_t n = 0;
  // the eye in grid units (for the near strips)
  const int32_t eye[3] = {int32_t(g.h[0] >> dp::H.frac_bits), int32_t(g.h[1] >> dp::H.frac_bits),
                          int32_t(g.h[2] >> dp::H.frac_bits)};
  while (n < vertices) {
    TestStrip s;
    const int len = 3 + int(rng() % 40);
    const int scale = 1 << (rng() % 7 + (rng() % 10 == 0 ? 4 : 0));  // step 1..64 grid units, a few to 1024
    const bool near = rng() % 12 == 0;
    std::array<int32_t, 3> p;
    for (int q = 0; q < 3; ++q) p[q] = near ? eye[q] + int32_t(rng() % 200) - 100 : int32_t(rng() % 1200) - 600;
    for (int i = 0; i < len; ++i) {
      if (!(i > 0 && rng() % 15 == 0))  // else: the previous vertex again (degenerate)
        for (int q = 0; q < 3; ++q) p[q] += int32_t(rng() % (2 * scale + 1)) - scale;
      s.v.push_back(p);
      s.swap.push_back(i >= 3 ? (rng() & 1) != 0 : false);
    }
    n += s.v.size();
    out.push_back(std::move(s));
  }
  return out;
}

hw::StageVertex stage_vertex(const dp::FrameRegs& g, const std::array<int32_t, 3>& v, bool first, bool swap) {
  hw::StageVertex x;
  x.set_v(v.data());
  const dp::VertexState s = dp::stage1(g, v.data());
  x.set_state(s);
  x.set_index(s.l >= g.l_near ? dp::ray_index(s) : dp::VertexIndex{0, 0});  // software form
  x.first = first;
  x.swap = swap;
  return x;
}

json verdict(json j, bool ok, const std::string& why = "") {
  j["pass"] = ok;
  if (!ok) j["error"] = why;
  return j;
}

std::string cfg_summary(const dp::FrameRegs& g) {
  std::ostringstream o;
  o << "half_w=" << g.half_w << " half_h=" << g.half_h << " k_max=" << g.k_max << " l_near=" << g.l_near;
  return o.str();
}

// ---- vertex unit ------------------------------------------------------------------------------
json tb_vertex(uint64_t seed, uint64_t items) {
  std::mt19937_64 rng(seed);
  auto& b = *new ChannelBench<hw::VertexUnit, hw::SrcVertex, hw::StageVertex>("vertex_tb", "vertex", seed);
  Clocked& c = b.c;
  hw::VertexUnit& dut = b.dut;
  Driver<hw::SrcVertex>& drv = b.drv;
  Monitor<hw::StageVertex>& mon = b.mon;
  hw::FrameCfg cfg;
  cfg.set_regs(random_frame(rng, 4));
  c.cfg.write(cfg);
  c.count_en.write(true);
  uint64_t n_vertices = 0;
  for (uint64_t i = 0; i < items; ++i) {
    hw::SrcVertex x;
    int32_t v[3];
    for (int q = 0; q < 3; ++q) v[q] = int32_t(rng() % (2 * uint64_t(dp::VERTEX_MAX) + 1)) - dp::VERTEX_MAX;
    x.set_v(v);
    x.first = rng() % 8 == 0;
    x.swap = rng() & 1;
    x.eop = rng() % 500 == 0;
    n_vertices += !x.eop;
    drv.items.push_back(x);
  }
  const uint64_t cyc = run_until(c, [&] { return mon.got.size() >= items; }, 20 * items + 1000);
  std::size_t bad = 0;
  for (std::size_t i = 0; i < std::min<std::size_t>(items, mon.got.size()); ++i) {
    const hw::SrcVertex& x = drv.items[i];
    hw::StageVertex want;
    want.first = x.first;
    want.swap = x.swap;
    want.eop = x.eop;
    if (!x.eop) {
      int32_t v[3];
      x.get_v(v);
      want.set_v(v);
      want.set_state(dp::stage1(cfg.regs(), v));
    }
    bad += !(mon.got[i] == want);
  }
  json j{{"module", "vertex"}, {"items", items}, {"received", mon.got.size()}, {"mismatches", bad},
         {"cycles", cyc}, {"protocol_errors", mon.protocol_errors}, {"output_stall_cycles", mon.stall_cycles},
         {"vertices_counted", dut.vertices}, {"vertices_expected", n_vertices}};
  const bool ok = mon.got.size() == items && bad == 0 && mon.protocol_errors == 0 && dut.vertices == n_vertices;
  return verdict(j, ok, "outputs differ from dp::stage1, were lost, or broke the handshake");
}

// ---- index unit -------------------------------------------------------------------------------
json tb_index(uint64_t seed, uint64_t items) {
  std::mt19937_64 rng(seed);
  auto& b = *new ChannelBench<hw::IndexUnit, hw::StageVertex, hw::StageVertex>("index_tb", "index", seed);
  Clocked& c = b.c;
  Driver<hw::StageVertex>& drv = b.drv;
  Monitor<hw::StageVertex>& mon = b.mon;
  hw::FrameCfg cfg;
  cfg.set_regs(random_frame(rng, 4));
  c.cfg.write(cfg);
  uint64_t sat = 0, near = 0;
  for (uint64_t i = 0; i < items; ++i) {
    hw::StageVertex x;
    // l anywhere from below l_near to far; d from on-axis to far off screen; a third exactly on a ray
    x.l = int64_t(rng() >> (21 + rng() % 40));
    x.d_z = int64_t(rng() >> (6 + rng() % 56)) * ((rng() & 1) ? 1 : -1);
    x.d_y = (i % 3 == 0) ? (int64_t(rng() % 200) - 100) * x.l + x.l / 2
                           : int64_t(rng() >> (6 + rng() % 56)) * ((rng() & 1) ? 1 : -1);
    x.first = rng() % 8 == 0;
    x.eop = rng() % 500 == 0;
    drv.items.push_back(x);
  }
  const uint64_t cyc = run_until(c, [&] { return mon.got.size() >= items; }, 20 * items + 1000);
  std::size_t bad = 0;
  for (std::size_t i = 0; i < std::min<std::size_t>(items, mon.got.size()); ++i) {
    hw::StageVertex want = drv.items[i];
    if (!want.eop) {
      const bool ok = want.l >= cfg.l_near;
      want.set_index(ok ? dp::ray_index(want.state()) : dp::VertexIndex{0, 0});  // software form (double estimate)
      near += !ok;
      sat += ok && (std::abs(want.n_z) == dp::INDEX_SAT || std::abs(want.n_y) == dp::INDEX_SAT);
    }
    bad += !(mon.got[i] == want);
  }
  json j{{"module", "index"}, {"items", items}, {"received", mon.got.size()}, {"mismatches", bad},
         {"cycles", cyc}, {"protocol_errors", mon.protocol_errors}, {"output_stall_cycles", mon.stall_cycles},
         {"saturated", sat}, {"below_l_near", near}};
  const bool ok = mon.got.size() == items && bad == 0 && mon.protocol_errors == 0 && sat > 0 && near > 0;
  return verdict(j, ok, "outputs differ from dp::ray_index, were lost, or broke the handshake");
}

// ---- splitter -----------------------------------------------------------------------------------
struct SplitOut {
  hw::SplitHeader hdr;
  std::vector<hw::TriLane> lanes;
  bool operator==(const SplitOut& o) const {
    if (!(hdr == o.hdr) || lanes.size() != o.lanes.size()) return false;
    for (std::size_t q = 0; q < lanes.size(); ++q)
      if (!(lanes[q] == o.lanes[q])) return false;
    return true;
  }
};

// What processor.hpp does with the strip, bundled as the splitter issues it.
std::vector<SplitOut> golden_split(const dp::FrameRegs& g, const std::vector<hw::StageVertex>& in, int L,
                                   dp::Counters& n) {
  std::vector<SplitOut> out;
  hw::StageVertex t[3];
  int pos = 0;
  for (const hw::StageVertex& x : in) {
    if (x.eop) {
      SplitOut e;
      e.hdr.eop = true;
      out.push_back(e);
      continue;
    }
    if (x.first) {
      t[0] = x;
      pos = 1;
      continue;
    }
    if (pos == 1) { t[1] = x; pos = 2; continue; }
    if (pos == 2) {
      t[2] = x;
      pos = 3;
    } else if (x.swap) {  // (x2, x1, n)
      t[0] = t[2];
      t[2] = x;
    } else {  // (x0, x2, n)
      t[1] = t[2];
      t[2] = x;
    }
    const hw::StageVertex &a = t[0], &b = t[1], &c = t[2];
    const dp::VertexState sa = a.state(), sb = b.state(), sc = c.state();
    const dp::VertexIndex ia = a.index(), ib = b.index(), ic = c.index();
    ++n.triangles_in;
    const int64_t l_vm = std::min({a.l, b.l, c.l});
    if (l_vm < g.l_near) { ++n.culled_near; continue; }
    bool limited;
    const int k = dp::split_depth(dp::split_measure(sa, sb, sc, ia, ib, ic), l_vm, g.k_max,
                                  &limited);  // software form
    int32_t va[3], vb[3], vc[3];
    a.get_v(va);
    b.get_v(vb);
    c.get_v(vc);
    const dp::Cross cr = dp::face_cross(va, vb, vc);
    if (k == 0) {
      SplitOut o;
      o.hdr.mask = 1;
      o.hdr.k0 = true;
      o.hdr.set_face(cr);
      hw::TriLane ln;
      ln.set_state(0, sa); ln.set_state(1, sb); ln.set_state(2, sc);
      ln.set_index(0, ia); ln.set_index(1, ib); ln.set_index(2, ic);
      if (g.coverage_exact) {
        ln.set_frac(0, dp::vertex_frac(sa, ia)); ln.set_frac(1, dp::vertex_frac(sb, ib)); ln.set_frac(2, dp::vertex_frac(sc, ic));
      }
      o.lanes.push_back(ln);
      out.push_back(o);
      continue;
    }
    if (cr.zero()) { ++n.culled_degenerate; continue; }
    ++n.triangles_split;
    if (limited) ++n.split_limited;
    n.max_depth = std::max(n.max_depth, k);
    n.split_children += uint64_t(dp::child_count(k));
    n.vertices_stage1 += uint64_t(dp::grid_vertex_count(k));
    // the children in dp::split_triangle's order, from its grid of vertices
    const int nn = 1 << k;
    std::vector<dp::VertexState> gs(dp::grid_vertex_count(k));
    std::vector<dp::VertexIndex> gi(gs.size());
    std::vector<dp::VertexFrac> gf(gs.size());
    const bool fits = dp::cover_fits64(sa, sb, sc, k);
    for (int j = 0; j <= nn; ++j)
      for (int i = 0; i + j <= nn; ++i) {
        const int q = dp::grid_vertex(i, j, k);
        gs[q] = dp::child_vertex(sa, sb, sc, i, j, k);
        gi[q] = dp::child_index_with(sa, sb, sc, i, j, k, fits, &gf[q],
                                     [](const dp::VertexState& u) { return dp::ray_index(u); });  // software form
      }
    std::vector<hw::TriLane> kids;
    auto kid = [&](int p0, int p1, int p2) {
      hw::TriLane ln;
      const int p[3] = {p0, p1, p2};
      for (int q = 0; q < 3; ++q) {
        ln.set_state(q, gs[p[q]]);
        ln.set_index(q, gi[p[q]]);
        ln.set_frac(q, gf[p[q]]);
      }
      kids.push_back(ln);
    };
    for (int j = 0; j < nn; ++j)
      for (int i = 0; i + j < nn; ++i) {
        kid(dp::grid_vertex(i, j, k), dp::grid_vertex(i + 1, j, k), dp::grid_vertex(i, j + 1, k));
        if (i + j + 1 < nn)
          kid(dp::grid_vertex(i + 1, j, k), dp::grid_vertex(i + 1, j + 1, k), dp::grid_vertex(i, j + 1, k));
      }
    for (std::size_t m = 0; m < kids.size(); m += std::size_t(L)) {
      SplitOut o;
      o.hdr.set_face(cr);
      for (std::size_t q = m; q < kids.size() && q < m + std::size_t(L); ++q) {
        o.hdr.mask |= 1u << (q - m);
        o.lanes.push_back(kids[q]);
      }
      out.push_back(o);
    }
  }
  return out;
}

template <int L>
struct SplitMonitor : sc_module {
  sc_in<bool> clk, rst;
  sc_in<bool> valid;
  sc_in<hw::SplitHeader> hdr;
  sc_in<hw::TriLane> lane[L];
  sc_out<bool> ready;
  std::vector<SplitOut> got;
  double p_stall = 0.3;
  std::mt19937_64 rng;
  bool r = false, held = false;
  SplitOut held_data;
  uint64_t protocol_errors = 0, stall_cycles = 0;
  SC_HAS_PROCESS(SplitMonitor);
  SplitMonitor(sc_module_name n, uint64_t seed) : sc_module(n), rng(seed) {
    SC_METHOD(tick);
    sensitive << clk.pos();
    dont_initialize();
  }
  SplitOut sample() {
    SplitOut o;
    o.hdr = hdr.read();
    for (int q = 0; q < L; ++q)
      if ((o.hdr.mask >> q) & 1u) o.lanes.push_back(lane[q].read());
    return o;
  }
  void tick() {
    if (rst.read()) {
      r = held = false;
      ready.write(false);
      return;
    }
    const bool vv = valid.read();
    if (held && (!vv || !(sample() == held_data))) ++protocol_errors;
    if (vv && r) got.push_back(sample());
    held = vv && !r;
    if (held) {
      held_data = sample();
      ++stall_cycles;
    }
    r = std::uniform_real_distribution<double>(0, 1)(rng) >= p_stall;
    ready.write(r);
  }
};

template <int L>
json tb_splitter(uint64_t seed, uint64_t items) {
  std::mt19937_64 rng(seed);
  Clocked& c = *new Clocked;  // SystemC objects live until the process ends
  hw::Splitter<L>& dut = *new hw::Splitter<L>("splitter");
  Driver<hw::StageVertex>& drv = *new Driver<hw::StageVertex>("drv", seed + 1);
  SplitMonitor<L>& mon = *new SplitMonitor<L>("mon", seed + 2);
  sc_signal<bool>& iv = *new sc_signal<bool>("iv");
  sc_signal<bool>& ir = *new sc_signal<bool>("ir");
  sc_signal<bool>& ov = *new sc_signal<bool>("ov");
  sc_signal<bool>& orr = *new sc_signal<bool>("or");
  sc_signal<hw::StageVertex>& id = *new sc_signal<hw::StageVertex>("id");
  sc_signal<hw::SplitHeader>& oh = *new sc_signal<hw::SplitHeader>("oh");
  sc_vector<sc_signal<hw::TriLane>>& ol = *new sc_vector<sc_signal<hw::TriLane>>("ol", L);
  dut.clk(c.clk); dut.rst(c.rst); dut.cfg(c.cfg); dut.count_en(c.count_en);
  dut.in_valid(iv); dut.in_data(id); dut.in_ready(ir); dut.out_valid(ov); dut.out_hdr(oh); dut.out_ready(orr);
  dut.counts(*new sc_signal<hw::SplitCounts>("split_counts"));
  for (int q = 0; q < L; ++q) {
    lane_port(dut.out_lane, q)(ol[q]);
    mon.lane[q](ol[q]);
  }
  drv.clk(c.clk); drv.rst(c.rst); drv.valid(iv); drv.data(id); drv.ready(ir);
  mon.clk(c.clk); mon.rst(c.rst); mon.valid(ov); mon.hdr(oh); mon.ready(orr);
  hw::FrameCfg cfg;
  cfg.set_regs(random_frame(rng, 1 + int(rng() % 4)));
  c.cfg.write(cfg);
  c.count_en.write(true);
  for (const TestStrip& s : random_strips(rng, cfg.regs(), items)) {
    for (std::size_t i = 0; i < s.v.size(); ++i) drv.items.push_back(stage_vertex(cfg.regs(), s.v[i], i == 0, s.swap[i]));
    if (rng() % 20 == 0) {
      hw::StageVertex e;
      e.eop = true;
      drv.items.push_back(e);
    }
  }
  dp::Counters want_n;
  const std::vector<SplitOut> want = golden_split(cfg.regs(), drv.items, L, want_n);
  const uint64_t cyc = run_until(c, [&] { return mon.got.size() >= want.size() && drv.done(); }, 400 * items + 10000);
  std::size_t bad = 0, first_bad = want.size();
  for (std::size_t i = 0; i < std::min(want.size(), mon.got.size()); ++i)
    if (!(mon.got[i] == want[i])) {
      ++bad;
      first_bad = std::min(first_bad, i);
    }
  const bool counters_ok = dut.triangles_in == want_n.triangles_in && dut.culled_near == want_n.culled_near &&
                           dut.culled_degenerate == want_n.culled_degenerate &&
                           dut.triangles_split == want_n.triangles_split && dut.split_limited == want_n.split_limited &&
                           dut.split_children == want_n.split_children && dut.split_vertices == want_n.vertices_stage1 &&
                           dut.max_depth == want_n.max_depth;
  json j{{"module", "splitter"}, {"lanes", L}, {"frame", cfg_summary(cfg.regs())}, {"vertices", drv.items.size()},
         {"bundles_expected", want.size()}, {"bundles_received", mon.got.size()}, {"mismatches", bad},
         {"first_mismatch", first_bad == want.size() ? -1 : int64_t(first_bad)}, {"cycles", cyc},
         {"protocol_errors", mon.protocol_errors}, {"output_stall_cycles", mon.stall_cycles},
         {"triangles_in", dut.triangles_in}, {"culled_near", dut.culled_near},
         {"culled_degenerate", dut.culled_degenerate}, {"triangles_split", dut.triangles_split},
         {"split_limited", dut.split_limited}, {"split_children", dut.split_children}, {"max_depth", dut.max_depth},
         {"counters_identical", counters_ok}};
  const bool ok = mon.got.size() == want.size() && bad == 0 && mon.protocol_errors == 0 && counters_ok &&
                  want_n.triangles_split > 0 && want_n.culled_near > 0 && want_n.culled_degenerate > 0 &&
                  want_n.split_limited > 0;
  return verdict(j, ok, "bundles or counters differ from processor.hpp's order of decisions, were lost, or broke "
                        "the handshake (or the random stream missed a case)");
}

// ---- t/normal unit ------------------------------------------------------------------------------
struct SplitIn {  // what the TN unit's driver offers
  hw::SplitHeader hdr;
  hw::TriLane lanes[hw::MAX_LANES];
};

template <int L>
struct SplitDriver : sc_module {
  sc_in<bool> clk, rst;
  sc_out<bool> valid;
  sc_out<hw::SplitHeader> hdr;
  sc_out<hw::TriLane> lane[L];
  sc_in<bool> ready;
  std::vector<SplitIn> items;
  std::size_t next = 0;
  std::mt19937_64 rng;
  bool v = false;
  SC_HAS_PROCESS(SplitDriver);
  SplitDriver(sc_module_name n, uint64_t seed) : sc_module(n), rng(seed) {
    SC_METHOD(tick);
    sensitive << clk.pos();
    dont_initialize();
  }
  void tick() {
    if (rst.read()) {
      v = false;
      valid.write(false);
      return;
    }
    if (v && ready.read()) {
      v = false;
      ++next;
    }
    if (!v && next < items.size() && rng() % 10 >= 3) {
      hdr.write(items[next].hdr);
      for (int q = 0; q < L; ++q)
        if ((items[next].hdr.mask >> q) & 1u) lane[q].write(items[next].lanes[q]);
      v = true;
    }
    valid.write(v);
  }
};

dp::VertexState random_state(std::mt19937_64& rng) {
  dp::VertexState s;
  for (int q = 0; q < 3; ++q) s.r[q] = int64_t(rng() >> (32 + rng() % 32)) * ((rng() & 1) ? 1 : -1);
  s.l = int64_t(rng() % 1000);  // small range: ties in the nearest vertex are common
  s.d_z = int64_t(rng() >> 20);
  s.d_y = -int64_t(rng() >> 20);
  return s;
}

template <int L>
json tb_tn(uint64_t seed, uint64_t items) {
  std::mt19937_64 rng(seed);
  Clocked& c = *new Clocked;  // SystemC objects live until the process ends
  hw::TNUnit<L>& dut = *new hw::TNUnit<L>("tn");
  SplitDriver<L>& drv = *new SplitDriver<L>("drv", seed + 1);
  Monitor<hw::TBundle<L>>& mon = *new Monitor<hw::TBundle<L>>("mon", seed + 2);
  sc_signal<bool>& iv = *new sc_signal<bool>("iv");
  sc_signal<bool>& ir = *new sc_signal<bool>("ir");
  sc_signal<bool>& ov = *new sc_signal<bool>("ov");
  sc_signal<bool>& orr = *new sc_signal<bool>("or");
  sc_signal<hw::SplitHeader>& ih = *new sc_signal<hw::SplitHeader>("ih");
  sc_vector<sc_signal<hw::TriLane>>& il = *new sc_vector<sc_signal<hw::TriLane>>("il", L);
  sc_signal<hw::TBundle<L>>& od = *new sc_signal<hw::TBundle<L>>("od");
  dut.clk(c.clk); dut.rst(c.rst); dut.cfg(c.cfg); dut.count_en(c.count_en);
  dut.in_valid(iv); dut.in_hdr(ih); dut.in_ready(ir); dut.out_valid(ov); dut.out_data(od); dut.out_ready(orr);
  for (int q = 0; q < L; ++q) {
    lane_port(dut.in_lane, q)(il[q]);
    drv.lane[q](il[q]);
  }
  drv.clk(c.clk); drv.rst(c.rst); drv.valid(iv); drv.hdr(ih); drv.ready(ir);
  mon.clk(c.clk); mon.rst(c.rst); mon.valid(ov); mon.data(od); mon.ready(orr);
  hw::FrameCfg cfg;
  cfg.set_regs(random_frame(rng, 4));
  cfg.t_shift = int(rng() % 24);
  c.cfg.write(cfg);
  uint64_t sats = 0, zeros = 0;
  for (uint64_t i = 0; i < items; ++i) {
    SplitIn x;
    x.hdr.mask = (i % 5 == 0) ? uint32_t(rng() & ((1u << L) - 1)) : 1u;
    x.hdr.k0 = rng() & 1;
    x.hdr.eop = rng() % 300 == 0;
    const bool zero = rng() % 10 == 0;
    dp::Cross cr;
    for (int q = 0; q < 3; ++q) cr.n[q] = zero ? 0 : int64_t(rng() >> (15 + rng() % 48)) * ((rng() & 1) ? 1 : -1);
    x.hdr.set_face(cr);
    for (int q = 0; q < L; ++q)
      for (int v = 0; v < 3; ++v) {
        x.lanes[q].set_state(v, random_state(rng));
        x.lanes[q].set_index(v, {int32_t(rng() % 100), int32_t(rng() % 100)});
      }
    drv.items.push_back(x);
  }
  const uint64_t cyc = run_until(c, [&] { return mon.got.size() >= items; }, 20 * items + 1000);
  std::size_t bad = 0;
  for (std::size_t i = 0; i < std::min<std::size_t>(items, mon.got.size()); ++i) {
    const SplitIn& x = drv.items[i];
    hw::TBundle<L> want;
    want.mask = x.hdr.mask;
    want.k0 = x.hdr.k0;
    want.eop = x.hdr.eop;
    dp::Cross face;
    x.hdr.get_face(face);
    want.zero = face.zero();
    zeros += want.zero;
    want.code = x.hdr.mask ? dp::normal_code(face) : 0;
    for (int q = 0; q < L; ++q)
      if ((x.hdr.mask >> q) & 1u) {
        const hw::TriLane& ln = x.lanes[q];
        const int m = dp::nearest_vertex(ln.state(0), ln.state(1), ln.state(2));
        bool sat;
        hw::TLane w;
        w.t = dp::t_param(ln.state(m), cfg.t_shift, &sat);
        w.sat = sat;
        sats += sat;
        for (int v = 0; v < 3; ++v) w.set_index(v, ln.index(v));
        want.set_lane(q, w);
      }
    bad += !(mon.got[i] == want);
  }
  json j{{"module", "tn"}, {"lanes", L}, {"items", items}, {"received", mon.got.size()}, {"mismatches", bad},
         {"cycles", cyc}, {"protocol_errors", mon.protocol_errors}, {"output_stall_cycles", mon.stall_cycles},
         {"t_saturations", sats}, {"zero_normals", zeros}};
  const bool ok = mon.got.size() == items && bad == 0 && mon.protocol_errors == 0 && sats > 0 && zeros > 0;
  return verdict(j, ok, "outputs differ from dp::nearest_vertex/t_param/normal_code, were lost, or broke the handshake");
}

// ---- intersection-fact comparator ---------------------------------------------------------------
template <int L>
json tb_fact(uint64_t seed, uint64_t items) {
  std::mt19937_64 rng(seed);
  auto& b = *new ChannelBench<hw::FactUnit<L>, hw::TBundle<L>, hw::WBundle<L>>("fact_tb", "fact", seed);
  Clocked& c = b.c;
  hw::FactUnit<L>& dut = b.dut;
  dut.counts(*new sc_signal<hw::FactCounts>("fact_counts"));
  Driver<hw::TBundle<L>>& drv = b.drv;
  Monitor<hw::WBundle<L>>& mon = b.mon;
  hw::FrameCfg cfg;
  cfg.set_regs(random_frame(rng, 4));
  c.cfg.write(cfg);
  c.count_en.write(true);
  const int32_t hw_ = cfg.half_w, hh = cfg.half_h;
  std::vector<hw::WBundle<L>> want;
  dp::Counters n;
  for (uint64_t i = 0; i < items; ++i) {
    hw::TBundle<L> x;
    x.mask = (i % 4 == 0) ? uint32_t(rng() & ((1u << L) - 1)) : 1u;
    x.k0 = x.mask == 1 && (rng() & 1);
    x.zero = x.k0 && rng() % 4 == 0;
    x.eop = rng() % 300 == 0;
    x.code = uint32_t(rng() & ((1u << 30) - 1));
    for (int q = 0; q < L; ++q) {
      // vertex indices around the screen edges: on, off, and not intersecting
      const int32_t z0 = int32_t(rng() % uint64_t(2 * hw_ + 6)) - hw_ - 3, y0 = int32_t(rng() % uint64_t(2 * hh + 6)) - hh - 3;
      hw::TLane ln;
      for (int v = 0; v < 3; ++v)
        ln.set_index(v, {z0 + int32_t(rng() % 2), y0 + int32_t(rng() % 2)});
      ln.t = uint32_t(rng());
      ln.sat = rng() % 50 == 0;
      x.set_lane(q, ln);
    }
    drv.items.push_back(x);
    // golden
    hw::WBundle<L> w;
    w.eop = x.eop;
    for (int q = 0; q < L; ++q) {
      if (!((x.mask >> q) & 1u)) continue;
      const hw::TLane l = x.lane(q);
      const dp::VertexIndex i0 = l.index(0), i1 = l.index(1), i2 = l.index(2);
      if (!dp::intersects(i0, i1, i2)) continue;
      if (x.k0 && x.zero) { ++n.culled_degenerate; continue; }
      uint32_t a;
      if (!dp::fb_address(cfg.regs(), dp::ray_of(i0, i1, i2), &a)) { ++n.off_screen; continue; }
      ++n.hits;
      n.t_saturations += l.sat;
      w.mask |= 1u << q;
      w.set_write(q, a, dp::fb_key(l.t, x.code));
    }
    if (w.mask || w.eop) want.push_back(w);
  }
  const uint64_t cyc = run_until(c, [&] { return drv.done() && mon.got.size() >= want.size(); }, 20 * items + 1000);
  std::size_t bad = 0;
  for (std::size_t i = 0; i < std::min(want.size(), mon.got.size()); ++i) bad += !(mon.got[i] == want[i]);
  const bool counters_ok = dut.culled_degenerate == n.culled_degenerate && dut.off_screen == n.off_screen &&
                           dut.hits == n.hits && dut.t_saturations == n.t_saturations;
  json j{{"module", "fact"}, {"lanes", L}, {"items", items}, {"bundles_expected", want.size()},
         {"bundles_received", mon.got.size()}, {"mismatches", bad}, {"cycles", cyc},
         {"protocol_errors", mon.protocol_errors}, {"output_stall_cycles", mon.stall_cycles}, {"hits", dut.hits},
         {"off_screen", dut.off_screen}, {"culled_degenerate", dut.culled_degenerate},
         {"t_saturations", dut.t_saturations}, {"counters_identical", counters_ok}};
  const bool ok = mon.got.size() == want.size() && bad == 0 && mon.protocol_errors == 0 && counters_ok && n.hits > 0 &&
                  n.off_screen > 0 && n.culled_degenerate > 0;
  return verdict(j, ok, "writes or counters differ from dp::intersects/ray_of/fb_address, were lost, or broke the handshake");
}

// ---- frame-buffer writer --------------------------------------------------------------------------
// K drivers replay their bundles (then an end-of-pass marker) for every pass of a tiled frame.
template <int L>
struct PassDriver : sc_module {
  sc_in<bool> clk, rst, pass_done;
  sc_out<bool> valid;
  sc_out<hw::WBundle<L>> data;
  sc_in<bool> ready;
  std::vector<hw::WBundle<L>> items;  // the last one is the end-of-pass marker
  std::size_t next = 0;
  std::mt19937_64 rng;
  bool v = false;
  SC_HAS_PROCESS(PassDriver);
  PassDriver(sc_module_name n, uint64_t seed) : sc_module(n), rng(seed) {
    SC_METHOD(tick);
    sensitive << clk.pos();
    dont_initialize();
  }
  void tick() {
    if (rst.read()) {
      v = false;
      next = 0;
      valid.write(false);
      return;
    }
    if (pass_done.read()) next = 0;
    if (v && ready.read()) {
      v = false;
      ++next;
    }
    if (!v && next < items.size() && rng() % 10 >= 3) {
      data.write(items[next]);
      v = true;
    }
    valid.write(v);
  }
};

template <int L>
json tb_fb(uint64_t seed, uint64_t items) {
  std::mt19937_64 rng(seed);
  constexpr int K = 3;
  Clocked& c = *new Clocked;  // SystemC objects live until the process ends
  hw::FbWriter<L>& dut = *new hw::FbWriter<L>("fb", K);
  sc_vector<sc_signal<bool>>& iv = *new sc_vector<sc_signal<bool>>("iv", K);
  sc_vector<sc_signal<bool>>& ir = *new sc_vector<sc_signal<bool>>("ir", K);
  sc_vector<sc_signal<hw::WBundle<L>>>& id = *new sc_vector<sc_signal<hw::WBundle<L>>>("id", K);
  sc_signal<bool>& rbv = *new sc_signal<bool>("rbv");
  sc_signal<bool>& rbr = *new sc_signal<bool>("rbr");
  sc_signal<bool>& pd = *new sc_signal<bool>("pd");
  sc_signal<bool>& fd = *new sc_signal<bool>("fd");
  sc_signal<hw::ReadbackBeat>& rbd = *new sc_signal<hw::ReadbackBeat>("rbd");
  std::vector<PassDriver<L>*> drv;
  for (int u = 0; u < K; ++u) {
    drv.push_back(new PassDriver<L>(sc_gen_unique_name("drv"), seed + 10 + u));
    PassDriver<L>& d = *drv.back();
    d.clk(c.clk); d.rst(c.rst); d.pass_done(pd); d.valid(iv[u]); d.data(id[u]); d.ready(ir[u]);
    dut.in_valid[u](iv[u]);
    dut.in_data[u](id[u]);
    dut.in_ready[u](ir[u]);
  }
  cycle::ReadbackSink& sink = *new cycle::ReadbackSink("sink");
  dut.clk(c.clk); dut.rst(c.rst); dut.cfg(c.cfg);
  dut.rb_valid(rbv); dut.rb_data(rbd); dut.rb_ready(rbr); dut.count_en(c.count_en); dut.pass_done(pd); dut.frame_done(fd);
  dut.counts(*new sc_signal<hw::FbCounts>("fb_counts"));
  sink.clk(c.clk); sink.rst(c.rst); sink.rb_valid(rbv); sink.rb_data(rbd); sink.rb_ready(rbr); sink.frame_done(fd);
  sink.stall_every_other = true;
  // a 24 x 16 frame at S = 4: 96 x 64 samples in passes of 18 rows (4 passes, the last of 10 rows)
  FrameBuffer fb;
  fb.reset(24, 16, 4);
  hw::FrameCfg cfg;
  cfg.half_w = 24 * 4 / 2;
  cfg.half_h = 16 * 4 / 2;
  cfg.total_samples = uint32_t(fb.key.size());
  cfg.ws = 96;
  cfg.hs = 64;
  cfg.ws_magic = hw::fb_row_magic(cfg.ws);
  cfg.ws2_magic = hw::fb_row_magic(cfg.ws / 2);
  cfg.tile_rows = 18;
  cfg.tile_samples = cfg.tile_rows * cfg.ws;
  cfg.passes = (cfg.hs + cfg.tile_rows - 1) / cfg.tile_rows;
  cfg.clear_first = seed & 1;
  c.cfg.write(cfg);
  std::vector<uint64_t> want(fb.key.size(), dp::FB_EMPTY);
  uint64_t n_writes = 0;
  for (int u = 0; u < K; ++u) {
    for (uint64_t i = 0; i < items / K; ++i) {
      hw::WBundle<L> w;
      w.mask = uint32_t(rng() & ((1u << L) - 1));
      const uint32_t base = uint32_t(rng() % fb.key.size());
      for (int q = 0; q < L; ++q) {
        // neighbouring samples (bank conflicts unless a 2 x 2 block), small t range (ties by the code)
        const uint32_t a = (base + uint32_t(rng() % 3) + 96 * uint32_t(rng() % 3)) % uint32_t(fb.key.size());
        w.set_write(q, a, dp::fb_key(uint32_t(rng() % 64), uint32_t(rng() & ((1u << 30) - 1))));
        if ((w.mask >> q) & 1u) {
          want[w.addr(q)] = std::min(want[w.addr(q)], w.key(q));
          ++n_writes;
        }
      }
      drv[u]->items.push_back(w);
    }
    hw::WBundle<L> e;
    e.eop = true;
    drv[u]->items.push_back(e);
  }
  sink.arm(&fb);
  c.rst.write(true);
  sc_run(sc_time(15, SC_NS));
  c.rst.write(false);
  sc_run();  // the sink pauses at frame_done
  const uint64_t cyc = uint64_t((sink.t_done - sink.t_release) / sc_time(5, SC_NS));
  std::size_t bad = 0;
  for (std::size_t a = 0; a < want.size(); ++a) bad += fb.key[a] != want[a];
  // every RAM word is empty again after the read-back
  std::size_t dirty = 0;
  for (uint32_t b = 0; b < hw::FB_BANKS; ++b)
    for (uint32_t w = 0; w < hw::FB_BANK_WORDS; ++w) dirty += dut.peek(b, w) != hw::FB_WORD_EMPTY;
  json j{{"module", "fb"}, {"lanes", L}, {"units", K}, {"writes_offered", n_writes}, {"writes", dut.writes},
         {"replaced", dut.replaced}, {"combined", dut.combined}, {"passes", cfg.passes}, {"dropped_out_of_tile", dut.dropped_tile},
         {"conflict_cycles", dut.conflict_cycles}, {"cycles", cyc}, {"readback_beats", sink.beats},
         {"clear_first", cfg.clear_first}, {"sample_mismatches", bad}, {"ram_words_left_dirty", dirty},
         {"frame_done", sink.done}};
  const bool ok = sink.done && bad == 0 && dirty == 0 && dut.writes + dut.combined == n_writes &&
                  dut.dropped_tile == n_writes * (cfg.passes - 1) && dut.conflict_cycles > 0;
  return verdict(j, ok, "frame buffer differs from the minimum of the keys written, a write was lost or doubled, "
                        "or the RAM was not cleared by the read-back");
}

template <int L>
json dispatch(const std::string& m, uint64_t seed, uint64_t items) {
  if (m == "splitter") return tb_splitter<L>(seed, items);
  if (m == "tn") return tb_tn<L>(seed, items);
  if (m == "fact") return tb_fact<L>(seed, items);
  if (m == "fb") return tb_fb<L>(seed, items);
  throw Error("unknown module '" + m + "' (vertex, index, splitter, tn, fact, fb)");
}
}  // namespace

// ---- the processor's input: dispatcher + K stream decoders ---------------------------------------
// A random surface (rows of jittered triangles with gaps, so strips restart, some starts are long
// and chunks differ in size), encoded by the host's encoder into chunks of 97 triangles, sent as
// packets (two passes) by a driver that withholds valid at random into the dispatcher and three
// decoders whose monitors withhold ready at random. Every unit's vertices must be whole chunks,
// each exactly the software decoder's vertices of that chunk (dp::read_strip_start / read_step on
// the stream in memory), every chunk of a pass on exactly one unit, an eop per unit per pass, and
// no held output may change.
json tb_decoder(uint64_t seed, uint64_t items) {
  constexpr int K = 3;
  std::mt19937_64 rng(seed);
  const uint64_t target = std::max<uint64_t>(items, 200);
  const host::GridMesh gm = cycle::rows_mesh(rng, target);
  host::EncodeOptions eo;
  eo.chunk_triangles = 97;
  const host::EncodedStream es = host::encode(gm, eo);
  const dp::StreamView sv = es.view();
  // golden: each chunk's strip vertices, decoded in software from memory
  std::vector<std::vector<hw::SrcVertex>> want(sv.n_chunks);
  cycle::DecodeCounts dc;
  for (uint64_t c = 0; c < sv.n_chunks; ++c) cycle::chunk_vertices(sv, c, want[c], dc);
  const uint64_t long_starts = dc.long_starts, attached_starts = dc.attached_starts;
  const std::vector<hw::StreamBeat> pk = cycle::make_packets(sv, 1);  // a packet per chunk: the dispatcher balances them
  Clocked& c = *new Clocked;  // SystemC objects live until the process ends
  hw::StreamDispatch<>& disp = *new hw::StreamDispatch<>("dispatch", K);
  Driver<hw::StreamBeat>& drv = *new Driver<hw::StreamBeat>("drv", seed + 1);
  drv.p_idle = 0.2;
  for (int pass = 0; pass < 2; ++pass) drv.items.insert(drv.items.end(), pk.begin(), pk.end());
  sc_signal<bool>& iv = *new sc_signal<bool>("iv");
  sc_signal<bool>& ir = *new sc_signal<bool>("ir");
  sc_signal<hw::StreamBeat>& id = *new sc_signal<hw::StreamBeat>("id");
  sc_signal<bool>& pd = *new sc_signal<bool>("pd");
  drv.clk(c.clk); drv.rst(c.rst); drv.valid(iv); drv.data(id); drv.ready(ir);
  disp.clk(c.clk); disp.rst(c.rst); disp.pass_done(pd); disp.in_valid(iv); disp.in_data(id); disp.in_ready(ir);
  disp.counts(*new sc_signal<hw::DispatchCounts>("disp_counts"));
  std::vector<hw::StreamDecoder*> dec;
  std::vector<Monitor<hw::SrcVertex>*> mon;
  for (int u = 0; u < K; ++u) {
    const std::string n = std::to_string(u);
    hw::StreamDecoder& d = *new hw::StreamDecoder(("decoder" + n).c_str());
    Monitor<hw::SrcVertex>& m = *new Monitor<hw::SrcVertex>(("mon" + n).c_str(), seed + 10 + u);
    m.p_stall = 0.2 + 0.2 * u;  // unequal consumers: the dispatcher must balance
    auto& bv = *new sc_signal<bool>(("bv" + n).c_str());
    auto& br = *new sc_signal<bool>(("br" + n).c_str());
    auto& bd = *new sc_signal<hw::StreamBeat>(("bd" + n).c_str());
    auto& cd = *new sc_signal<bool>(("cd" + n).c_str());
    auto& ov = *new sc_signal<bool>(("ov" + n).c_str());
    auto& orr = *new sc_signal<bool>(("or" + n).c_str());
    auto& od = *new sc_signal<hw::SrcVertex>(("od" + n).c_str());
    disp.out_valid[u](bv); disp.out_data[u](bd); disp.out_ready[u](br); disp.chunk_done[u](cd);
    d.clk(c.clk); d.rst(c.rst); d.cfg(c.cfg); d.in_valid(bv); d.in_data(bd); d.in_ready(br);
    d.out_valid(ov); d.out_data(od); d.out_ready(orr); d.chunk_done(cd);
    d.status(*new sc_signal<hw::DecStatus>(("ds" + n).c_str()));
    m.clk(c.clk); m.rst(c.rst); m.valid(ov); m.data(od); m.ready(orr);
    dec.push_back(&d);
    mon.push_back(&m);
  }
  hw::FrameCfg cfg;
  cfg.set_fmt(sv.fmt);
  c.cfg.write(cfg);
  pd.write(false);
  auto eops = [&](int u) {
    uint64_t n = 0;
    for (const hw::SrcVertex& v : mon[u]->got) n += v.eop;
    return n;
  };
  // pass_done (one clock) once every unit has delivered the first pass's end
  c.rst.write(true);
  sc_run(sc_time(15, SC_NS));
  c.rst.write(false);
  uint64_t cyc = 0;
  bool pulsed = false;
  const uint64_t limit = 60 * uint64_t(pk.size()) + 20 * target + 10000;
  auto all = [&](uint64_t n) {
    for (int u = 0; u < K; ++u)
      if (eops(u) < n) return false;
    return true;
  };
  while (!all(2) && cyc < limit) {
    sc_run(sc_time(5, SC_NS));
    ++cyc;
    if (!pulsed && all(1)) {
      pd.write(true);
      sc_run(sc_time(5, SC_NS));
      ++cyc;
      pd.write(false);
      pulsed = true;
    }
  }
  sc_run(sc_time(5 * 64, SC_NS));
  // match: each pass's chunks in stream order, each found whole at the read position of one unit
  std::size_t posn[K] = {0, 0, 0};
  uint64_t matched = 0, unmatched = 0, protocol = 0, eop_ok = 0;
  std::vector<uint64_t> per_unit(K, 0);
  for (int pass = 0; pass < 2; ++pass) {
    for (uint64_t ch = 0; ch < sv.n_chunks; ++ch) {
      bool found = false;
      for (int u = 0; u < K && !found; ++u) {
        const auto& g = mon[u]->got;
        if (posn[u] + want[ch].size() > g.size()) continue;
        bool same = true;
        for (std::size_t i = 0; i < want[ch].size() && same; ++i) same = g[posn[u] + i] == want[ch][i];
        if (same) {
          posn[u] += want[ch].size();
          found = true;
          ++per_unit[u];
        }
      }
      matched += found;
      unmatched += !found;
    }
    for (int u = 0; u < K; ++u) {  // then the end of the pass
      const auto& g = mon[u]->got;
      if (posn[u] < g.size() && g[posn[u]].eop) {
        ++eop_ok;
        ++posn[u];
      }
    }
  }
  uint64_t leftover = 0, fifo_max = 0, starve = 0;
  for (int u = 0; u < K; ++u) {
    leftover += mon[u]->got.size() - posn[u];
    protocol += mon[u]->protocol_errors;
    fifo_max = std::max<uint64_t>(fifo_max, dec[u]->max_level);
    starve += dec[u]->act.starve;
  }
  json j{{"module", "decoder"}, {"units", K}, {"chunks", sv.n_chunks}, {"strips", es.stats.strips},
         {"long_starts", long_starts}, {"attached_starts", attached_starts}, {"triangles", es.stats.triangles}, {"beats", pk.size()},
         {"chunks_matched", matched}, {"chunks_unmatched", unmatched}, {"eops", eop_ok}, {"leftover_vertices", leftover},
         {"chunks_per_unit", per_unit}, {"cycles", cyc}, {"protocol_errors", protocol},
         {"dispatch_wait_pass", disp.wait_pass}, {"decoder_fifo_max", fifo_max}, {"decoder_starve", starve}};
  bool balanced = true;
  for (int u = 0; u < K; ++u) balanced = balanced && per_unit[u] > 0;
  const bool ok = unmatched == 0 && matched == 2 * sv.n_chunks && eop_ok == 2 * K && leftover == 0 && protocol == 0 &&
                  long_starts > 0 && balanced && sv.n_chunks > 10 && disp.wait_pass > 0;
  return verdict(j, ok, "decoded vertices differ from the software decoder, chunks were lost, split or duplicated, "
                        "or a held output changed");
}

json module_tb(const std::string& module, uint64_t seed, uint64_t items, int lanes) {
  if (module == "vertex") return tb_vertex(seed, items);
  if (module == "index") return tb_index(seed, items);
  if (module == "decoder") return tb_decoder(seed, items);
  switch (lanes) {
    case 1: return dispatch<1>(module, seed, items);
    case 2: return dispatch<2>(module, seed, items);
    case 4: return dispatch<4>(module, seed, items);
    case 8: return dispatch<8>(module, seed, items);
    default: throw Error("module testbenches take --lanes 1, 2, 4 or 8");
  }
}

}  // namespace ptp::cycle_tb

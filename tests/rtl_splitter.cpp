// The generated RTL of Fig. 3's splitter with its triangle assembly (hw/rtl/splitter.sv:
// Splitter<1> of hw/modules/splitter.hpp through ICSC, scripts/synth.sh) compiled by Verilator and
// driven through its valid/ready ports (rtl_stage.hpp: random gaps and stalls, and at full rate),
// against an expectation written from the software datapath, not from the block's walk: strips
// assembled by the swap rule as values (x0, x2, n) / (x2, x1, n), each triangle in the order of
// dp::process_triangle (near cull, dp::split_measure and dp::split_depth, dp::face_cross), an
// unsplit triangle as one k0 lane, a split one as its 4^k children in dp::split_triangle's order
// (rows j, in a row up then down) with their vertices from dp::split_grid_scalar (dp::child_vertex,
// and dp::child_index_with with the software divider dp::ray_index, remainders always). The frame
// registers are the default scene's at N_sub 4 and 16 (host::make_frame), the triangles random
// strips in and around the object at sizes from a fraction of a sub-ray to the object's, so the
// depths 0..k_max, near culls, degenerate triangles and end-of-pass marks all occur.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "Vsplitter.h"
#include "hw/datapath/hw_forms.hpp"
#include "hw/datapath/split_grid.hpp"
#include "rtl_stage.hpp"
#include "rtl_stage_vertex.hpp"
#include "test_util.hpp"

using namespace ptp::dp;

namespace {

using In = ptp::test::StageVertexPorts;  // a StageVertex (the index unit's output)
struct Out {  // a SplitHeader and the one TriLane
  uint32_t mask = 0;
  bool k0 = false, eop = false;
  int64_t cross[3] = {0, 0, 0};
  VertexState s[3]{};
  VertexIndex n[3]{};
  VertexFrac f[3]{};
  bool operator==(const Out& o) const {
    bool same = mask == o.mask && k0 == o.k0 && eop == o.eop && cross[0] == o.cross[0] &&
                cross[1] == o.cross[1] && cross[2] == o.cross[2];
    if (mask & 1u)  // an invalid lane is not part of the value (channels.hpp)
      for (int q = 0; q < 3; ++q)
        same = same && s[q].r[0] == o.s[q].r[0] && s[q].r[1] == o.s[q].r[1] && s[q].r[2] == o.s[q].r[2] &&
               s[q].l == o.s[q].l && s[q].d_z == o.s[q].d_z && s[q].d_y == o.s[q].d_y &&
               n[q].n_z == o.n[q].n_z && n[q].n_y == o.n[q].n_y && f[q].rho_z == o.f[q].rho_z &&
               f[q].rho_y == o.f[q].rho_y && f[q].b == o.f[q].b;
    return same;
  }
};

struct Tally {
  int near = 0, unsplit = 0, degenerate = 0, split = 0, limited = 0, unfit = 0, eop = 0;
  int depth[K_MAX_LIMIT + 1] = {};
};

// What the splitter gives for triangle (a, b, c), in winding order.
void golden_triangle(const FrameRegs& g, const In& a, const In& b, const In& c, std::vector<Out>& out, Tally& t) {
  const int64_t l_vm = min64(a.s.l, min64(b.s.l, c.s.l));
  if (l_vm < g.l_near) {
    ++t.near;
    return;
  }
  bool limited = false;
  const int k = split_depth(split_measure(a.s, b.s, c.s, a.n, b.n, c.n), l_vm, g.k_max, &limited);
  const Cross cross = face_cross(a.v, b.v, c.v);
  Out h;
  h.mask = 1;
  for (int q = 0; q < 3; ++q) h.cross[q] = cross.n[q];
  if (k == 0) {  // the degenerate check comes later, in the fact unit
    ++t.unsplit;
    h.k0 = true;
    const In* x[3] = {&a, &b, &c};
    for (int q = 0; q < 3; ++q) {
      h.s[q] = x[q]->s;
      h.n[q] = x[q]->n;
      if (g.coverage_exact) h.f[q] = vertex_frac(x[q]->s, x[q]->n);
    }
    out.push_back(h);
    return;
  }
  if (cross.zero()) {
    ++t.degenerate;
    return;
  }
  ++t.split;
  t.limited += limited;
  ++t.depth[k];
  const bool fits = cover_fits64(a.s, b.s, c.s, k);
  t.unfit += !fits;
  const int count = grid_vertex_count(k);
  std::vector<VertexState> s(static_cast<std::size_t>(count));
  std::vector<VertexIndex> idx(static_cast<std::size_t>(count));
  std::vector<VertexFrac> fr(static_cast<std::size_t>(count));
  split_grid_scalar(a.s, b.s, c.s, k, fits, true, s.data(), idx.data(), fr.data());
  const int nn = 1 << k;
  auto child = [&](int p0, int p1, int p2) {
    Out o = h;
    const int p[3] = {p0, p1, p2};
    for (int q = 0; q < 3; ++q) {
      o.s[q] = s[std::size_t(p[q])];
      o.n[q] = idx[std::size_t(p[q])];
      o.f[q] = fr[std::size_t(p[q])];
    }
    out.push_back(o);
  };
  for (int j = 0; j < nn; ++j)
    for (int i = 0; i + j < nn; ++i) {
      child(grid_vertex(i, j, k), grid_vertex(i + 1, j, k), grid_vertex(i, j + 1, k));
      if (i + j + 1 < nn) child(grid_vertex(i + 1, j, k), grid_vertex(i + 1, j + 1, k), grid_vertex(i, j + 1, k));
    }
}

// A run of strips: the items, what the splitter gives, and per item how many outputs it yields
// (for the full-rate clock count).
struct Case {
  std::vector<In> items;
  std::vector<Out> want;
  std::vector<int> outputs;
  Tally t;
};

Case make_case(const ptp::test::DefaultView& view, std::mt19937_64& rng, std::size_t max_out) {
  const FrameRegs& g = view.fr.regs;
  const ptp::host::ObjectTransform& xf = view.sc.stream.xf;
  const glm::dmat3 rt = glm::transpose(xf.rot);
  const glm::dvec3 centre = rt * (view.sc.bounds.centre() - xf.origin) / xf.delta_l;
  const glm::dvec3 ext = glm::abs(rt * view.sc.bounds.extent()) / xf.delta_l;
  const double size = glm::length(ext);
  std::uniform_real_distribution<double> u(-0.5, 0.5);
  auto grid = [](const glm::dvec3& p, int32_t v[3]) {
    for (int a = 0; a < 3; ++a) v[a] = int32_t(std::llround(p[a]));
  };
  Case cs;
  In x[3];  // x0, x1, x2 of the strip (values: the golden side keeps no slot numbers)
  while (cs.want.size() < max_out) {
    const double scale = size * std::exp2(-4.0 - 20.0 * double(rng() % 1000) / 1000.0);
    glm::dvec3 p = centre + glm::dvec3(u(rng) * ext.x, u(rng) * ext.y, u(rng) * ext.z);
    const int len = 1 + int(rng() % 12);  // vertices of the strip (fewer than 3: no triangle)
    const bool near_strip = rng() % 10 == 0;  // one vertex at the eye: l < l_near
    // a strip of synthetic states (not from grid points) with l near 2^44 and |d| up to 2^58: its
    // splits leave the 64-bit path (cover_fits64 false: child_index_wide's 128-bit words)
    const bool wide_strip = rng() % 12 == 0;
    VertexState base{};
    for (int a = 0; a < 3; ++a) base.r[a] = int64_t(rng() >> 31) - (int64_t(1) << 32);
    base.l = (int64_t(1) << 42) + int64_t(rng() >> 22);
    base.d_z = int64_t(rng() >> 6) - (int64_t(1) << 57);
    base.d_y = int64_t(rng() >> 6) - (int64_t(1) << 57);
    const bool force = cs.items.empty();  // the first triangle at the object's size: k_max reached
    for (int q = 0; q < len; ++q) {
      // A deep split is kept with a probability of 64 over its outputs (and a smaller vertex tried
      // else), so every depth gets about the same share of the outputs.
      In v, t[3];
      std::vector<Out> tri;
      Tally tt;
      double s = scale;
      for (int attempt = 0;; ++attempt, s /= 4) {
        if (q > 0 && rng() % 30 == 0) {
          v = x[2];  // a repeated vertex: a zero cross product
        } else if (wide_strip) {
          const int e = 30 + int(rng() % 14);  // offsets of 2^e: depth 0 to about 3
          auto off = [&](int bits) { return int64_t(rng() >> (64 - bits)) - (int64_t(1) << (bits - 1)); };
          v.s = base;
          for (int a = 0; a < 3; ++a) v.s.r[a] += off(20);
          v.s.l += off(e - 2) / (int64_t(1) << attempt);
          v.s.d_z += off(e) / (int64_t(1) << attempt);
          v.s.d_y += off(e) / (int64_t(1) << attempt);
          for (int a = 0; a < 3; ++a) v.v[a] = int32_t(off(20));
          v.n = ray_index_hw(v.s);
        } else {
          const bool at_eye = near_strip && q == len / 2;
          const glm::dvec3 w = at_eye ? view.fr.h_o : p + s * glm::dvec3(u(rng), u(rng), u(rng));
          grid(w, v.v);
          stage1(g, v.v, v.s);
          v.n = VertexIndex{0, 0};
          if (v.s.l >= g.l_near) v.n = ray_index_hw(v.s);  // the index unit's rule
        }
        v.first = q == 0;
        v.swap = q >= 3 && (rng() & 1);
        if (q < 3) {
          for (int a = 0; a < 3; ++a) t[a] = x[a];
          t[q] = v;
        } else {
          t[0] = v.swap ? x[2] : x[0];
          t[1] = v.swap ? x[1] : x[2];
          t[2] = v;
        }
        tri.clear();
        tt = cs.t;
        if (q >= 2) golden_triangle(g, t[0], t[1], t[2], tri, tt);
        if ((force && q == 2) || tri.size() <= 64 || attempt >= 8 || rng() % (tri.size() / 64) == 0) break;
      }
      for (int a = 0; a < 3; ++a) x[a] = t[a];
      if (!wide_strip && !(v.s.l < g.l_near)) p = glm::dvec3(v.v[0], v.v[1], v.v[2]);
      cs.t = tt;
      cs.want.insert(cs.want.end(), tri.begin(), tri.end());
      cs.items.push_back(v);
      cs.outputs.push_back(int(tri.size()));
    }
    if (rng() % 5 == 0 || cs.want.size() >= max_out) {  // an end-of-pass mark
      In e;
      e.eop = true;
      cs.items.push_back(e);
      Out h;
      h.eop = true;
      cs.want.push_back(h);
      cs.outputs.push_back(1);
      ++cs.t.eop;
    }
  }
  return cs;
}

void set_cfg(Vsplitter& m, const FrameRegs& g) {
  m.cfg_h0 = uint64_t(g.h[0]);
  m.cfg_h1 = uint64_t(g.h[1]);
  m.cfg_h2 = uint64_t(g.h[2]);
  m.cfg_n_z0 = uint64_t(g.n_z[0]);
  m.cfg_n_z1 = uint64_t(g.n_z[1]);
  m.cfg_n_z2 = uint64_t(g.n_z[2]);
  m.cfg_n_y0 = uint64_t(g.n_y[0]);
  m.cfg_n_y1 = uint64_t(g.n_y[1]);
  m.cfg_n_y2 = uint64_t(g.n_y[2]);
  m.cfg_f0 = uint64_t(g.f[0]);
  m.cfg_f1 = uint64_t(g.f[1]);
  m.cfg_f2 = uint64_t(g.f[2]);
  m.cfg_l_near = uint64_t(g.l_near);
  m.cfg_half_w = uint32_t(g.half_w);
  m.cfg_half_h = uint32_t(g.half_h);
  m.cfg_t_shift = uint32_t(g.t_shift);
  m.cfg_k_max = uint32_t(g.k_max);
  m.cfg_coverage_exact = uint32_t(g.coverage_exact);
}

void set_in(Vsplitter& m, const In& x) { ptp::test::write_stage_vertex_in(m, x); }

Out get_out(const Vsplitter& m) {
  Out o;
  o.mask = m.out_hdr_mask;
  o.k0 = m.out_hdr_k0;
  o.eop = m.out_hdr_eop;
  o.cross[0] = int64_t(m.out_hdr_cross0);
  o.cross[1] = int64_t(m.out_hdr_cross1);
  o.cross[2] = int64_t(m.out_hdr_cross2);
  const int64_t r[3][3] = {{int64_t(m.out_lane_r0_0), int64_t(m.out_lane_r0_1), int64_t(m.out_lane_r0_2)},
                           {int64_t(m.out_lane_r1_0), int64_t(m.out_lane_r1_1), int64_t(m.out_lane_r1_2)},
                           {int64_t(m.out_lane_r2_0), int64_t(m.out_lane_r2_1), int64_t(m.out_lane_r2_2)}};
  const int64_t l[3] = {int64_t(m.out_lane_l0), int64_t(m.out_lane_l1), int64_t(m.out_lane_l2)};
  const int64_t dz[3] = {int64_t(m.out_lane_d_z0), int64_t(m.out_lane_d_z1), int64_t(m.out_lane_d_z2)};
  const int64_t dy[3] = {int64_t(m.out_lane_d_y0), int64_t(m.out_lane_d_y1), int64_t(m.out_lane_d_y2)};
  const int32_t nz[3] = {int32_t(m.out_lane_n_z0), int32_t(m.out_lane_n_z1), int32_t(m.out_lane_n_z2)};
  const int32_t ny[3] = {int32_t(m.out_lane_n_y0), int32_t(m.out_lane_n_y1), int32_t(m.out_lane_n_y2)};
  const int64_t rz[3] = {int64_t(m.out_lane_rho_z0), int64_t(m.out_lane_rho_z1), int64_t(m.out_lane_rho_z2)};
  const int64_t ry[3] = {int64_t(m.out_lane_rho_y0), int64_t(m.out_lane_rho_y1), int64_t(m.out_lane_rho_y2)};
  const int64_t b[3] = {int64_t(m.out_lane_b0), int64_t(m.out_lane_b1), int64_t(m.out_lane_b2)};
  for (int q = 0; q < 3; ++q) {
    for (int a = 0; a < 3; ++a) o.s[q].r[a] = r[q][a];
    o.s[q].l = l[q];
    o.s[q].d_z = dz[q];
    o.s[q].d_y = dy[q];
    o.n[q] = VertexIndex{nz[q], ny[q]};
    o.f[q] = VertexFrac{rz[q], ry[q], b[q]};
  }
  return o;
}

}  // namespace

TEST_CASE("rtl: hw/rtl/splitter.sv assembles and splits triangles as the C++ datapath (Verilator)", "[rtl]") {
  for (const int n_sub : {4, 16}) {
    ptp::host::CameraSpec cam;
    cam.n_sub = n_sub;
    ptp::test::DefaultView view = ptp::test::default_view(cam);
    view.fr.regs.coverage_exact = n_sub == 16;  // the k0 lanes' remainders in one of the two
    const FrameRegs& g = view.fr.regs;
    REQUIRE(g.k_max >= 4);
    for (const bool stalls : {true, false}) {
      INFO("N_sub " << n_sub << (stalls ? ", gaps and stalls" : ", full rate"));
      std::mt19937_64 rng(1460 + n_sub + (stalls ? 0 : 100));
      const Case cs = make_case(view, rng, 40000);
      INFO(cs.items.size() << " vertices, " << cs.want.size() << " outputs: " << cs.t.near << " near culls, "
                            << cs.t.unsplit << " unsplit, " << cs.t.degenerate << " degenerate, " << cs.t.split
                            << " split (" << cs.t.limited << " at k_max, " << cs.t.unfit << " on the wide path)");
      Vsplitter m;
      set_cfg(m, g);
      m.count_en = 1;
      ptp::test::StageRunStats st;
      const std::vector<Out> got =
          ptp::test::run_stage<Out>(m, cs.items, rng, stalls, set_in, get_out, st, 8 * cs.want.size() + 100);
      REQUIRE(got.size() == cs.want.size());
      std::size_t bad = 0, first_bad = 0;
      for (std::size_t i = 0; i < cs.want.size(); ++i)
        if (!(got[i] == cs.want[i]) && bad++ == 0) first_bad = i;
      INFO("first mismatch at output " << first_bad << " of " << cs.want.size() << ": mask " << got[first_bad].mask
                                       << " want " << cs.want[first_bad].mask << ", n_z0 " << got[first_bad].n[0].n_z
                                       << " want " << cs.want[first_bad].n[0].n_z);
      CHECK(bad == 0);
      CHECK(st.protocol_errors == 0);
      // the status registers on the counts port (--model rtl reads them) against the golden tally
      uint64_t children = 0, grid_vertices = 0;
      int max_k = 0;
      for (int k = 1; k <= g.k_max; ++k) {
        children += uint64_t(cs.t.depth[k]) * uint64_t(child_count(k));
        grid_vertices += uint64_t(cs.t.depth[k]) * uint64_t(grid_vertex_count(k));
        if (cs.t.depth[k] > 0) max_k = k;
      }
      CHECK(m.counts_triangles_in == uint64_t(cs.t.near + cs.t.unsplit + cs.t.degenerate + cs.t.split));
      CHECK(m.counts_culled_near == uint64_t(cs.t.near));
      CHECK(m.counts_culled_degenerate == uint64_t(cs.t.degenerate));
      CHECK(m.counts_triangles_split == uint64_t(cs.t.split));
      CHECK(m.counts_split_limited == uint64_t(cs.t.limited));
      CHECK(m.counts_split_children == children);
      CHECK(m.counts_split_vertices == grid_vertices);
      CHECK(int(m.counts_max_depth) == max_k);
      CHECK(m.counts_busy == 0);  // the last split's children all left
      // the cases the stream is built to reach
      CHECK(cs.t.near > 5);
      CHECK(cs.t.unsplit > 100);
      CHECK(cs.t.degenerate > 0);
      CHECK(cs.t.eop > 5);
      CHECK(cs.t.limited > 0);
      CHECK(cs.t.unfit > 10);
      int deep = 0;
      for (int k = 1; k <= g.k_max; ++k) deep += cs.t.depth[k] > 0;
      CHECK(deep >= 4);  // splits at four depths or more
      if (!stalls) {
        // one output a clock while children are issued, one input a clock otherwise: the clocks
        // are the items' max(1, outputs) summed, and a clock of latency
        uint64_t clocks = 0;
        for (const int o : cs.outputs) clocks += uint64_t(o > 1 ? o : 1);
        CHECK(st.clocks <= clocks + 2);
      }
      m.final();
    }
  }
}

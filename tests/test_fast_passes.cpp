// The fast model's restructured loops against the plain ones they replace: dp::process_encoded's
// strip passes against the one-pass decoder (tests/onepass_decoder.hpp), write for write and
// counter for counter, on streams and frames that reach every path (long strips, splits to the
// frame's k_max, triangles culled by l_near, both coverage modes).
#include <catch2/catch.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <random>
#include <utility>
#include <vector>

#include "host/default_scene.hpp"
#include "host/encode.hpp"
#include "host/uts.hpp"
#include "hw/datapath/strip_vertex.hpp"
#include "models/fast/lean_loop.hpp"
#include "fast_decoder_check.hpp"
#include "onepass_decoder.hpp"

using namespace ptp;

namespace {

// Every write in arrival order (the order is part of what the passes must keep).
struct RecordingSink {
  std::vector<std::pair<uint32_t, uint64_t>> w;
  void operator()(uint32_t addr, uint64_t key) { w.emplace_back(addr, key); }
};

std::vector<uint64_t> fields(const dp::Counters& c) {
  return {c.triangles_in,       c.culled_near,   c.culled_degenerate, c.triangles_split,
          c.split_limited,      c.split_children, c.off_screen,       c.hits,
          c.exact_rejected,     c.t_saturations, c.index_saturations, c.vertices_stage1,
          uint64_t(c.max_depth), c.split_vertices, c.culled_degenerate_split, c.unsplit_fact_passes,
          c.normals_coded};
}

struct Run {
  RecordingSink sink;
  dp::Counters n;
};

template <class F, class Scratch = dp::SplitScratch>
Run run_stream(const dp::StreamView& v, const dp::FrameRegs& regs, F process) {
  Run r;
  Scratch scratch;
  for (uint64_t c = 0; c < v.n_chunks; ++c) {
    dp::BitReader br{v.words, v.chunks[c].bit};
    process(regs, v.fmt, br, v.chunks[c].strips, scratch, r.n, r.sink);
  }
  return r;
}

}  // namespace

TEST_CASE("strip passes: process_encoded equals the one-pass decoder", "[strip_passes][fast]") {
  // The bench-core surface, small: a knot tube seen from its eq. (15) distance and from inside it.
  host::CameraSpec cam;
  cam.width = 160;
  cam.height = 120;
  host::DefaultScene ds = host::make_knot_grid(400, 24);
  const host::Bounds b = host::bounds(ds.mesh);
  const glm::dvec3 ext = b.extent();
  const double size = std::max(ext.x, std::max(ext.y, ext.z));
  const host::UtsParams uts =
      host::make_uts_params(host::dmin_eq15(size, cam), host::pixel_gamma(cam), 32, size, host::surface_area(ds.mesh));
  const host::GridMesh gm = host::quantize_mesh(ds.mesh, uts.delta_l);
  // (the knot is coarse for this view: wide offsets keep its strips long, and it splits deep)
  host::EncodeOptions chunked;
  chunked.n_off = 12;
  host::EncodeOptions whole = chunked;  // one chunk: strips up to STRIP_MAX_STEPS
  whole.chunk_triangles = 1u << 24;
  whole.cone_deg = 180.0;
  const host::EncodedStream streams[] = {host::encode(gm, chunked), host::encode(gm, whole)};
  REQUIRE(streams[1].stats.mean_strip_triangles() > 100.0);
  for (const host::EncodedStream& es : streams) CHECK(test::check_fast_decoder(es.view()) == es.stats.triangles);
  int checked = 0;
  for (const host::EncodedStream& es : streams)
    for (const double near : {uts.d_min / 8, uts.d_min + 0.3 * ext.z})  // nothing culled; the front culled
      for (const int n_sub : {1, 4, 16})
        for (const bool exact : {false, true}) {
          cam.n_sub = n_sub;
          cam.eye = b.centre() + glm::dvec3(0.01 * size, 0.02 * size, uts.d_min + 0.5 * ext.z);
          host::FrameOptions fo;
          fo.near = near;
          fo.object_radius = es.radius;
          fo.coverage_exact = exact;
          const host::Frame fr = host::make_frame(cam, es.xf, fo);
          const dp::StreamView v = es.view();
          const Run a = run_stream(v, fr.regs, [](auto&&... x) { dp::process_encoded(x..., true); });
          const Run s = run_stream(v, fr.regs, [](auto&&... x) { dp::process_encoded(x..., false); });
          const Run o = run_stream(v, fr.regs, [](auto&&... x) { test::process_encoded_onepass(x...); });
          // the fast model's loop with the lean path (models/fast/lean_loop.hpp), both forms
          const auto lean = [](bool simd) {
            return [simd](auto&&... x) { fast::process_encoded_lean(x..., simd); };
          };
          const Run la = run_stream<decltype(lean(true)), fast::LeanScratch>(v, fr.regs, lean(true));
          const Run ls = run_stream<decltype(lean(false)), fast::LeanScratch>(v, fr.regs, lean(false));
          INFO("n_sub " << n_sub << " exact " << exact << " near " << near);
          CHECK(fields(la.n) == fields(o.n));
          CHECK(la.sink.w == o.sink.w);
          CHECK(fields(ls.n) == fields(o.n));
          CHECK(ls.sink.w == o.sink.w);
          CHECK(fields(a.n) == fields(o.n));
          CHECK(a.sink.w == o.sink.w);
          CHECK(fields(s.n) == fields(o.n));
          CHECK(s.sink.w == o.sink.w);
          CHECK(a.n.triangles_in == es.stats.triangles);
          CHECK(a.n.hits > 0);
          CHECK((a.n.culled_near > 0) == (near > uts.d_min));
          if (n_sub == 16) CHECK(a.n.triangles_split > 0);
          ++checked;
        }
  CHECK(checked == 24);
}

namespace {
void check_vertex_forms(const dp::FrameRegs& g, const std::vector<std::array<int32_t, 3>>& p, uint64_t* fixups) {
  const std::size_t n = p.size();
  std::vector<int32_t> x(n + 8), y(n + 8), z(n + 8);
  for (std::size_t i = 0; i < n; ++i) {
    x[i] = p[i][0];
    y[i] = p[i][1];
    z[i] = p[i][2];
  }
  std::vector<dp::TripleVertex> vec(n), sca(n);
  dp::load_strip_vertices(g, x.data(), y.data(), z.data(), uint32_t(n), vec.data(), true);
  dp::load_strip_vertices(g, x.data(), y.data(), z.data(), uint32_t(n), sca.data(), false);
  for (std::size_t i = 0; i < n; ++i) {
    const dp::TripleVertex &a = vec[i], &b = sca[i];
    INFO("vertex " << x[i] << " " << y[i] << " " << z[i]);
    REQUIRE(std::vector<int64_t>{a.v[0], a.v[1], a.v[2], a.s.r[0], a.s.r[1], a.s.r[2], a.s.l, a.s.d_z, a.s.d_y,
                                 a.idx.n_z, a.idx.n_y, a.saturated} ==
            std::vector<int64_t>{b.v[0], b.v[1], b.v[2], b.s.r[0], b.s.r[1], b.s.r[2], b.s.l, b.s.d_z, b.s.d_y,
                                 b.idx.n_z, b.idx.n_y, b.saturated});
    // an independent check of the scalar indices: plain integer ceilings (eqs. 4, 6)
    if (b.s.l >= g.l_near) {
      const int64_t l2 = 2 * b.s.l;
      const auto ceil_sat = [&](int64_t d) {
        const int64_t a2 = 2 * d + b.s.l;
        int64_t q = a2 >= 0 ? (a2 + l2 - 1) / l2 : -((-a2) / l2);
        return int32_t(std::max<int64_t>(-dp::INDEX_SAT, std::min<int64_t>(dp::INDEX_SAT, q)));
      };
      REQUIRE(b.idx.n_z == ceil_sat(b.s.d_z));
      REQUIRE(b.idx.n_y == ceil_sat(b.s.d_y));
      // exactly on a ray boundary: where the vector form hands the lane to the scalar one
      if ((2 * b.s.d_z + b.s.l) % l2 == 0 || (2 * b.s.d_y + b.s.l) % l2 == 0) ++*fixups;
    }
  }
}
}  // namespace

TEST_CASE("strip vertices: the vector form equals the scalar form", "[strip_passes][simd]") {
  if (!dp::vertex_simd_enabled()) WARN("this CPU has no AVX-512 (or PTP_SIMD=0): the vector form is the scalar one");
  std::mt19937_64 rng(15);
  // 1. Axis-aligned registers where quotients are small exact fractions: many estimates land on an
  //    integer (the scalar fix-up), l < l_near (z <= 0) and saturated indices (|x| >> z).
  {
    dp::FrameRegs g;
    g.f[2] = int64_t(1) << dp::SCREEN.frac_bits;   // f = (0, 0, 1): l = z
    g.n_z[0] = int64_t(1) << dp::PLANE.frac_bits;  // d_z = x, d_y = y
    g.n_y[1] = int64_t(1) << dp::PLANE.frac_bits;
    g.l_near = 1;
    std::vector<std::array<int32_t, 3>> p;
    for (int zz = -2; zz <= 12; ++zz)
      for (int xx = -30; xx <= 30; ++xx)
        for (int yy : {-7, -1, 0, 1, 3, 6}) p.push_back({xx, yy, zz});
    for (int32_t big : {dp::VERTEX_MAX, -dp::VERTEX_MAX, 1 << 20, -(1 << 20)}) {
      p.push_back({big, 0, 1});
      p.push_back({0, big, 1});
      p.push_back({big, big, dp::VERTEX_MAX});
    }
    uint64_t fixups = 0;
    check_vertex_forms(g, p, &fixups);
    CHECK(fixups > 100);
  }
  // 2. Frames of random cameras around random vertices of the whole vertex range.
  std::uniform_int_distribution<int32_t> coord(-dp::VERTEX_MAX, dp::VERTEX_MAX);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int trial = 0; trial < 40; ++trial) {
    host::CameraSpec cam;
    cam.width = 64 << (trial % 4);
    cam.height = cam.width * 3 / 4;
    cam.n_sub = 1 << (2 * (trial % 3));
    cam.eye = {u(rng) * 3e6, u(rng) * 3e6, u(rng) * 3e6};
    cam.view = {u(rng), u(rng), u(rng) + 1.5};
    cam.fov_deg = 20.0 + 100.0 * (u(rng) + 1.0) / 2.0;
    host::FrameOptions fo;
    fo.near = 1.0;
    const host::Frame fr = host::make_frame(cam, host::ObjectTransform{}, fo);
    std::vector<std::array<int32_t, 3>> p(1003);  // not a multiple of 8: the last lanes are unused
    for (auto& v : p) v = {coord(rng), coord(rng), coord(rng)};
    uint64_t fixups = 0;
    check_vertex_forms(fr.regs, p, &fixups);
  }
}

namespace {
// Both forms of dp::split_grid on one parent, field for field; the indices also against plain
// integer ceilings of the unrounded grid point. Returns the grid points exactly on a ray boundary.
uint64_t check_grid_forms(const dp::VertexState& a, const dp::VertexState& b, const dp::VertexState& c, int k,
                          bool exact) {
  const int count = dp::grid_vertex_count(k);
  std::vector<dp::VertexState> sv(count), ss(count);
  std::vector<dp::VertexIndex> iv(count), is(count);
  std::vector<dp::VertexFrac> fv(count), fs(count);
  const bool fits = dp::cover_fits64(a, b, c, k);
  const bool satv = dp::split_grid(a, b, c, k, fits, exact, sv.data(), iv.data(), fv.data(), true);
  const bool sats = dp::split_grid(a, b, c, k, fits, exact, ss.data(), is.data(), fs.data(), false);
  REQUIRE(satv == sats);
  uint64_t on_boundary = 0;
  const int nn = 1 << k;
  for (int j = 0; j <= nn; ++j)
    for (int i = 0; i + j <= nn; ++i) {
      const int q = dp::grid_vertex(i, j, k);
      INFO("k " << k << " i " << i << " j " << j);
      const dp::VertexState &x = sv[q], &y = ss[q];
      REQUIRE(std::vector<int64_t>{x.r[0], x.r[1], x.r[2], x.l, x.d_z, x.d_y, iv[q].n_z, iv[q].n_y} ==
              std::vector<int64_t>{y.r[0], y.r[1], y.r[2], y.l, y.d_z, y.d_y, is[q].n_z, is[q].n_y});
      if (exact)
        REQUIRE(std::vector<int64_t>{fv[q].rho_z, fv[q].rho_y, fv[q].b} ==
                std::vector<int64_t>{fs[q].rho_z, fs[q].rho_y, fs[q].b});
      if (!fits) continue;
      const int64_t L = dp::bary_exact64(a.l, b.l, c.l, i, j, k), l2 = 2 * L;
      const auto ceil_sat = [&](int64_t d) {
        const int64_t a2 = 2 * d + L;
        if (a2 % l2 == 0) ++on_boundary;
        const int64_t q = a2 >= 0 ? (a2 + l2 - 1) / l2 : -((-a2) / l2);
        return int32_t(std::max<int64_t>(-dp::INDEX_SAT, std::min<int64_t>(dp::INDEX_SAT, q)));
      };
      REQUIRE(is[q].n_z == ceil_sat(dp::bary_exact64(a.d_z, b.d_z, c.d_z, i, j, k)));
      REQUIRE(is[q].n_y == ceil_sat(dp::bary_exact64(a.d_y, b.d_y, c.d_y, i, j, k)));
    }
  return on_boundary;
}
}  // namespace

TEST_CASE("split grid: the vector form equals the scalar form", "[strip_passes][simd]") {
  if (!dp::vertex_simd_enabled()) WARN("this CPU has no AVX-512 (or PTP_SIMD=0): the vector form is the scalar one");
  std::mt19937_64 rng(1515);
  const auto uni = [&](int64_t lo, int64_t hi) { return std::uniform_int_distribution<int64_t>(lo, hi)(rng); };
  // 1. Small integer values: many grid points exactly on a ray boundary (the scalar fix-up), and
  //    saturated indices (|d| >> l).
  uint64_t on_boundary = 0;
  for (int trial = 0; trial < 60; ++trial) {
    const int k = 1 + trial % 6;
    dp::VertexState v[3];
    for (auto& s : v) {
      s.l = uni(1, 6);
      s.d_z = trial % 5 == 4 ? uni(-(int64_t(1) << 40), int64_t(1) << 40) : uni(-20, 20);
      s.d_y = uni(-20, 20);
      for (auto& r : s.r) r = uni(-1000, 1000);
    }
    on_boundary += check_grid_forms(v[0], v[1], v[2], k, trial % 2 == 1);
  }
  CHECK(on_boundary > 200);  // 402 with this seed
  // 2. Random values of the whole range the 64-bit path takes (cover_fits64), r and l on both of
  //    bary's paths (differences beyond 2^53 take the 128-bit one), every depth to K_MAX_LIMIT;
  //    and parents outside the 64-bit path (the scalar form for both).
  for (int trial = 0; trial < 80; ++trial) {
    const int k = 1 + trial % dp::K_MAX_LIMIT;
    if (k == dp::K_MAX_LIMIT && trial > 40) continue;  // the largest grid twice is enough
    const bool wide_r = trial % 3 == 0, outside = trial % 7 == 6;
    dp::VertexState v[3];
    for (auto& s : v) {
      s.l = uni(1, (int64_t(1) << (45 - k)) - 1);
      const int64_t dm = (int64_t(1) << (outside ? 61 - k : 60 - k)) - 1;
      s.d_z = uni(-dm, dm);
      s.d_y = uni(-(dm >> uni(0, 20)), dm >> uni(0, 20));
      for (auto& r : s.r) r = wide_r ? uni(-(int64_t(1) << 60), int64_t(1) << 60) : uni(-(int64_t(1) << 32), int64_t(1) << 32);
    }
    if (!outside) REQUIRE(dp::cover_fits64(v[0], v[1], v[2], k));
    check_grid_forms(v[0], v[1], v[2], k, trial % 2 == 0);
  }
}

namespace {
// Every write and every V_vm it is told of (probe), in arrival order.
struct ProbingSink {
  std::vector<std::vector<int64_t>> w;
  void probe(const dp::VertexState& s) { w.push_back({s.r[0], s.r[1], s.r[2], s.l, s.d_z, s.d_y}); }
  void operator()(uint32_t addr, uint64_t key) { w.push_back({int64_t(addr), int64_t(key)}); }
};
}  // namespace

TEST_CASE("split in lanes: split_triangle's writes and counters", "[strip_passes][simd]") {
  // fast::split_triangle_lanes (models/fast/split_lanes.hpp) against dp::split_triangle's scalar form
  // on one parent at a time: the same writes in the same order, the same V_vm told to the sink
  // before each, the same counters.
  if (!dp::vertex_simd_enabled()) WARN("this CPU has no AVX-512 (or PTP_SIMD=0): the lane form is not run");
  std::mt19937_64 rng(1507);
  const auto uni = [&](int64_t lo, int64_t hi) { return std::uniform_int_distribution<int64_t>(lo, hi)(rng); };
  dp::SplitScratch s1, s2;
  fast::GridLanes grid;
  dp::Counters total;
  for (int trial = 0; trial < 240; ++trial) {
    const int k = 1 + trial % dp::K_MAX_LIMIT;
    if (k >= 7 && trial > 60) continue;  // the largest grids a few times are enough
    const bool wide = trial % 4 == 3;    // the whole 64-bit range (indices mostly saturated or off screen)
    dp::VertexState v[3];
    for (auto& s : v) {
      if (wide) {
        s.l = uni(1, (int64_t(1) << (45 - k)) - 1);
        const int64_t dm = (int64_t(1) << (60 - k)) - 1;
        s.d_z = uni(-dm, dm) >> uni(0, 30);
        s.d_y = uni(-dm, dm) >> uni(0, 30);
        for (auto& r : s.r) r = uni(-(int64_t(1) << 60), int64_t(1) << 60);
      } else {  // small values: grid points on ray boundaries, children on and off screen
        s.l = uni(1, 6);
        s.d_z = trial % 5 == 4 ? uni(-(int64_t(1) << 40), int64_t(1) << 40) : uni(-20, 20);
        s.d_y = uni(-20, 20);
        for (auto& r : s.r) r = uni(-1000, 1000);
      }
    }
    REQUIRE(dp::cover_fits64(v[0], v[1], v[2], k));
    dp::FrameRegs g;
    g.half_w = 12;
    g.half_h = 9;
    g.t_shift = int32_t(trial % 3);
    g.coverage_exact = trial % 2;
    const dp::Cross cross{{3, -5, 7}};
    dp::LazyNormal c1{cross}, c2{cross};
    dp::Counters n1, n2;
    ProbingSink w1, w2;
    dp::split_triangle(g, v[0], v[1], v[2], k, c1, s1, n1, w1, false);
#ifdef PTP_VERTEX_AVX512
    if (dp::vertex_simd_enabled()) fast::split_triangle_lanes(g, v[0], v[1], v[2], k, c2, grid, s2, n2, w2);
    else
#endif
      dp::split_triangle(g, v[0], v[1], v[2], k, c2, s2, n2, w2, false);
    INFO("trial " << trial << " k " << k);
    REQUIRE(fields(n2) == fields(n1));
    REQUIRE(w2.w == w1.w);
    total.add(n1);
  }
  // the parents reach every outcome of a child
  CHECK(total.hits > 1000);
  CHECK(total.off_screen > 1000);
  CHECK(total.exact_rejected > 100);
  CHECK(total.index_saturations > 0);
  CHECK(total.max_depth == dp::K_MAX_LIMIT);
}

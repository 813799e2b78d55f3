// Numerical stress: the documented behaviour (cull, clamp, split, count) at the edges of the
// geometry and of the formats, never a silent wrap, a crash or a hang.
#include <catch2/catch.hpp>

#include <cmath>
#include <random>
#include <set>

#include <glm/geometric.hpp>

#include "host/camera.hpp"
#include "hw/datapath/processor.hpp"
#include "models/util/error.hpp"

using namespace ptp;
using namespace ptp::dp;

namespace {
// h at the origin looking along +z, p_sub = 1/64, 64 x 48 sub-samples.
FrameRegs regs() {
  FrameRegs g;
  g.n_z[0] = 64LL << PLANE.frac_bits;
  g.n_y[1] = 64LL << PLANE.frac_bits;
  g.f[2] = 1LL << SCREEN.frac_bits;
  g.half_w = 32;
  g.half_h = 24;
  g.l_near = 100LL << D_FRAC;  // near = 100 grid units
  g.k_max = 6;
  return g;
}
struct Run {
  Counters n;
  std::vector<std::pair<uint32_t, uint64_t>> writes;
};
Run run(const FrameRegs& g, const int32_t a[3], const int32_t b[3], const int32_t c[3]) {
  Run r;
  SplitScratch scr;
  auto sink = [&](uint32_t addr, uint64_t key) { r.writes.push_back({addr, key}); };
  const VertexState sa = stage1(g, a), sb = stage1(g, b), sc = stage1(g, c);
  auto idx = [&](const VertexState& s) { return s.l >= g.l_near ? ray_index(s) : VertexIndex{0, 0}; };
  process_triangle(g, a, b, c, sa, sb, sc, idx(sa), idx(sb), idx(sc), scr, r.n, sink);
  // every triangle is accounted for
  const Counters& n = r.n;
  CHECK(n.triangles_in == n.culled_near + n.culled_degenerate + n.triangles_split + n.triangles_unsplit());
  std::size_t bad = 0;
  for (const auto& w : r.writes) bad += w.first >= uint32_t(4 * g.half_w * g.half_h);
  CHECK(bad == 0);
  return r;
}
}  // namespace

TEST_CASE("stress: vertices behind h, in its plane, and just past the near limit", "[stress]") {
  const FrameRegs g = regs();
  const int32_t a[3] = {0, 0, -50}, b[3] = {10, 0, 500}, c[3] = {0, 10, 500};
  CHECK(run(g, a, b, c).n.culled_near == 1);  // behind
  const int32_t d[3] = {0, 0, 0};
  CHECK(run(g, d, b, c).n.culled_near == 1);  // in h's plane (e = 0): no division by zero
  const int32_t e[3] = {0, 0, 99}, f[3] = {0, 0, 100}, h[3] = {1, 0, 100}, k[3] = {0, 1, 100};
  CHECK(run(g, e, b, c).n.culled_near == 1);  // just inside the near limit
  const Run r = run(g, f, h, k);              // exactly at it: processed
  CHECK(r.n.culled_near == 0);
  CHECK(r.n.triangles_in == 1);
}

TEST_CASE("stress: huge quotients near h saturate, split at most k_max deep, and count", "[stress]") {
  const FrameRegs g = regs();
  // at e = 100 a 2000-unit triangle spans 1280 sub-pixels: far beyond the screen and k_max
  const int32_t a[3] = {-1000, -1000, 100}, b[3] = {1000, -1000, 100}, c[3] = {-1000, 1000, 100};
  const Run r = run(g, a, b, c);
  CHECK(r.n.triangles_split == 1);
  CHECK(r.n.split_limited == 1);
  CHECK(r.n.max_depth == 6);
  CHECK(r.n.triangles_processed() == 4096);
  CHECK(r.n.off_screen > 0);  // children whose ray falls outside the 64 x 48 screen
  CHECK(r.n.hits > 0);        // and the on-screen part is still drawn
  // a vertex absurdly far off axis: its index saturates and the triangle's ray is off screen
  const int32_t p[3] = {VERTEX_MAX, 0, 200}, q[3] = {VERTEX_MAX, 5, 200}, s[3] = {VERTEX_MAX - 5, 0, 200};
  const VertexIndex ip = ray_index(stage1(g, p));
  CHECK(ip.n_z == INDEX_SAT);
  const Run r2 = run(g, p, q, s);
  CHECK(r2.writes.empty());
}

TEST_CASE("stress: triangles straddling the screen edges and corners write only on screen", "[stress]") {
  const FrameRegs g = regs();
  // the screen spans x in [-32, 32) and y in [-24, 24) sub-pixels; at e = 6400 one grid unit is
  // 0.01 sub-pixels, so a triangle of 300 units spans 3 sub-pixels
  for (int corner = 0; corner < 4; ++corner) {
    const int sx = corner & 1 ? 1 : -1, sy = corner & 2 ? 1 : -1;
    const int32_t cx = sx * 3200, cy = sy * 2400;  // exactly at the corner
    // a triangle around the corner: part of it on screen, part off
    const int32_t a[3] = {cx - 150, cy - 150, 6400}, b[3] = {cx + 150, cy - 150, 6400}, c[3] = {cx, cy + 150, 6400};
    const Run r = run(g, a, b, c);
    CHECK(r.n.triangles_split == 1);
    CHECK(r.n.off_screen > 0);
    CHECK(r.n.hits > 0);
  }
}

TEST_CASE("stress: degenerate triangles are culled where they would matter, never written", "[stress]") {
  const FrameRegs g = regs();
  const int32_t a[3] = {0, 0, 640}, b[3] = {40, 40, 640}, c[3] = {80, 80, 640};  // collinear
  const Run r1 = run(g, a, b, c);
  CHECK(r1.writes.empty());
  CHECK(r1.n.culled_degenerate == 1);  // it spans 8 sub-pixels: the splitter would have split it
  const Run r2 = run(g, a, a, b);      // repeated vertex
  CHECK(r2.writes.empty());
  const Run r3 = run(g, a, a, a);      // a point
  CHECK(r3.writes.empty());
  CHECK(r3.n.triangles_in == 1);
}

TEST_CASE("stress: distances from D_min to 1000 D_min keep t inside its format", "[stress]") {
  // A UTS triangle seen from ever farther away: host set-up chooses t_shift, nothing saturates.
  for (double dist : {1.0, 10.0, 100.0, 1000.0}) {
    host::CameraSpec cam;
    cam.width = 64;
    cam.height = 48;
    cam.eye = glm::dvec3(0, 0, 2.0 * dist);
    cam.view = glm::dvec3(0, 0, -1);
    host::ObjectTransform xf;
    xf.delta_l = 2.0 * 2.0 * std::tan(0.5 * 45.0 * M_PI / 180.0) / 64 / 32;  // L_max/32 at D_min = 2
    host::FrameOptions fo;
    fo.near = 0.25;
    fo.object_radius = 1.0;
    const host::Frame fr = host::make_frame(cam, xf, fo);
    // a triangle straddling the central ray (0.5, 0.5) sub-pixels, half a pixel wide at any distance
    const double px = fr.p_sub * 2.0 * dist / xf.delta_l;  // one pixel at that distance, grid units
    const int32_t a[3] = {int32_t(0.3 * px), int32_t(0.3 * px), 0}, b[3] = {int32_t(0.8 * px), int32_t(0.3 * px), 0},
                  c[3] = {int32_t(0.3 * px), int32_t(0.8 * px), 0};
    const Run r = run(fr.regs, a, b, c);
    CHECK(r.n.t_saturations == 0);
    CHECK(r.n.culled_near == 0);
    INFO("distance " << dist << " x D_min, t_shift " << fr.regs.t_shift);
    REQUIRE(r.writes.size() == 1);
    // t is |h - a|^2 in grid units (a: the first of three equally near vertices), to within
    // the t_shift quantisation
    // (the processor's h: the register, quantised to 1/16 grid unit)
    const glm::dvec3 h(std::ldexp(double(fr.regs.h[0]), -H.frac_bits), std::ldexp(double(fr.regs.h[1]), -H.frac_bits),
                       std::ldexp(double(fr.regs.h[2]), -H.frac_bits));
    const double want = std::pow(a[0] - h.x, 2) + std::pow(a[1] - h.y, 2) + std::pow(a[2] - h.z, 2);
    const double got = std::ldexp(double(fb_key_t(r.writes.front().second)), fr.regs.t_shift);
    CHECK(std::fabs(got - want) / want < 1e-6);
  }
}

TEST_CASE("stress: a camera beyond the eye-position format is refused, not wrapped", "[stress]") {
  host::CameraSpec cam;
  cam.width = 64;
  cam.height = 48;
  cam.eye = glm::dvec3(0, 0, 1e9);  // 10^9 world units with a grid step of 1e-3: 2^40 grid units
  cam.view = glm::dvec3(0, 0, -1);
  host::ObjectTransform xf;
  xf.delta_l = 1e-3;
  CHECK_THROWS_AS(host::make_frame(cam, xf, host::FrameOptions{}), Error);
  cam.eye = glm::dvec3(std::nan(""), 0, 0);
  CHECK_THROWS_AS(host::make_frame(cam, xf, host::FrameOptions{}), Error);
}

TEST_CASE("stress: random triangles anywhere never break the accounting or the address range", "[stress]") {
  const FrameRegs g = regs();
  std::mt19937_64 rng(7);
  std::uniform_int_distribution<int32_t> any(-VERTEX_MAX, VERTEX_MAX), small(-2000, 2000);
  Counters total;
  SplitScratch scr;
  uint64_t writes = 0, bad_addr = 0;
  auto sink = [&](uint32_t addr, uint64_t) {
    bad_addr += addr >= uint32_t(4 * g.half_w * g.half_h);
    ++writes;
  };
  for (int n = 0; n < 50000; ++n) {
    int32_t v[3][3];
    const bool far = n & 1;
    for (auto& p : v)
      for (int q = 0; q < 3; ++q) p[q] = far ? any(rng) : small(rng) + (q == 2 ? 700 : 0);
    VertexState s[3];
    VertexIndex ix[3];
    for (int k = 0; k < 3; ++k) {
      s[k] = stage1(g, v[k]);
      ix[k] = s[k].l >= g.l_near ? ray_index(s[k]) : VertexIndex{0, 0};
    }
    process_triangle(g, v[0], v[1], v[2], s[0], s[1], s[2], ix[0], ix[1], ix[2], scr, total, sink);
  }
  CHECK(total.triangles_in == 50000);
  CHECK(total.triangles_in == total.culled_near + total.culled_degenerate + total.triangles_split + total.triangles_unsplit());
  CHECK(total.hits == writes);
  CHECK(bad_addr == 0);
  CHECK(total.split_limited > 0);  // the far ones are huge
}

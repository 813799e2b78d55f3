// Numerical stress: the documented behaviour (cull, clamp, split, count) at the edges of the
// geometry and of the formats, never a silent wrap, a crash or a hang.
#include <catch2/catch.hpp>

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>
#include <set>
#include <string>

#include <glm/geometric.hpp>

#include "host/camera.hpp"
#include "hw/datapath/processor.hpp"
#include "models/util/error.hpp"

#ifndef PTP_BIN
#define PTP_BIN "ptp"
#endif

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

// ---- Overflow counters by stage (issue 7): every run-time saturation is counted ----------------

namespace {
// ceil((2d + l) / 2l) without saturation: the index the formats would give with unbounded width.
int64_t exact_index(__int128 d, __int128 l) {
  const __int128 a = 2 * d + l, b = 2 * l;
  __int128 q = a / b;  // truncates toward zero
  if (q * b < a) ++q;  // ceiling
  return int64_t(q);
}
struct ExactIndex {
  int64_t z, y;
};
}  // namespace

TEST_CASE("stress: a saturated ray index is counted (stage index) and changes no write", "[stress][overflow]") {
  FrameRegs g = regs();
  g.k_max = 3;  // small: children stay large, so some straddle the saturation bound
  g.t_shift = 24;  // |r|^2 up to 3 * (8 * 10^7)^2: fits 32 bits after the shift (t is not under test)
  std::mt19937_64 rng(11);
  // triangles near h (e 100..400 grid units) spanning up to 10^7 grid units sideways: quotients of
  // up to 64 * 10^7 / 100 sub-pixels, far past INDEX_SAT = 32767
  std::uniform_int_distribution<int32_t> lateral(-5000000, 5000000), depth(100, 400), near_axis(-40, 40);
  uint64_t counted = 0, expected = 0, writes = 0, with_sat_and_write = 0;
  SplitScratch scr;
  for (int n = 0; n < 3000; ++n) {
    int32_t v[3][3];
    for (int k = 0; k < 3; ++k) {
      const bool far = (n + k) % 3 != 0;  // one vertex near the axis, two far off it
      v[k][0] = far ? lateral(rng) : near_axis(rng);
      v[k][1] = far ? lateral(rng) : near_axis(rng);
      v[k][2] = depth(rng);
    }
    Counters c;
    std::vector<std::pair<uint32_t, uint64_t>> got, want;
    auto sink = [&](uint32_t addr, uint64_t key) { got.push_back({addr, key}); };
    VertexState s[3];
    VertexIndex ix[3];
    for (int k = 0; k < 3; ++k) {
      s[k] = stage1(g, v[k]);
      ix[k] = s[k].l >= g.l_near ? ray_index(s[k]) : VertexIndex{0, 0};
    }
    process_triangle(g, v[0], v[1], v[2], s[0], s[1], s[2], ix[0], ix[1], ix[2], scr, c, sink);
    counted += c.index_saturations;
    CHECK(c.t_saturations == 0);
    // The same triangle with unbounded indices, written out independently of processor.hpp's
    // control flow: split depth by eq. (13) with the issue-13 margin (on the saturated indices, as
    // the hardware has them), children on the barycentric grid (unrounded for the indices,
    // child_vertex for V_vm), eq. (7), eq. (8).
    const int64_t l_vm = std::min({s[0].l, s[1].l, s[2].l});
    REQUIRE(l_vm >= g.l_near);
    const Cross cross = face_cross(v[0], v[1], v[2]);
    int kk = 0;
    __int128 dd = 0;
    auto spread = [](int64_t a, int64_t b, int64_t c) { return __int128(std::max({a, b, c})) - std::min({a, b, c}); };
    const bool one = spread(ix[0].n_z, ix[1].n_z, ix[2].n_z) <= 1 && spread(ix[0].n_y, ix[1].n_y, ix[2].n_y) <= 1;
    const __int128 dl = spread(s[0].l, s[1].l, s[2].l);
    for (int ax = 0; ax < 2; ++ax) {
      auto d = [&](int q) { return ax ? s[q].d_y : s[q].d_z; };
      auto nx = [&](int q) { return int64_t(ax ? ix[q].n_y : ix[q].n_z); };
      const int64_t x = std::max({nx(0), nx(1), nx(2), 2 - nx(0), 2 - nx(1), 2 - nx(2)});
      dd = std::max(dd, spread(d(0), d(1), d(2)) + (one ? 0 : x * dl));
    }
    while (kk < g.k_max && (dd >> kk) >= l_vm) ++kk;
    if (cross.zero() && kk > 0) continue;  // nothing to split
    const int nn = 1 << kk;
    struct Kid {
      VertexState s;
      __int128 dz, dy, l;
    };
    auto ub = [&](int64_t a, int64_t b, int64_t c, int i, int j) {
      return __int128(a) * nn + __int128(b - a) * i + __int128(c - a) * j;
    };
    auto vert = [&](int i, int j) {
      return Kid{child_vertex(s[0], s[1], s[2], i, j, kk), ub(s[0].d_z, s[1].d_z, s[2].d_z, i, j),
                 ub(s[0].d_y, s[1].d_y, s[2].d_y, i, j), ub(s[0].l, s[1].l, s[2].l, i, j)};
    };
    auto emit = [&](const Kid& ka, const Kid& kb, const Kid& kc) {
      const VertexState &a = ka.s, &b = kb.s, &cc = kc.s;
      const VertexState* t[3] = {&a, &b, &cc};
      const Kid* kt[3] = {&ka, &kb, &kc};
      ExactIndex e[3];
      bool sat = false;
      for (int q = 0; q < 3; ++q) {
        e[q] = {exact_index(kt[q]->dz, kt[q]->l), exact_index(kt[q]->dy, kt[q]->l)};
        sat = sat || std::llabs(e[q].z) >= INDEX_SAT || std::llabs(e[q].y) >= INDEX_SAT;
      }
      expected += sat;
      const bool fact = (e[0].z != e[1].z || e[0].z != e[2].z) && (e[0].y != e[1].y || e[0].y != e[2].y);
      if (!fact || cross.zero()) return;
      const int64_t rz = std::min({e[0].z, e[1].z, e[2].z}), ry = std::min({e[0].y, e[1].y, e[2].y});
      const int64_t col = rz - 1 + g.half_w, row = g.half_h - ry;
      if (col < 0 || row < 0 || col >= 2 * g.half_w || row >= 2 * g.half_h) return;
      const int m = nearest_vertex(a, b, cc);
      bool ts;
      const uint32_t tt = t_param(*t[m], g.t_shift, &ts);
      want.push_back({uint32_t(row * 2 * g.half_w + col), fb_key(tt, normal_code(cross))});
      with_sat_and_write += sat;
    };
    for (int j = 0; j < nn; ++j)
      for (int i = 0; i + j < nn; ++i) {
        emit(vert(i, j), vert(i + 1, j), vert(i, j + 1));
        if (i + j + 1 < nn) emit(vert(i + 1, j), vert(i + 1, j + 1), vert(i, j + 1));
      }
    std::sort(got.begin(), got.end());
    std::sort(want.begin(), want.end());
    INFO("triangle " << n);
    REQUIRE(got == want);
    writes += got.size();
  }
  INFO("saturations " << counted << ", writes " << writes << ", writes of children with a saturated index "
                      << with_sat_and_write);
  CHECK(counted == expected);
  CHECK(counted > 1000);             // the test really drives the saturation
  CHECK(with_sat_and_write > 100);   // ... including children that still write (their ray is exact)
}

TEST_CASE("stress: an unsplit triangle far off axis saturates, is counted once, writes nothing", "[stress][overflow]") {
  const FrameRegs g = regs();
  const int32_t p[3] = {VERTEX_MAX, 0, 200}, q[3] = {VERTEX_MAX, 1, 200}, s[3] = {VERTEX_MAX - 1, 0, 200};
  const Run r = run(g, p, q, s);
  CHECK(r.n.triangles_split == 0);
  CHECK(r.n.index_saturations == 1);
  CHECK(r.writes.empty());
  // the same shape on screen: no saturation
  const int32_t a[3] = {0, 0, 6400}, b[3] = {150, 0, 6400}, c[3] = {0, 150, 6400};
  CHECK(run(g, a, b, c).n.index_saturations == 0);
}

TEST_CASE("stress: t beyond its format saturates to T_MAX and is counted (stage t)", "[stress][overflow]") {
  FrameRegs g = regs();
  g.t_shift = 0;  // t in whole grid units^2: saturates from |r| >= 2^16 grid units
  g.k_max = 0;
  // at e = 70000 grid units (one sub-pixel = 1094 units) across the ray line at 547 units:
  // |r|^2 = 4.9005e9 > T_MAX = 2^32 - 2
  const int32_t a[3] = {500, 500, 70000}, b[3] = {600, 500, 70000}, c[3] = {500, 600, 70000};
  const Run r = run(g, a, b, c);
  REQUIRE(r.writes.size() == 1);
  CHECK(r.n.t_saturations == 1);
  CHECK(fb_key_t(r.writes.front().second) == T_MAX);
  CHECK(fb_key_t(r.writes.front().second) != fb_key_t(FB_EMPTY));  // a saturated t is not "empty"
  // with a coarser t register it fits: exact, not counted
  g.t_shift = 2;
  const Run r2 = run(g, a, b, c);
  REQUIRE(r2.writes.size() == 1);
  CHECK(r2.n.t_saturations == 0);
  const uint64_t want = 500 * 500 * 2 + uint64_t(70000) * 70000;  // nearest: the first of equals
  CHECK(fb_key_t(r2.writes.front().second) == want / 4);
}

TEST_CASE("stress: coordinates at the extremes of the vertex and eye formats never wrap", "[stress][overflow]") {
  // |V| = VERTEX_MAX and |h| at the top of format H: stage 1 against 128-bit arithmetic.
  FrameRegs g = regs();
  const int64_t h_max = (int64_t(1) << (H.int_bits + H.frac_bits)) - 1;
  const int64_t n_max = (int64_t(1) << (PLANE.int_bits + PLANE.frac_bits)) - 1;
  const int64_t f_max = int64_t(1) << SCREEN.frac_bits;  // a unit vector's largest component
  for (int sgn : {-1, 1}) {
    for (int q = 0; q < 3; ++q) {
      g.h[q] = -sgn * h_max;
      g.n_z[q] = sgn * n_max;
      g.n_y[q] = -sgn * n_max;
      g.f[q] = sgn * f_max;
    }
    const int32_t v[3] = {sgn * VERTEX_MAX, sgn * VERTEX_MAX, sgn * VERTEX_MAX};
    const VertexState s = stage1(g, v);
    __int128 dz = 0, dy = 0, l = 0;
    for (int q = 0; q < 3; ++q) {
      const __int128 r = __int128(v[q]) * (1 << R.frac_bits) - g.h[q];
      CHECK(s.r[q] == int64_t(r));
      dz += r * g.n_z[q];
      dy += r * g.n_y[q];
      l += r * g.f[q];
    }
    CHECK(s.d_z == int64_t(dz));
    CHECK(s.d_y == int64_t(dy));
    CHECK(s.l == int64_t(l >> L_SHIFT));
    CHECK(std::llabs(s.d_z) < (int64_t(1) << (D.int_bits + D.frac_bits)));
    CHECK(std::llabs(s.l) < (int64_t(1) << (D.int_bits + D.frac_bits)));
    // and the rest of the pipeline runs on them: t saturates (counted), indices stay in range
    bool sat;
    t_param(s, 0, &sat);
    CHECK(sat);
    if (s.l > 0) {
      const VertexIndex ix = ray_index(s);
      CHECK(std::abs(ix.n_z) <= INDEX_SAT);
      CHECK(std::abs(ix.n_y) <= INDEX_SAT);
    }
  }
}

// ---- Same input, same output (issue 7 item 6) --------------------------------------------------

namespace {
std::string read_all(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}
int run_cmd(const std::string& cmd) {
  const int st = std::system(cmd.c_str());
  return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}
std::string summary_value(const std::string& out, const std::string& key) {
  const std::size_t at = out.find("\n" + key + ": ");
  if (at == std::string::npos) return "";
  const std::size_t from = at + key.size() + 3;
  return out.substr(from, out.find('\n', from) - from);
}
// The VCD without its $date section (the wall clock of the run, the only field allowed to differ).
std::string vcd_without_date(const std::string& v) {
  const std::size_t a = v.find("$date");
  const std::size_t b = a == std::string::npos ? a : v.find("$end", a);
  return a == std::string::npos || b == std::string::npos ? v : v.substr(0, a) + v.substr(b + 4);
}
}  // namespace

TEST_CASE("stress: same input, same output: fb, fb_sha256, overflow counts and the VCD repeat exactly", "[stress][determinism][cli]") {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("ptp_test_determinism_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string scene = "render --width 64 --height 48 --supersample 4";
  struct Variant {
    const char* name;
    const char* args;
    bool vcd;
  };
  for (const Variant& v : {Variant{"fast", "--model fast --threads 2", false}, Variant{"tlm", "--model tlm --timing at", false},
                           Variant{"cycle", "--model cycle --units 2", true}}) {
    std::string fb[2], out[2], vcd[2];
    for (int k = 0; k < 2; ++k) {
      const std::string base = (dir / (std::string(v.name) + std::to_string(k))).string();
      // (the VCD of a window of 3000 cycles: a whole frame's is gigabytes)
      const std::string cmd = std::string(v.vcd ? "SOURCE_DATE_EPOCH=1700000000 " : "") + PTP_BIN + " " + scene + " " + v.args + " --fb " + base + ".fb" +
                              (v.vcd ? " --vcd " + base + ".vcd --vcd-to 3000" : "") + " > " + base + ".txt 2>&1";
      INFO(cmd);
      REQUIRE(run_cmd(cmd) == 0);
      fb[k] = read_all(base + ".fb");
      out[k] = "\n" + read_all(base + ".txt");
      if (v.vcd) vcd[k] = read_all(base + ".vcd");
    }
    INFO("model " << v.name);
    REQUIRE(fb[0].size() > 64);
    CHECK(fb[0] == fb[1]);  // byte for byte (a CHECK on the bool: the files are large)
    CHECK(!summary_value(out[0], "fb_sha256").empty());
    for (const char* key : {"fb_sha256", "triangles_in", "triangles_processed", "hits", "overflow_count",
                            "overflow_by_stage.t", "overflow_by_stage.index", "samples_written"})
      CHECK(summary_value(out[0], key) == summary_value(out[1], key));
    if (v.vcd) {
      REQUIRE(vcd[0].size() > 1000);
      const bool same = vcd_without_date(vcd[0]) == vcd_without_date(vcd[1]);
      CHECK(same);
      // with SOURCE_DATE_EPOCH the header's date is fixed too: the files are identical byte for byte
      const bool identical = vcd[0] == vcd[1];
      CHECK(identical);
      CHECK(vcd[0].find("$date 2023-11-14 22:13:20 $end") != std::string::npos);
    }
  }
  fs::remove_all(dir);
}

TEST_CASE("stress: index saturations are counted identically by fast, tlm and cycle", "[stress][overflow][cli]") {
  // A 2 x 2 ground square seen from 0.05 above it, looking along it, the eye 0.001 behind its near
  // edge: the near edge's vertices lie almost in h's plane far to the side (huge quotients d/l),
  // where N_z and N_y saturate, while the far part is drawn on screen.
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("ptp_test_sat_models_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string mesh = (dir / "ground.obj").string();
  std::ofstream(mesh) << "v -1 0 -1\nv 1 0 -1\nv 1 0 1\nv -1 0 1\nf 1 3 2\nf 1 4 3\n";
  const std::string common = std::string(PTP_BIN) + " render --mesh " + mesh +
                             " --width 64 --height 48 --dmin 1 --gamma 0.05 --eye 0,0.05,1.001 --look-at 0,0.05,-1 "
                             "--near 0.0001 --max-split 4 --no-cull";
  std::string out[3];
  const char* models[3] = {"fast", "tlm", "cycle"};
  for (int m = 0; m < 3; ++m) {
    const std::string txt = (dir / (std::string(models[m]) + ".txt")).string();
    const std::string cmd = common + " --model " + models[m] + " > " + txt + " 2>&1";
    INFO(cmd << "\n" << read_all(txt));
    REQUIRE(run_cmd(cmd) == 0);
    out[m] = "\n" + read_all(txt);
  }
  INFO(out[0].substr(0, 3000));
  const std::string sat = summary_value(out[0], "overflow_by_stage.index");
  REQUIRE(!sat.empty());
  CHECK(std::stoull(sat) > 100);
  CHECK(summary_value(out[0], "overflow_by_stage.t") == "0");
  CHECK(std::stoull(summary_value(out[0], "hits")) > 0);
  for (int m = 1; m < 3; ++m)
    for (const char* key : {"fb_sha256", "overflow_count", "overflow_by_stage.t", "overflow_by_stage.index", "hits",
                            "off_screen", "triangles_in", "split_limited"}) {
      INFO(models[m] << " " << key);
      CHECK(summary_value(out[0], key) == summary_value(out[m], key));
    }
  fs::remove_all(dir);
}

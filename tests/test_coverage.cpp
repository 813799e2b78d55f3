// Issue 13: no lost sample, and the exact coverage mode, against an independent point-in-triangle
// test in 128-bit arithmetic (homogeneous determinants, docs/accuracy.md "No lost sample").
//
// A ray p "passes through" a triangle T when p + ε(1, δ) lies in T for every small ε > 0, δ
// infinitesimally smaller (the tie rule of dp::covers_exact; on a closed surface every ray lies in
// exactly one triangle of each layer this way). The reference below decides it from the stage-1
// values alone: with V = (d_z, d_y, l) and P = (2 N_z - 1, 2 N_y - 1, 2) (the ray at N - 0.5),
// the sign of det[V_i, V_j, P] is the side of p against the projected edge i -> j (all w > 0).
//
// The random count per N_sub is 20000 in the suite; PTP_COVERAGE_TRIANGLES raises it
// (scripts/coverage_run.sh runs 10^7 per N_sub).
#include <catch2/catch.hpp>

#include <algorithm>
#include <cstdlib>
#include <map>
#include <random>
#include <set>
#include <string>
#include <vector>

#include "hw/datapath/processor.hpp"

using namespace ptp::dp;

namespace {
using i128 = __int128;

int sgn(i128 x) { return (x > 0) - (x < 0); }

// det[V_i, V_j, P] (rows), exact: |entries| < 2^44, products < 2^104.
i128 det3(const i128 a[3], const i128 b[3], const i128 c[3]) {
  return a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0]) + a[2] * (b[0] * c[1] - b[1] * c[0]);
}

struct RefTri {
  i128 v[3][3];  // (d_z, d_y, l) per vertex
  int orient;    // sign of the projected signed area
};

RefTri ref_tri(const VertexState* s[3]) {
  RefTri t;
  for (int q = 0; q < 3; ++q) {
    t.v[q][0] = s[q]->d_z;
    t.v[q][1] = s[q]->d_y;
    t.v[q][2] = s[q]->l;
  }
  t.orient = sgn(det3(t.v[0], t.v[1], t.v[2]));  // |.| < 2^119 for the ranges generated here
  return t;
}

// p + ε(1, δ) in T (the tie rule), decided independently of the datapath.
bool ref_inside(const RefTri& t, int32_t nz, int32_t ny) {
  if (t.orient == 0) return false;
  const i128 p[3] = {2 * i128(nz) - 1, 2 * i128(ny) - 1, 2};
  for (int q = 0; q < 3; ++q) {
    const i128* a = t.v[q];
    const i128* b = t.v[(q + 1) % 3];
    const int e = sgn(det3(a, b, p)) * t.orient;
    if (e > 0) continue;
    if (e < 0) return false;
    // p on the edge line: the derivative of the edge function along (1, δ) is
    // (x_b - x_a) δ - (y_b - y_a): the sign of y_a - y_b, else of x_b - x_a
    const int dy = sgn(a[1] * b[2] - b[1] * a[2]);  // sign(y_a - y_b)
    const int dx = sgn(b[0] * a[2] - a[0] * b[2]);  // sign(x_b - x_a)
    const int d = (dy != 0 ? dy : dx) * t.orient;
    if (d <= 0) return false;
  }
  return true;
}

struct Screen {
  int half_w, half_h;
};

FrameRegs regs_for(const Screen& sc, bool exact) {
  FrameRegs g;
  g.half_w = sc.half_w;
  g.half_h = sc.half_h;
  g.l_near = 1;
  g.k_max = 6;  // the renderer's default (--max-split)
  g.t_shift = 40;
  g.coverage_exact = exact ? 1 : 0;
  return g;
}

// A random triangle of at most one pixel (S samples) across, anywhere on the W x H screen, at a
// random depth with a random relative depth spread (up to 0.6 %); in a third of the cases the
// vertices are placed on rays or an edge is made to pass exactly through a ray.
struct Gen {
  std::mt19937_64 rng;
  int S;
  Screen sc;
  Gen(uint64_t seed, int s, Screen scr) : rng(seed), S(s), sc(scr) {}
  double uni(double a, double b) { return std::uniform_real_distribution<double>(a, b)(rng); }
  int64_t ri(int64_t a, int64_t b) { return std::uniform_int_distribution<int64_t>(a, b)(rng); }
  void make(VertexState s[3]) {
    const int64_t l0 = ri(int64_t(1) << 28, int64_t(1) << 30) & ~int64_t(1);  // even: rays at N - 0.5 exact
    // relative depth spread up to 0.6 %: a triangle of one pixel's angular diameter seen edge-on
    // (one pixel is 0.45 % of the distance at 256 pixels across a 60° field)
    const double spread = ri(0, 3) == 0 ? 0.0 : uni(0.0, 0.006);
    const double cz = uni(-sc.half_w - S, sc.half_w + S), cy = uni(-sc.half_h - S, sc.half_h + S);
    const int mode = int(ri(0, 5));
    for (int q = 0; q < 3; ++q) {
      const int64_t l = (int64_t(double(l0) * (1.0 + uni(0.0, spread)))) & ~int64_t(1);
      double x = cz + uni(-0.5, 0.5) * S, y = cy + uni(-0.5, 0.5) * S;
      if (mode == 1 && q < 2) x = std::floor(x) + 0.5;  // on a ray column
      if (mode == 2) { x = std::floor(x) + 0.5; y = std::floor(y) + 0.5; }  // on rays
      s[q].l = l;
      s[q].d_z = int64_t(x * double(l) / 2.0) * 2;
      s[q].d_y = int64_t(y * double(l) / 2.0) * 2;
      if (mode == 1 && q < 2) s[q].d_z = (2 * int64_t(std::floor(x + 0.5)) - 1) * (l / 2);
      if (mode == 2) {
        s[q].d_z = (2 * int64_t(std::floor(x + 0.5)) - 1) * (l / 2);
        s[q].d_y = (2 * int64_t(std::floor(y + 0.5)) - 1) * (l / 2);
      }
      s[q].r[0] = s[q].r[1] = 0;
      s[q].r[2] = l >> 10;
    }
    if (mode == 3) {  // edge 0-1 through a ray: equal l, symmetric about the ray
      const int64_t nz = int64_t(std::floor(cz + 0.5)), ny = int64_t(std::floor(cy + 0.5));
      const int64_t l = s[0].l;
      const int64_t wz = ri(-int64_t(S) * l / 2, int64_t(S) * l / 2), wy = ri(-int64_t(S) * l / 2, int64_t(S) * l / 2);
      s[1].l = l;
      s[0].d_z = (2 * nz - 1) * (l / 2) + wz;
      s[1].d_z = (2 * nz - 1) * (l / 2) - wz;
      s[0].d_y = (2 * ny - 1) * (l / 2) + wy;
      s[1].d_y = (2 * ny - 1) * (l / 2) - wy;
    }
  }
};

struct Tally {
  uint64_t triangles = 0, rays_inside = 0, lost = 0, extra = 0, wrong_exact = 0, double_claims = 0, limited = 0;
  uint64_t children = 0, split = 0;
};

// Runs T through the datapath in the given mode and compares its claims with the reference.
void check_triangle(const FrameRegs& g, const VertexState s[3], SplitScratch& scr, Tally& t, bool exact) {
  static const int32_t va[3] = {0, 0, 0}, vb[3] = {7, 0, 0}, vc[3] = {0, 5, 1};  // non-degenerate: a normal
  VertexIndex ix[3];
  for (int q = 0; q < 3; ++q) ix[q] = ray_index(s[q]);
  Counters n;
  std::vector<uint32_t> got;
  auto sink = [&](uint32_t addr, uint64_t) { got.push_back(addr); };
  process_triangle(g, va, vb, vc, s[0], s[1], s[2], ix[0], ix[1], ix[2], scr, n, sink);
  t.limited += n.split_limited;
  t.children += n.split_children;
  t.split += n.triangles_split;
  ++t.triangles;
  const VertexState* sp[3] = {&s[0], &s[1], &s[2]};
  const RefTri rt = ref_tri(sp);
  std::sort(got.begin(), got.end());
  const auto dup = std::adjacent_find(got.begin(), got.end());
  t.double_claims += dup != got.end();
  std::set<uint32_t> want;
  const int32_t z0 = std::min({ix[0].n_z, ix[1].n_z, ix[2].n_z}) - 1, z1 = std::max({ix[0].n_z, ix[1].n_z, ix[2].n_z}) + 1;
  const int32_t y0 = std::min({ix[0].n_y, ix[1].n_y, ix[2].n_y}) - 1, y1 = std::max({ix[0].n_y, ix[1].n_y, ix[2].n_y}) + 1;
  for (int32_t nz = z0; nz <= z1; ++nz)
    for (int32_t ny = y0; ny <= y1; ++ny) {
      uint32_t addr;
      if (!ref_inside(rt, nz, ny) || !fb_address(g, {nz, ny}, &addr)) continue;
      want.insert(addr);
    }
  t.rays_inside += want.size();
  const std::set<uint32_t> claimed(got.begin(), got.end());
  for (uint32_t a : want) t.lost += !claimed.count(a);
  for (uint32_t a : claimed) t.extra += !want.count(a);
  if (exact) t.wrong_exact += claimed != want;
}

uint64_t count_from_env(uint64_t dflt) {
  const char* e = std::getenv("PTP_COVERAGE_TRIANGLES");
  return e ? std::strtoull(e, nullptr, 10) : dflt;
}
// PTP_COVERAGE_NSUB (a comma list of N_sub, e.g. "256") restricts the long runs to some N_sub;
// unset (the suite): every N_sub.
bool nsub_selected(int n_sub) {
  const char* e = std::getenv("PTP_COVERAGE_NSUB");
  if (!e || !*e) return true;
  const std::string s = "," + std::string(e) + ",";
  return s.find("," + std::to_string(n_sub) + ",") != std::string::npos;
}
}  // namespace

TEST_CASE("coverage: no ray through a sub-pixel triangle is lost, at every N_sub (128-bit reference)",
          "[coverage][eq13][issue13]") {
  const uint64_t count = count_from_env(20000);
  for (int S : {1, 2, 4, 8, 16}) {
    if (!nsub_selected(S * S)) continue;
    const Screen sc{128 * S, 96 * S};  // 256 x 192 pixels
    for (bool exact : {false, true}) {
      const FrameRegs g = regs_for(sc, exact);
      Gen gen(1000 + uint64_t(S), S, sc);
      SplitScratch scr;
      Tally t;
      for (uint64_t i = 0; i < count; ++i) {
        VertexState s[3];
        gen.make(s);
        check_triangle(g, s, scr, t, exact);
      }
      INFO("N_sub " << S * S << (exact ? " exact" : " bbox") << ": " << t.triangles << " triangles, " << t.rays_inside
                    << " rays inside, " << t.lost << " lost, " << t.extra << " extra, " << t.split << " split into "
                    << t.children << " children, " << t.limited << " limited");
      WARN("N_sub " << S * S << (exact ? " exact" : " bbox") << ": " << t.rays_inside << " rays inside, lost "
                    << t.lost << ", extra " << t.extra << ", split " << t.split << " -> " << t.children
                    << " children, limited " << t.limited);
      CHECK(t.rays_inside > count / 10);  // the generator does put rays inside
      CHECK(t.limited == 0);
      CHECK(t.lost == 0);
      if (exact) {
        CHECK(t.double_claims == 0);  // (bbox: overlapping children's boxes may claim a ray twice)
        CHECK(t.extra == 0);
        CHECK(t.wrong_exact == 0);
      } else {
        CHECK(t.extra > 0);  // the bounding-box test's rim
      }
    }
  }
}

TEST_CASE("coverage: exact mode claims a ray on an edge or vertex shared by two triangles exactly once",
          "[coverage][issue13]") {
  // Quads (a, b, c, d) whose diagonal b-c passes through a ray, cut into (a, b, c) and (c, b, d):
  // one split, the other not (different depth spreads), every ray of the quad claimed once.
  const int S = 4;
  const Screen sc{128 * S, 96 * S};
  const FrameRegs g = regs_for(sc, true);
  Gen gen(77, S, sc);
  SplitScratch scr;
  uint64_t rays = 0, on_edge = 0, bad = 0;
  for (int it = 0; it < 20000; ++it) {
    VertexState s[4];
    const int64_t l = (gen.ri(int64_t(1) << 28, int64_t(1) << 30)) & ~int64_t(1);
    const int64_t nz = gen.ri(-sc.half_w + 4, sc.half_w - 4), ny = gen.ri(-sc.half_h + 4, sc.half_h - 4);
    const int64_t pz = (2 * nz - 1) * (l / 2), py = (2 * ny - 1) * (l / 2);
    const int64_t span = int64_t(S) * l / 2;
    const int64_t wz = gen.ri(-span, span), wy = gen.ri(-span, span);
    // b, c symmetric about the ray (equal l); a, d on either side of the line b-c
    s[1] = {{0, 0, l >> 10}, l, pz + wz, py + wy};
    s[2] = {{0, 0, l >> 10}, l, pz - wz, py - wy};
    for (int q : {0, 3}) {
      const int64_t lq = (int64_t(double(l) * (1.0 + gen.uni(0.0, it % 2 ? 0.03 : 0.0)))) & ~int64_t(1);
      const double side = q == 0 ? 1.0 : -1.0;
      const double t = gen.uni(0.2, 1.0) * side;
      // perpendicular to (wz, wy) in projected units, scaled by lq / l
      const double xz = double(pz) / l + t * double(-wy) / l, xy = double(py) / l + t * double(wz) / l;
      s[q] = {{0, 0, lq >> 10}, lq, int64_t(xz * double(lq)), int64_t(xy * double(lq))};
    }
    if (wz == 0 && wy == 0) continue;
    std::map<uint32_t, int> claims;
    auto run = [&](const VertexState& a, const VertexState& b, const VertexState& c) {
      static const int32_t va[3] = {0, 0, 0}, vb[3] = {7, 0, 0}, vc[3] = {0, 5, 1};
      Counters n;
      auto sink = [&](uint32_t addr, uint64_t) { ++claims[addr]; };
      process_triangle(g, va, vb, vc, a, b, c, ray_index(a), ray_index(b), ray_index(c), scr, n, sink);
    };
    run(s[0], s[1], s[2]);
    run(s[2], s[1], s[3]);
    const VertexState* t1[3] = {&s[0], &s[1], &s[2]};
    const VertexState* t2[3] = {&s[2], &s[1], &s[3]};
    const RefTri r1 = ref_tri(t1), r2 = ref_tri(t2);
    if (r1.orient == 0 || r1.orient != r2.orient) continue;  // not a convex quad seen from one side
    for (int32_t z = int32_t(nz) - S - 2; z <= nz + S + 2; ++z)
      for (int32_t y = int32_t(ny) - S - 2; y <= ny + S + 2; ++y) {
        const bool i1 = ref_inside(r1, z, y), i2 = ref_inside(r2, z, y);
        bad += i1 && i2;  // the reference's tie rule partitions the quad
        uint32_t addr;
        if (!fb_address(g, {z, y}, &addr)) continue;
        const int c = claims.count(addr) ? claims[addr] : 0;
        rays += i1 || i2;
        on_edge += (z == nz && y == ny);
        bad += (i1 || i2) ? c != 1 : c != 0;
      }
  }
  INFO(rays << " rays in the quads, " << on_edge << " on the shared diagonal's midpoint");
  CHECK(rays > 10000);
  CHECK(on_edge > 1000);
  CHECK(bad == 0);
}

TEST_CASE("coverage: the exact test on hand-made cases (tie rule, winding, degenerate)", "[coverage][issue13]") {
  const Screen sc{64, 48};
  FrameRegs g = regs_for(sc, true);
  SplitScratch scr;
  const int64_t l = int64_t(1) << 20;
  auto at = [&](double x, double y) { return VertexState{{0, 0, l >> 10}, l, int64_t(x * l), int64_t(y * l)}; };
  auto claimed = [&](VertexState a, VertexState b, VertexState c) {
    static const int32_t va[3] = {0, 0, 0}, vb[3] = {7, 0, 0}, vc[3] = {0, 5, 1};
    Counters n;
    std::vector<uint32_t> got;
    auto sink = [&](uint32_t addr, uint64_t) { got.push_back(addr); };
    process_triangle(g, va, vb, vc, a, b, c, ray_index(a), ray_index(b), ray_index(c), scr, n, sink);
    return got;
  };
  // ray (1, 1) sits at (0.5, 0.5)
  uint32_t r11;
  REQUIRE(fb_address(g, {1, 1}, &r11));
  // strictly inside, both windings
  CHECK(claimed(at(0.2, 0.2), at(0.9, 0.3), at(0.4, 0.9)) == std::vector<uint32_t>{r11});
  CHECK(claimed(at(0.2, 0.2), at(0.4, 0.9), at(0.9, 0.3)) == std::vector<uint32_t>{r11});
  // in the box, outside the triangle: bbox claims, exact does not
  CHECK(claimed(at(0.1, 0.1), at(0.8, 0.1), at(0.1, 0.8)).empty());
  g.coverage_exact = 0;
  CHECK(claimed(at(0.1, 0.1), at(0.8, 0.1), at(0.1, 0.8)) == std::vector<uint32_t>{r11});
  g.coverage_exact = 1;
  // the ray on a vertical edge: claimed by the triangle to its right only
  CHECK(claimed(at(0.5, 0.1), at(0.9, 0.5), at(0.5, 0.9)) == std::vector<uint32_t>{r11});  // right of x = 0.5
  CHECK(claimed(at(0.5, 0.1), at(0.5, 0.9), at(0.1, 0.5)).empty());                         // left of it
  // on a horizontal edge: the triangle above
  CHECK(claimed(at(0.1, 0.5), at(0.9, 0.5), at(0.5, 0.9)) == std::vector<uint32_t>{r11});
  CHECK(claimed(at(0.1, 0.5), at(0.5, 0.1), at(0.9, 0.5)).empty());
  // on a vertex: the triangle that holds (0.5 + ε, 0.5 + εδ)
  CHECK(claimed(at(0.5, 0.5), at(0.9, 0.5), at(0.9, 0.9)) == std::vector<uint32_t>{r11});
  CHECK(claimed(at(0.5, 0.5), at(0.9, 0.9), at(0.5, 0.9)).empty());
  // zero projected area (edge-on) through the ray: nothing
  CHECK(claimed(at(0.1, 0.1), at(0.5, 0.5), at(0.9, 0.9)).empty());
}

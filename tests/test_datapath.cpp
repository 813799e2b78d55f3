// Hand-computed cases of the datapath: eqs. (4), (6), (7), (8), (10), (13), (14), addressing,
// the normal code, and the exact ceiling division against plain integer arithmetic.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <functional>
#include <random>
#include <set>
#include <tuple>
#include <vector>

#include "hw/datapath/processor.hpp"

using namespace ptp::dp;

namespace {
// A frame by hand: h at the origin, view along +z, Z axis (right) = +x, Y axis (up) = +y,
// p_sub = 1/64 (so n_z = 64 x, n_y = 64 y), 32 x 16 sub-samples.
FrameRegs hand_regs() {
  FrameRegs g;
  g.n_z[0] = 64LL << PLANE.frac_bits;
  g.n_y[1] = 64LL << PLANE.frac_bits;
  g.f[2] = 1LL << SCREEN.frac_bits;
  g.half_w = 16;
  g.half_h = 8;
  g.l_near = 1;
  g.k_max = 6;
  return g;
}
VertexState st(const FrameRegs& g, int x, int y, int z) {
  const int32_t v[3] = {x, y, z};
  return stage1(g, v);
}
int64_t plain_ceil_div(int64_t a, int64_t b) {  // b > 0
  int64_t q = a / b;
  if (a % b != 0 && a > 0) ++q;
  return q;
}
}  // namespace

TEST_CASE("stage 1: l, d_z, d_y of a hand-placed vertex", "[datapath][eq4]") {
  const FrameRegs g = hand_regs();
  const VertexState s = st(g, 10, 5, 640);
  // r = (10, 5, 640) grid; d_z = 10 / p_sub = 640, d_y = 320, l = e = 640 (scaled by 1/p_sub)
  CHECK(s.r[0] == 10 * 16);
  CHECK(s.d_z == 640LL << D_FRAC);
  CHECK(s.d_y == 320LL << D_FRAC);
  CHECK(s.l == 640LL << D_FRAC);
}

TEST_CASE("eqs. (4), (6): ray indices, including vertices exactly on a ray", "[datapath][eq4][eq6]") {
  const FrameRegs g = hand_regs();
  // projection x = d_z / l = 10/640 * 64 = 1.0 sub-pixels: between ray 1 (0.5) and ray 2 (1.5)
  VertexIndex i = ray_index(st(g, 10, 5, 640));
  CHECK(i.n_z == 2);  // ceil(1.0 + 0.5)
  // y = 5/640 * 64 = 0.5: exactly on ray 1, which the paper's (ray N-1, ray N] gives to N = 1
  CHECK(i.n_y == 1);
  // just off the ray on either side
  CHECK(ray_index(st(g, 10, 6, 640)).n_y == 2);   // y = 0.6
  CHECK(ray_index(st(g, 10, 4, 640)).n_y == 1);   // y = 0.4
  // negative side: x = -1.0 -> ceil(-0.5) = 0 (ray 0 sits at -0.5: exactly on it)
  CHECK(ray_index(st(g, -10, 0, 640)).n_z == 0);
}

TEST_CASE("eqs. (4), (6): negative projections round up", "[datapath][eq4]") {
  const FrameRegs g = hand_regs();
  // x = -11/640*64 = -1.1 -> ceil(-1.1 + 0.5) = ceil(-0.6) = 0
  CHECK(ray_index(st(g, -11, 0, 640)).n_z == 0);
  // x = -16/640*64 = -1.6 -> ceil(-1.1) = -1
  CHECK(ray_index(st(g, -16, 0, 640)).n_z == -1);
  // x = -15/640*64 = -1.5 exactly on ray -1 (at -1.5) -> ceil(-1.0) = -1
  CHECK(ray_index(st(g, -15, 0, 640)).n_z == -1);
}

TEST_CASE("eqs. (4), (6): saturation far off screen", "[datapath][eq4]") {
  const FrameRegs g = hand_regs();
  // x = 1e6/640*64 = 1e5 sub-pixels: beyond the index format, saturates
  CHECK(ray_index(st(g, 1000000, 0, 640)).n_z == INDEX_SAT);
  CHECK(ray_index(st(g, -1000000, 0, 640)).n_z == -INDEX_SAT);
}

TEST_CASE("exact ceiling division agrees with plain integer division", "[datapath][eq4]") {
  std::mt19937_64 rng(1234);
  std::uniform_int_distribution<int64_t> bd(1, (int64_t(1) << 46));
  for (int n = 0; n < 1000000; ++n) {
    const int64_t b = bd(rng) >> (rng() % 46);
    const int64_t b1 = b < 1 ? 1 : b;
    // a near multiples of b (the hard cases) and anywhere
    const int64_t q = int64_t(rng() % 70000) - 35000;
    const int64_t a = (n & 1) ? q * b1 + int64_t(rng() % 5) - 2 : int64_t(rng() % (uint64_t(1) << 60)) - (int64_t(1) << 59);
    int64_t want = plain_ceil_div(a, b1);
    if (want > INDEX_SAT) want = INDEX_SAT;
    if (want < -INDEX_SAT) want = -INDEX_SAT;
    const int32_t got = ceil_div_sat(a, b1);
    if (got != want) {
      INFO("a=" << a << " b=" << b1);
      REQUIRE(got == want);
    }
  }
}

TEST_CASE("eq. (7): intersection fact", "[datapath][eq7]") {
  // a ray column and a ray row must both pass between the vertices
  CHECK(intersects({1, 1}, {2, 1}, {1, 2}));
  CHECK_FALSE(intersects({1, 1}, {1, 1}, {1, 2}));  // all N_z equal
  CHECK_FALSE(intersects({1, 1}, {2, 1}, {3, 1}));  // all N_y equal
  CHECK(intersects({1, 5}, {1, 5}, {2, 6}));        // two equal, third differs in both
  CHECK_FALSE(intersects({4, 4}, {4, 4}, {4, 4}));
}

TEST_CASE("eq. (8): the ray is the minimum of the indices", "[datapath][eq8]") {
  const VertexIndex r = ray_of({3, 7}, {2, 8}, {3, 6});
  CHECK(r.n_z == 2);
  CHECK(r.n_y == 6);
}

TEST_CASE("frame-buffer addressing and the screen edge", "[datapath][fb]") {
  const FrameRegs g = hand_regs();  // 32 x 16 sub-samples
  uint32_t a;
  REQUIRE(fb_address(g, {-15, 8}, &a));  // leftmost column, top row
  CHECK(a == 0);
  REQUIRE(fb_address(g, {16, -7}, &a));  // rightmost column, bottom row
  CHECK(a == 15 * 32 + 31);
  CHECK_FALSE(fb_address(g, {17, 0}, &a));   // one beyond the right edge
  CHECK_FALSE(fb_address(g, {-16, 0}, &a));  // one beyond the left edge
  CHECK_FALSE(fb_address(g, {0, 9}, &a));    // above the top
  CHECK_FALSE(fb_address(g, {0, -8}, &a));   // below the bottom
  // A vertex exactly on the right screen edge (x = 16 sub-pixels) has index 17 (off screen);
  // a triangle from index 16 to 17 still writes the last column, one from 17 to 18 does not.
  CHECK(ray_index(st(g, 160, 0, 640)).n_z == 17);
  REQUIRE(fb_address(g, ray_of({16, 0}, {17, 0}, {16, 1}), &a));
  CHECK(a % 32 == 31);
  CHECK_FALSE(fb_address(g, ray_of({17, 0}, {18, 0}, {17, 1}), &a));
}

TEST_CASE("eq. (10): t is the squared distance to the nearest vertex", "[datapath][eq10]") {
  FrameRegs g = hand_regs();
  const VertexState a = st(g, 3, 4, 12), b = st(g, 0, 0, 20), c = st(g, 1, 1, 13);
  CHECK(nearest_vertex(a, b, c) == 0);  // e = 12 is the smallest
  bool sat;
  CHECK(t_param(a, 0, &sat) == 169u);   // 9 + 16 + 144
  CHECK_FALSE(sat);
  CHECK(t_param(a, 2, &sat) == 42u);    // 169 >> 2
  // ties in e go to the earlier vertex
  CHECK(nearest_vertex(st(g, 1, 0, 12), st(g, 0, 1, 12), st(g, 0, 0, 30)) == 0);
  // saturation: a vertex 2^20 grid units away gives t = 3 * 2^40, beyond 32 bits
  const VertexState far = st(g, 1 << 20, 1 << 20, 1 << 20);
  CHECK(t_param(far, 0, &sat) == T_MAX);
  CHECK(sat);
}

TEST_CASE("eq. (13): split depth halves delta-d until it is below l_vm", "[datapath][eq13]") {
  bool lim;
  CHECK(split_depth(0, 1, 6, &lim) == 0);
  CHECK(split_depth(4, 5, 6, &lim) == 0);   // Δd < l: no split
  CHECK(split_depth(5, 5, 6, &lim) == 1);   // Δd = l: split once (eq. 13 splits while Δd >= l)
  CHECK(split_depth(5, 1, 6, &lim) == 3);   // 5 -> 2 -> 1 -> 0
  CHECK_FALSE(lim);
  CHECK(split_depth(1000, 1, 4, &lim) == 4);  // capped by k_max
  CHECK(lim);
  // Δd_max takes the largest of the six differences
  FrameRegs g = hand_regs();
  const VertexState a = st(g, 0, 0, 640), b = st(g, 3, 1, 640), c = st(g, 1, 7, 640);
  CHECK(delta_d_max(a, b, c) == (7LL * 64) << D_FRAC);
}

TEST_CASE("eq. (14): child vertices are means (floor)", "[datapath][eq14]") {
  CHECK(bary(3, 6, 100, 1, 0, 1) == 4);      // (3 + 6) / 2 = 4.5 -> 4
  CHECK(bary(-3, -6, 100, 1, 0, 1) == -5);   // -4.5 -> -5
  CHECK(bary(10, 20, 30, 0, 1, 1) == 20);    // midpoint of a and c
  CHECK(bary(10, 20, 30, 1, 1, 1) == 25);    // midpoint of b and c
  CHECK(bary(0, 8, 16, 1, 2, 2) == 10);      // (0*1 + 8*1 + 16*2) / 4
  // huge values do not overflow the weighted sum
  const int64_t big = int64_t(1) << 60;
  CHECK(bary(big, big, big, 3, 4, 8) == big);
}

TEST_CASE("splitter: K = 4^k children on V = (2+2^k)(1+2^k)/2 vertices", "[datapath][split]") {
  for (int k = 0; k <= 6; ++k) {
    // independent count: distinct points of a recursive 1->4 midpoint subdivision, in
    // barycentric units of 2^-k
    std::set<std::pair<int, int>> pts;
    std::function<void(int, int, int, int, int, int, int)> rec = [&](int ai, int aj, int bi, int bj, int ci,
                                                                     int cj, int lvl) {
      if (lvl == 0) {
        pts.insert({ai, aj});
        pts.insert({bi, bj});
        pts.insert({ci, cj});
        return;
      }
      const int abi = (ai + bi) / 2, abj = (aj + bj) / 2, bci = (bi + ci) / 2, bcj = (bj + cj) / 2,
                aci = (ai + ci) / 2, acj = (aj + cj) / 2;
      rec(ai, aj, abi, abj, aci, acj, lvl - 1);
      rec(abi, abj, bi, bj, bci, bcj, lvl - 1);
      rec(aci, acj, bci, bcj, ci, cj, lvl - 1);
      rec(abi, abj, bci, bcj, aci, acj, lvl - 1);
    };
    const int n = 1 << k;
    rec(0, 0, n, 0, 0, n, k);
    CHECK(int(pts.size()) == grid_vertex_count(k));
    CHECK(grid_vertex_count(k) * 2 == (2 + n) * (1 + n));
    CHECK(child_count(k) == int64_t(1) << (2 * k));
  }
}

TEST_CASE("splitter: a large triangle is split, its children cover it once", "[datapath][split]") {
  FrameRegs g = hand_regs();
  g.half_w = 512;
  g.half_h = 512;
  // A triangle 6 sub-pixels wide at e = 640 (x from 0 to 6): depth 3 (6 -> 3 -> 1 -> 0)
  const int32_t va[3] = {0, 0, 640}, vb[3] = {60, 0, 640}, vc[3] = {0, 60, 640};
  const VertexState sa = stage1(g, va), sb = stage1(g, vb), sc = stage1(g, vc);
  SplitScratch scr;
  Counters n;
  std::vector<uint32_t> writes;
  auto sink = [&](uint32_t addr, uint64_t) { writes.push_back(addr); };
  process_triangle(g, va, vb, vc, sa, sb, sc, ray_index(sa), ray_index(sb), ray_index(sc), scr, n, sink);
  CHECK(n.triangles_split == 1);
  CHECK(n.max_depth == 3);
  CHECK(n.triangles_processed() == 64);
  CHECK(n.split_children == 64);
  CHECK(n.vertices_stage1 == uint64_t(grid_vertex_count(3)));
  // The rays strictly inside the triangle x + y < 6, x,y > 0 at centres (k - 0.5):
  // (0.5,0.5) ... : each claimed once (nearest-wins keeps one value per sample anyway)
  std::set<uint32_t> uniq(writes.begin(), writes.end());
  std::set<uint32_t> inside;
  for (int zi = 1; zi <= 6; ++zi)
    for (int yi = 1; yi <= 6; ++yi) {
      const double x = zi - 0.5, y = yi - 0.5;
      if (x + y < 6.0) {
        uint32_t a;
        REQUIRE(fb_address(g, {zi, yi}, &a));
        inside.insert(a);
      }
    }
  // every ray inside the parent is hit by some child
  for (uint32_t a : inside) CHECK(uniq.count(a) == 1);
}

TEST_CASE("near and degenerate triangles are culled and counted", "[datapath][cull]") {
  FrameRegs g = hand_regs();
  g.l_near = 100LL << D_FRAC;
  SplitScratch scr;
  Counters n;
  auto sink = [&](uint32_t, uint64_t) { FAIL("no write expected"); };
  const int32_t a[3] = {0, 0, 50}, b[3] = {1, 0, 50}, c[3] = {0, 1, 50};  // e = 50 < near
  const VertexState sa = stage1(g, a), sb = stage1(g, b), sc = stage1(g, c);
  process_triangle(g, a, b, c, sa, sb, sc, {0, 0}, {0, 0}, {0, 0}, scr, n, sink);
  CHECK(n.culled_near == 1);
  const int32_t d[3] = {0, 0, -500}, e[3] = {5, 0, 600}, f[3] = {0, 5, 600};  // one behind h
  process_triangle(g, d, e, f, stage1(g, d), stage1(g, e), stage1(g, f), {0, 0}, {0, 0}, {0, 0}, scr, n, sink);
  CHECK(n.culled_near == 2);
  const int32_t p[3] = {0, 0, 700}, q[3] = {5, 5, 700}, r[3] = {10, 10, 700};  // collinear
  const VertexState sp = stage1(g, p), sq = stage1(g, q), sr = stage1(g, r);
  process_triangle(g, p, q, r, sp, sq, sr, ray_index(sp), ray_index(sq), ray_index(sr), scr, n, sink);
  CHECK(n.culled_degenerate == 1);
  CHECK(n.triangles_in == 3);
  CHECK(n.triangles_processed() == 0);
}

TEST_CASE("face normal code: block-normalised direction", "[datapath][normal]") {
  const int32_t a[3] = {0, 0, 0}, b[3] = {3, 0, 0}, c[3] = {0, 3, 0};
  int32_t n[3];
  unpack_normal(face_normal_code(a, b, c), n);
  CHECK(n[0] == 0);
  CHECK(n[1] == 0);
  CHECK(n[2] == 256 + 32 + 0);  // cross = (0,0,9): bit length 4 -> shifted left by 5: 288
  // reversed winding flips the sign
  unpack_normal(face_normal_code(a, c, b), n);
  CHECK(n[2] == -288);
  // a general direction keeps its ratios to within the 10-bit resolution
  const int32_t d[3] = {0, 0, 0}, e[3] = {40, 10, -7}, f[3] = {-5, 30, 22};
  unpack_normal(face_normal_code(d, e, f), n);
  const double cx = 10.0 * 22 - (-7) * 30, cy = (-7) * (-5) - 40 * 22, cz = 40 * 30 - 10 * (-5);
  const double m = std::max({std::fabs(cx), std::fabs(cy), std::fabs(cz)});
  CHECK(std::abs(n[0] / double(std::max({std::abs(n[0]), std::abs(n[1]), std::abs(n[2])})) - cx / m) < 0.01);
  CHECK(std::abs(n[1] / double(std::max({std::abs(n[0]), std::abs(n[1]), std::abs(n[2])})) - cy / m) < 0.01);
  CHECK(std::max({std::abs(n[0]), std::abs(n[1]), std::abs(n[2])}) >= 256);
  CHECK(std::max({std::abs(n[0]), std::abs(n[1]), std::abs(n[2])}) < 512);
  // degenerate: zero
  CHECK(face_normal_code(a, a, b) == 0u);
}

TEST_CASE("the frame-buffer rule is a minimum: nearest t wins, ties by normal code", "[datapath][fb]") {
  CHECK(fb_key(10, 500) < fb_key(11, 1));
  CHECK(fb_key(10, 5) < fb_key(10, 6));
  CHECK(fb_key(T_MAX, 0x3FFFFFFF) < FB_EMPTY);
  CHECK(fb_key_t(fb_key(77, 99)) == 77u);
  CHECK(fb_key_normal(fb_key(77, 99)) == 99u);
}

TEST_CASE("bit_length: the six-step priority encoder (ICSC's form) and the count of leading zeros (the C++ build's) agree",
          "[datapath][normal]") {
  // an independent count: the bits of x one at a time
  auto naive = [](uint64_t x) {
    int n = 0;
    while (x != 0) {
      x >>= 1;
      ++n;
    }
    return n;
  };
  CHECK(bit_length(0) == 0);
  CHECK(bit_length_steps(0) == 0);
  std::mt19937_64 rng(17);
  for (int b = 0; b < 64; ++b) {
    const uint64_t top = uint64_t(1) << b;
    CHECK(bit_length(top) == b + 1);
    CHECK(bit_length_steps(top) == b + 1);
    CHECK(bit_length(top | (top - 1)) == b + 1);  // all ones below
    CHECK(bit_length_steps(top | (top - 1)) == b + 1);
    for (int i = 0; i < 200; ++i) {
      const uint64_t x = top | (rng() & (top - 1));
      REQUIRE(bit_length_steps(x) == naive(x));
      REQUIRE(bit_length(x) == bit_length_steps(x));
    }
  }
}

TEST_CASE("normal_code: the code of every crafted and random cross product against a bit-by-bit reference",
          "[datapath][normal]") {
  // crafted cross products: every magnitude 2^b - 1, 2^b, 2^b + 1 (b = 0..50: the shift on both
  // sides of NORMAL_BITS - 1) in every component and sign, with small and equal neighbours
  std::vector<Cross> crosses;
  for (int b = 0; b <= 50; ++b)
    for (const int64_t d : {-1, 0, 1}) {
      const int64_t m = (int64_t(1) << b) + d;
      for (int q = 0; q < 3; ++q)
        for (const int64_t other : {int64_t(0), int64_t(1), m / 3, m})
          for (const int64_t sgn : {1, -1}) {
            Cross c{{other, -other, other}};
            c.n[q] = sgn * m;
            crosses.push_back(c);
          }
    }
  // and the cross products of random triangles of grid vertices at every scale (24-bit coordinates)
  std::mt19937_64 rng(29);
  for (int scale = 1; scale <= 23; ++scale)
    for (int i = 0; i < 400; ++i) {
      int32_t v[3][3];
      for (auto& p : v)
        for (int32_t& x : p) x = int32_t(int64_t(rng() % (uint64_t(2) << scale)) - (int64_t(1) << scale));
      crosses.push_back(face_cross(v[0], v[1], v[2]));
    }
  // the reference: the largest magnitude shifted into [2^(B-2), 2^(B-1)) by a shift found one bit at a
  // time, each component shifted alike, sign kept, packed in B-bit two's complement (x, y, z)
  auto reference = [](const Cross& c) {
    int64_t m = 0;
    for (const int64_t v : c.n) m = std::max(m, v < 0 ? -v : v);
    if (m == 0) return uint32_t(0);
    int bits = 0;
    for (uint64_t x = uint64_t(m); x != 0; x >>= 1) ++bits;
    const int shift = bits - (NORMAL_BITS - 1);
    uint32_t code = 0;
    for (const int64_t v : c.n) {
      const int64_t a = v < 0 ? -v : v;
      const int64_t mag = shift >= 0 ? (a >> shift) : (a << -shift);
      code = (code << NORMAL_BITS) | (uint32_t(v < 0 ? -mag : mag) & ((1u << NORMAL_BITS) - 1));
    }
    return code;
  };
  int nonzero = 0;
  for (const Cross& c : crosses) {
    INFO(c.n[0] << " " << c.n[1] << " " << c.n[2]);
    REQUIRE(normal_code(c) == reference(c));
    nonzero += normal_code(c) != 0;
  }
  CHECK(nonzero > int(crosses.size()) * 9 / 10);
  LazyNormal lazy{crosses[7]};
  CHECK(lazy.get() == normal_code(crosses[7]));
}

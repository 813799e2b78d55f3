// Operation counts (models/cost, docs/opcount.md): hand-counted frames of one triangle, the
// paper's own eq. (21) numbers, the counting run against the fast model, and the classic BVH
// caster against brute force.
#include <catch2/catch.hpp>

#include <random>
#include <vector>

#include "host/camera.hpp"
#include "host/default_scene.hpp"
#include "host/scene.hpp"
#include "models/cost/classic.hpp"
#include "models/cost/measure.hpp"
#include "models/cost/opcost.hpp"
#include "models/fast/fast_model.hpp"
#include "test_util.hpp"

using namespace ptp;
using cost::Ops;

namespace {
// h at the origin, view +z, Z axis +x, Y axis +y, 1/p_sub = 1 (a sub-pixel at distance e is e
// grid units wide), 8 x 8 sub-samples.
dp::FrameRegs unit_regs() {
  dp::FrameRegs g;
  g.n_z[0] = 1LL << dp::PLANE.frac_bits;
  g.n_y[1] = 1LL << dp::PLANE.frac_bits;
  g.f[2] = 1LL << dp::SCREEN.frac_bits;
  g.half_w = 4;
  g.half_h = 4;
  g.l_near = 1;
  g.k_max = 6;
  return g;
}
struct Rec {
  std::vector<uint32_t> addr;
  void operator()(uint32_t a, uint64_t) { addr.push_back(a); }
};
dp::Counters one_strip(const std::vector<int32_t>& xyz, Rec& rec, bool exact = false) {
  dp::FrameRegs g = unit_regs();
  g.coverage_exact = exact;
  dp::SplitScratch scratch;
  dp::Counters n;
  dp::process_strip(g, xyz.data(), uint32_t(xyz.size() / 3), scratch, n, rec);
  return n;
}
// Per-call costs counted by hand from hw/datapath (add, mul, div, cmp, shift), written out here
// rather than taken from models/cost:
//  a strip vertex: stage1 (r: 3 sub + 3 shifts; three dot products 9 mul 6 add; l >> 13) and
//  ray_index_hw (2l, 2d_z + l, 2d_y + l: 3 shifts 2 adds; two quotients of 4 add, 1 mul, 1 div, 2 cmp)
const Ops VERTEX{9 + 10, 9 + 2, 2, 4, 4 + 3};
const Ops ENTRY{0, 0, 0, 3, 0};                 // min, min, < l_near
// split_measure, both arms: span_one (per axis 3 cmp for min and max of N, the spread, <= 1),
// delta_d_max, Δl (4 cmp, 1 add), two axis_measure (Δd: 4 cmp 1 add; N max, min: 4 cmp;
// 2 - N_min, max, X·Δl, + : 2 add 1 cmp 1 mul), the larger axis; then split_depth_hw at k_max = 6
const Ops DECIDE{2 + 2 + 1 + 2 * 3 + 6, 2, 0, 8 + 9 + 4 + 2 * 9 + 1 + 6 + 3, 6 + 1};
const Ops FACT{0, 0, 0, 4, 0};
const Ops CROSS{9, 6, 0, 1, 0};
const Ops RAY_AND_ADDRESS{4, 1, 0, 4 + 4, 0};    // ray_of, fb_address
const Ops HIT{2, 3, 0, 2 + 1 + 1, 1};            // nearest vertex, t, the depth compare
const Ops NORMAL{14, 0, 0, 17, 9};
// four bary (r, l: 4 add, 2 mul, 1 shift each), the unrounded grid point (three a << k, 2
// differences, ·i, ·j, 2 sums) + ray_index_hw
const Ops CHILD_VERTEX{16 + 12 + 10, 8 + 6 + 2, 2, 4, 4 + 3 + 3};
const Ops FITS64{6, 0, 0, 6 + 7 + 2, 2};  // cover_fits64: six |d|, max of 6 and of 3, two >>, two == 0
// exact mode: vertex_frac (2l; per axis N·b, 2d, + l, -) and the claim: span_one (2 add 8 cmp)
// and covers_exact (A, B of three vertices: 12 add 6 mul; three edge signs with their logic:
// 6 add 6 mul 18 cmp; outside || s == 0: 1 cmp; the tie rule of three edges: 15 add 18 mul 24 cmp)
const Ops FRAC{4, 2, 0, 0, 3};
const Ops CLAIM{2 + 12 + 6 + 15, 6 + 6 + 18, 0, 8 + 18 + 1 + 24, 0};
}  // namespace

TEST_CASE("opcount: one triangle that does not split, counted by hand", "[opcount]") {
  // l = 1000 at z = 1000; x, y in {400, 700}: indices 1 and 2 on both axes, Δd = 300 < l
  Rec rec;
  const dp::Counters c = one_strip({400, 400, 1000, 700, 400, 1000, 400, 700, 1000}, rec);
  REQUIRE(c.triangles_in == 1);
  REQUIRE(c.triangles_split == 0);
  REQUIRE(c.hits == 1);
  REQUIRE(rec.addr.size() == 1);
  CHECK(rec.addr[0] == 3u * 8u + 4u);  // ray (1, 1): column 1 - 1 + 4, row 4 - 1
  const cost::FrameOps f = cost::frame_ops(c, 6);
  CHECK(f.strip_vertices == 3);
  CHECK(f.fact_tests == 1);
  CHECK(f.cross_products == 1);
  CHECK(f.split_vertices == 0);
  CHECK(f.hits == 1);
  CHECK(f.normals == 1);
  const Ops want = 3.0 * VERTEX + ENTRY + DECIDE + FACT + CROSS + RAY_AND_ADDRESS + HIT + NORMAL;
  CHECK(want == Ops{103, 45, 6, 98, 38});  // the sums, by hand
  const Ops got = f.total();
  CHECK(got.add == 103);
  CHECK(got.mul == 45);
  CHECK(got.div == 6);
  CHECK(got.cmp == 98);
  CHECK(got.shift == 38);
  // stage 1 is the strip vertices' l, d_z, d_y only
  CHECK(f.stage[cost::ST_VERTEX] == (3.0 * Ops{9, 9, 0, 0, 4}));
}

TEST_CASE("opcount: a triangle split once, counted by hand", "[opcount]") {
  // x, y in {400, 1500} at l = 1000: Δd = 1100 >= l, 550 < l: k = 1, 6 grid vertices, 4 children.
  // Children (grid (i, j)): up (0,0)(1,0)(0,1) at x, y in {400, 950}: indices 1, 2 -> ray (1, 1);
  // up (1,0)(2,0)(1,1): N_z all 2 -> no; up (0,1)(1,1)(0,2): N_y all 2 -> no;
  // down (1,0)(1,1)(0,1): x {950, 950, 400}, y {400, 950, 950} -> ray (1, 1) again.
  Rec rec;
  const dp::Counters c = one_strip({400, 400, 1000, 1500, 400, 1000, 400, 1500, 1000}, rec);
  REQUIRE(c.triangles_split == 1);
  REQUIRE(c.max_depth == 1);
  REQUIRE(c.split_children == 4);
  REQUIRE(c.hits == 2);
  REQUIRE(rec.addr == std::vector<uint32_t>{28, 28});
  const cost::FrameOps f = cost::frame_ops(c, 6);
  CHECK(f.strip_vertices == 3);
  CHECK(f.split_vertices == 6);
  CHECK(f.fact_tests == 4);
  CHECK(f.cross_products == 1);
  CHECK(f.fact_passes == 2);
  CHECK(f.normals == 1);
  const Ops want = 3.0 * VERTEX + ENTRY + DECIDE + CROSS + FITS64 + 6.0 * CHILD_VERTEX + 4.0 * FACT +
                   2.0 * RAY_AND_ADDRESS + 2.0 * HIT + NORMAL;
  CHECK(want == Ops{343, 145, 18, 161, 101});
  const Ops got = f.total();
  CHECK(got.add == 343);
  CHECK(got.mul == 145);
  CHECK(got.div == 18);
  CHECK(got.cmp == 161);
  CHECK(got.shift == 101);
}

TEST_CASE("opcount: exact coverage adds the remainders and the edge test, counted by hand", "[opcount][issue13]") {
  // the unsplit triangle of the first case: ray (1, 1) at (0.5, 0.5) passes through it
  Rec rec;
  const dp::Counters c = one_strip({400, 400, 1000, 700, 400, 1000, 400, 700, 1000}, rec, true);
  REQUIRE(c.hits == 1);
  REQUIRE(c.exact_rejected == 0);
  const cost::FrameOps f = cost::frame_ops(c, 6, true);
  CHECK(f.fracs == 3);
  CHECK(f.exact_claims == 1);
  CHECK(f.total() == 3.0 * VERTEX + ENTRY + DECIDE + FACT + CROSS + RAY_AND_ADDRESS + HIT + NORMAL + 3.0 * FRAC + CLAIM);
  CHECK(f.total() == Ops{150, 81, 6, 149, 47});
  // the same counters read as a bbox frame miss exactly the exact mode's work
  CHECK(cost::frame_ops(c, 6, false).total() == Ops{103, 45, 6, 98, 38});

  // (0.4, 0.4), (0.7, 0.4), (0.4, 0.52): the box holds ray (1, 1), the triangle does not (its
  // long edge passes y = 0.48 at x = 0.5): bbox writes it, exact rejects it (no t, no normal)
  Rec rb, re;
  const std::vector<int32_t> miss{400, 400, 1000, 700, 400, 1000, 400, 520, 1000};
  const dp::Counters cb = one_strip(miss, rb, false), ce = one_strip(miss, re, true);
  CHECK(cb.hits == 1);
  CHECK(ce.hits == 0);
  CHECK(ce.exact_rejected == 1);
  CHECK(re.addr.empty());
  CHECK(cost::frame_ops(ce, 6, true).total() ==
        3.0 * VERTEX + ENTRY + DECIDE + FACT + CROSS + RAY_AND_ADDRESS + 3.0 * FRAC + CLAIM);
  // an exact frame's counters are refused as a bbox frame's
  CHECK_THROWS_WITH(cost::frame_ops(ce, 6, false), Catch::Contains("not those of one fast-model frame"));
}

TEST_CASE("opcount: a triangle between rays costs its vertices, the decision and one fact", "[opcount]") {
  // all three vertices inside ray cell (1, 1): eq. (7) fails, no cross product, no write
  Rec rec;
  const dp::Counters c = one_strip({100, 100, 1000, 300, 100, 1000, 100, 300, 1000}, rec);
  REQUIRE(c.hits == 0);
  const cost::FrameOps f = cost::frame_ops(c, 6);
  CHECK(f.cross_products == 0);
  CHECK(f.normals == 0);
  CHECK(f.total() == 3.0 * VERTEX + ENTRY + DECIDE + FACT);
}

TEST_CASE("opcount: counters of other models are refused", "[opcount]") {
  dp::Counters c;
  c.triangles_in = 10;
  c.triangles_split = 2;
  c.split_children = 8;  // a split with no split vertices: not a fast-model frame
  c.vertices_stage1 = 12;
  CHECK_THROWS_WITH(cost::frame_ops(c, 6), Catch::Contains("not those of one fast-model frame"));
}

TEST_CASE("opcount: eq. (21) reproduces the paper's ideal-case numbers", "[opcount][eq21]") {
  // PAPER.md section 7: T_scene = R, T_ray = 1: 81 R vs 84 R at 1x1, 144 R vs 336 R at 2x2,
  // 15 984 R vs 86 016 R at 32x32 (k = 5, V = 561, K = 1024).
  const double R = 786432;
  CHECK(cost::eq21a(R, 0, 1, R, 1).total() == 81 * R);
  CHECK(cost::eq21b(R, 1, 1).total() == 84 * R);
  CHECK(cost::eq21a(R, 1, 1, R, 4).total() == 144 * R);
  CHECK(cost::eq21b(R, 4, 1).total() == 336 * R);
  CHECK(cost::eq21a(R, 5, 1, R, 1024).total() == 15984 * R);
  CHECK(cost::eq21b(R, 1024, 1).total() == 86016 * R);
}

TEST_CASE("opcount: the counting run gives the fast model's counters", "[opcount]") {
  host::CameraSpec cam;
  cam.width = 64;
  cam.height = 48;
  cam.n_sub = 4;
  const test::DefaultView view = test::default_view(cam);
  const host::PreparedScene& sc = view.sc;
  cam = view.cam;
  const host::Frame& fr = view.fr;
  FrameBuffer fb;
  fb.reset(cam.width, cam.height, fr.S);
  const fast::Result r = fast::run(fr.regs, sc.stream.view(), fb, 2);
  const dp::Counters c = cost::run_counters(fr.regs, sc.stream.view(), 1);
  CHECK(c.triangles_in == r.counters.triangles_in);
  CHECK(c.hits == r.counters.hits);
  CHECK(c.split_children == r.counters.split_children);
  CHECK(c.split_vertices == r.counters.split_vertices);
  CHECK(c.normals_coded == r.counters.normals_coded);
  CHECK(c.unsplit_fact_passes == r.counters.unsplit_fact_passes);
  REQUIRE(c.hits > 100);
  REQUIRE(c.triangles_split > 0);
  // every triangle reaching a write codes its normal once: no more codes than writes
  CHECK(c.normals_coded <= c.hits);
  CHECK(c.vertices_stage1 == sc.stream.stats.triangles + 2 * sc.stream.stats.strips + c.split_vertices);
}

namespace {
host::Mesh random_soup(std::mt19937_64& rng, int n) {
  std::uniform_real_distribution<double> u(-1.0, 1.0), s(0.02, 0.4);
  host::Mesh m;
  for (int i = 0; i < n; ++i) {
    const glm::dvec3 c(u(rng), u(rng), u(rng));
    const uint32_t b = uint32_t(m.positions.size());
    for (int k = 0; k < 3; ++k) m.positions.push_back(c + s(rng) * glm::dvec3(u(rng), u(rng), u(rng)));
    m.triangles.push_back({b, b + 1, b + 2});
  }
  return m;
}
}  // namespace

TEST_CASE("classic caster: the BVH finds the brute-force nearest hit", "[opcount][classic]") {
  std::mt19937_64 rng(7);
  const host::Mesh m = random_soup(rng, 400);
  const cost::Bvh bvh(m);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  cost::TraceCounts n;
  int hits = 0;
  for (int i = 0; i < 4000; ++i) {
    const glm::dvec3 o(3.0 * u(rng), 3.0 * u(rng), 3.0 + u(rng));
    const glm::dvec3 target(0.8 * u(rng), 0.8 * u(rng), 0.8 * u(rng));
    const glm::dvec3 d = target - o;
    const cost::Hit a = bvh.trace(o, d, n), b = cost::brute_force(m, o, d);
    REQUIRE((a.tri == UINT32_MAX) == (b.tri == UINT32_MAX));
    if (b.tri != UINT32_MAX) {
      ++hits;
      REQUIRE(a.t == b.t);  // the same test on the same triangle (a tie may pick another index)
    }
  }
  CHECK(hits > 1000);
  CHECK(n.rays == 4000);
  CHECK(n.hits == uint64_t(hits));
  // the hierarchy prunes: far fewer tests than rays x triangles, and at least one per hit
  CHECK(n.tri_tests < n.rays * 400 / 5);
  CHECK(n.tri_tests >= uint64_t(hits));
}

TEST_CASE("classic caster: the frame's rays against brute force on the default scene's coarse mesh", "[opcount][classic]") {
  const host::Mesh m = host::make_knot_grid(48, 6).mesh;
  const cost::Bvh bvh(m);
  host::CameraSpec cam;
  cam.width = 32;
  cam.height = 24;
  cam.n_sub = 4;
  cam.eye = {0.1, 0.2, 2.5};
  cam.view = {0.0, 0.0, -1.0};
  const host::Frame fr = host::make_frame(cam, host::ObjectTransform{}, host::FrameOptions{});
  std::vector<uint32_t> hit;
  const cost::FrameTrace ft = cost::trace_frame(bvh, fr, 1u << 20, 2, 1, &hit);
  REQUIRE_FALSE(ft.sampled);
  REQUIRE(ft.counts.rays == uint64_t(fr.ws) * uint64_t(fr.hs));
  REQUIRE(hit.size() == ft.counts.rays);
  uint64_t agree = 0, hits = 0;
  for (int row = 0; row < fr.hs; ++row)
    for (int col = 0; col < fr.ws; ++col) {
      const cost::Hit b = cost::brute_force(m, cam.eye, fr.ray_dir(col, row));
      const uint32_t a = hit[std::size_t(row) * fr.ws + col];
      if (b.tri != UINT32_MAX) ++hits;
      if (a == b.tri) ++agree;
      else {
        // a tie between two triangles at the same t is the only allowed difference
        REQUIRE(a != UINT32_MAX);
        REQUIRE(b.tri != UINT32_MAX);
        double t = 0;
        const auto& tr = m.triangles[a];
        REQUIRE(cost::moller_trumbore(cam.eye, fr.ray_dir(col, row), m.positions[tr[0]], m.positions[tr[1]],
                                      m.positions[tr[2]], &t));
        REQUIRE(t == b.t);
      }
    }
  CHECK(hits > ft.counts.rays / 20);
  CHECK(ft.counts.hits == hits);
  CHECK(agree + 10 >= ft.counts.rays);
  // a sampled trace estimates the per-ray means of the full one
  const cost::FrameTrace sm = cost::trace_frame(bvh, fr, 1024, 1, 3);
  REQUIRE(sm.sampled);
  const double full = double(ft.counts.tri_tests) / double(ft.counts.rays);
  const double est = double(sm.counts.tri_tests) / double(sm.counts.rays);
  CHECK(est == Approx(full).epsilon(0.25));
}

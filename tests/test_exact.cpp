// The exact reference (models/exact): Embree against an analytic sphere, the sample positions
// against the datapath's ray numbering, δ_P against eq. (11) on random sub-pixel triangles, the
// δ_P pass against the fast model, and the UTS rendered exactly against the fast model.
#include <catch2/catch.hpp>

#include <cmath>
#include <map>
#include <random>

#include <glm/geometric.hpp>

#include "host/scene.hpp"
#include "host/uts.hpp"
#include "hw/datapath/processor.hpp"
#include "models/exact/exact.hpp"
#include "models/exact/metrics.hpp"
#include "models/fast/fast_model.hpp"
#include "models/util/error.hpp"
#include "test_util.hpp"

using namespace ptp;

namespace {
// Icosphere: the icosahedron, each face split into 4 `levels` times, vertices on the unit sphere.
host::Mesh icosphere(int levels, double radius, const glm::dvec3& centre) {
  const double t = (1.0 + std::sqrt(5.0)) / 2.0;
  std::vector<glm::dvec3> p = {{-1, t, 0}, {1, t, 0}, {-1, -t, 0}, {1, -t, 0}, {0, -1, t}, {0, 1, t},
                               {0, -1, -t}, {0, 1, -t}, {t, 0, -1}, {t, 0, 1}, {-t, 0, -1}, {-t, 0, 1}};
  for (auto& v : p) v = glm::normalize(v);
  std::vector<std::array<uint32_t, 3>> f = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11},
                                            {1, 5, 9},  {5, 11, 4}, {11, 10, 2}, {10, 7, 6}, {7, 1, 8},
                                            {3, 9, 4},  {3, 4, 2},  {3, 2, 6},   {3, 6, 8},  {3, 8, 9},
                                            {4, 9, 5},  {2, 4, 11}, {6, 2, 10},  {8, 6, 7},  {9, 8, 1}};
  for (int l = 0; l < levels; ++l) {
    std::map<std::pair<uint32_t, uint32_t>, uint32_t> mid;
    auto m = [&](uint32_t a, uint32_t b) {
      const auto key = std::make_pair(std::min(a, b), std::max(a, b));
      auto it = mid.find(key);
      if (it != mid.end()) return it->second;
      p.push_back(glm::normalize(p[a] + p[b]));
      return mid[key] = uint32_t(p.size() - 1);
    };
    std::vector<std::array<uint32_t, 3>> g;
    g.reserve(f.size() * 4);
    for (const auto& x : f) {
      const uint32_t a = m(x[0], x[1]), b = m(x[1], x[2]), c = m(x[2], x[0]);
      g.push_back({x[0], a, c});
      g.push_back({x[1], b, a});
      g.push_back({x[2], c, b});
      g.push_back({a, b, c});
    }
    f.swap(g);
  }
  host::Mesh mesh;
  for (auto& v : p) mesh.positions.push_back(centre + radius * v);
  mesh.triangles.assign(f.begin(), f.end());
  return mesh;
}

host::Frame frame_at(const glm::dvec3& eye, const glm::dvec3& view, int w, int h, int n_sub, double dl = 1.0,
                     const glm::dvec3& origin = glm::dvec3(0.0)) {
  host::CameraSpec cam;
  cam.eye = eye;
  cam.view = view;
  cam.width = w;
  cam.height = h;
  cam.n_sub = n_sub;
  host::ObjectTransform xf;
  xf.delta_l = dl;
  xf.origin = origin;
  host::FrameOptions fo;
  fo.near = 1e-3;
  fo.object_radius = 10.0;
  return host::make_frame(cam, xf, fo);
}
}  // namespace

TEST_CASE("exact: Embree agrees with an analytic sphere", "[exact]") {
  const double r = 1.0;
  const glm::dvec3 c(0.1, -0.05, 0.0);
  const host::Mesh sphere = icosphere(8, r, c);  // 1,310,720 triangles, chord sag < 3.2e-6 r
  exact::Geometry g;
  g.name = "sphere";
  g.positions = sphere.positions;
  g.triangles = sphere.triangles;
  g.normals = host::vertex_normals(sphere);
  const host::Frame fr = frame_at({0.3, 0.2, 4.0}, {-0.05, -0.06, -1.0}, 160, 120, 4);
  exact::Timing tm;
  const exact::SampleBuffer sb = exact::render(g, fr, {}, &tm);
  REQUIRE(sb.ws() == 320);
  int grazing = 0, cov_bad = 0, dist_bad = 0, normal_bad = 0, point_bad = 0, hits = 0;
  double worst_rel = 0, worst_n = 0;
  for (int row = 0; row < fr.hs; ++row)
    for (int col = 0; col < fr.ws; ++col) {
      // ray-sphere in double
      const glm::dvec3 o = fr.cam.eye, d = glm::normalize(fr.ray_dir(col, row));
      const glm::dvec3 oc = o - c;
      const double b = glm::dot(oc, d);
      const double q = glm::dot(oc, oc) - b * b;  // squared closest approach
      const double closest = std::sqrt(std::max(0.0, q));
      const exact::Sample& s = sb.at(col, row);
      if (std::fabs(closest - r) < 1e-4 * r) { ++grazing; continue; }
      const bool analytic_hit = closest < r;
      if (analytic_hit != s.hit) { ++cov_bad; continue; }
      if (!analytic_hit) continue;
      ++hits;
      const double t = -b - std::sqrt(r * r - q);
      const glm::dvec3 n = glm::normalize(o + t * d - c);
      // The tessellation's sag (< 3.2e-6 r) grows along a grazing ray as 1 / cos(incidence):
      // the distance is checked where the ray meets the surface at less than 70 degrees.
      const double rel = std::fabs(s.dist - t) / t;
      if (-glm::dot(n, d) > std::cos(70.0 * M_PI / 180.0)) {
        worst_rel = std::max(worst_rel, rel);
        dist_bad += rel >= 1e-5;
      }
      const double ang = std::acos(std::min(1.0, glm::dot(n, s.ns)));
      worst_n = std::max(worst_n, ang);
      normal_bad += ang > 1e-3;  // interpolated vertex normals on a 0.5-degree tessellation
      point_bad += !(glm::length(s.p - (o + s.dist * d)) < 1e-9);
    }
  INFO("hits " << hits << " grazing " << grazing << " worst rel " << worst_rel << " worst normal " << worst_n);
  CHECK(hits > 20000);
  CHECK(grazing < 200);
  CHECK(cov_bad == 0);
  CHECK(dist_bad == 0);
  CHECK(normal_bad == 0);
  CHECK(point_bad == 0);
  CHECK(tm.triangles == sphere.triangles.size());
  CHECK(tm.rays == std::size_t(fr.ws) * fr.hs);
}

TEST_CASE("exact: sample (col, row) is the datapath's ray (N_z, N_y)", "[exact]") {
  // A vertex with index N lies in (ray N-1, ray N] (docs/conventions.md); the ray of the sample the
  // datapath addresses for index (N_z, N_y) is therefore 0 to 1 sub-pixel right of / above it.
  const double dl = 1e-3;
  const host::Frame fr = frame_at({0.2, -0.1, 3.0}, {0.1, 0.05, -1.0}, 128, 96, 4, dl, {0.0, 0.0, 0.0});
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  int checked = 0, bad = 0;
  for (int i = 0; i < 20000; ++i) {
    const int32_t v[3] = {int32_t(U(rng) * 800), int32_t(U(rng) * 800), int32_t(U(rng) * 800)};
    const dp::VertexState s = dp::stage1(fr.regs, v);
    const dp::VertexIndex ix = dp::ray_index(s);
    uint32_t addr;
    if (!dp::fb_address(fr.regs, ix, &addr)) continue;
    const int col = int(addr % uint32_t(fr.ws)), row = int(addr / uint32_t(fr.ws));
    // project the vertex and the ray onto the screen (tan units / p_sub) in double
    const glm::dvec3 pw = host::grid_to_world(fr.xf, v) - fr.cam.eye;
    const glm::dvec3 rd = fr.ray_dir(col, row);
    const double pz = glm::dot(pw, fr.z_w) / glm::dot(pw, fr.f_w) / fr.p_sub;
    const double py = glm::dot(pw, fr.y_w) / glm::dot(pw, fr.f_w) / fr.p_sub;
    const double rz = glm::dot(rd, fr.z_w) / glm::dot(rd, fr.f_w) / fr.p_sub;
    const double ry = glm::dot(rd, fr.y_w) / glm::dot(rd, fr.f_w) / fr.p_sub;
    ++checked;
    const double ez = rz - pz, ey = ry - py;  // in [0, 1) up to the fixed-point error
    bad += !(ez > -1e-3 && ez < 1.0 + 1e-3 && ey > -1e-3 && ey < 1.0 + 1e-3);
  }
  CHECK(checked > 10000);
  CHECK(bad == 0);
}

namespace {
struct DeltaPRun {
  std::size_t triangles = 0, writes = 0, over = 0, claimed_miss = 0, exact_hits = 0, missed_hit = 0, split = 0;
  double max_ratio = 0;  // max δ_P / γ
};

// n random triangles with every edge <= L = `samples` sample sizes at D, at distances D..4D
// (denser near D),
// anywhere in the frame and in any orientation, quantised to the grid (Δl = L / 32).
DeltaPRun random_subpixel(int n_sub, std::size_t n, uint64_t seed, double samples = 1.0) {
  const int W = 256, H = 192;
  const double D = 1.0;
  host::CameraSpec cam;
  cam.width = W;
  cam.height = H;
  cam.n_sub = n_sub;
  const int S = host::supersample_per_axis(n_sub);
  const double p_sub = 2.0 * std::tan(0.5 * cam.fov_deg * M_PI / 180.0) / (W * S);
  const double L = samples * D * p_sub;  // samples = 1: eq. (1) for γ = one sample
  const double dl = L / 32.0;
  const host::Frame fr = frame_at({0, 0, 0}, {0, 0, -1}, W, H, n_sub, dl, {0.0, 0.0, -2.5});
  const double gamma = 2.0 * std::atan(0.5 * fr.p_sub);
  exact::TriangleProbe probe(fr);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  DeltaPRun out;
  std::vector<exact::ProbeWrite> w;
  const double tx = std::tan(0.5 * cam.fov_deg * M_PI / 180.0), ty = tx * H / W;
  while (out.triangles < n) {
    // centre: a random direction slightly beyond the screen, a random distance
    const double u = U(rng);
    const double e = D * (1.0 + 3.0 * u * u);  // more of them near D, the worst case
    const glm::dvec3 cw(e * tx * 1.02 * (2 * U(rng) - 1), e * ty * 1.02 * (2 * U(rng) - 1), -e);
    std::array<std::array<int32_t, 3>, 3> tri;
    glm::dvec3 vw[3];
    for (int k = 0; k < 3; ++k) {
      glm::dvec3 off;
      do off = glm::dvec3(2 * U(rng) - 1, 2 * U(rng) - 1, 2 * U(rng) - 1);
      while (glm::dot(off, off) > 1.0);
      const glm::dvec3 pw = cw + 0.5 * L * off;
      for (int q = 0; q < 3; ++q) tri[k][q] = int32_t(std::llround((pw[q] - fr.xf.origin[q]) / dl));
      vw[k] = host::grid_to_world(fr.xf, tri[k].data());
    }
    if (glm::length(vw[1] - vw[0]) > L || glm::length(vw[2] - vw[1]) > L || glm::length(vw[0] - vw[2]) > L) continue;
    ++out.triangles;
    w.clear();
    const uint64_t split_before = probe.counters().triangles_split;
    probe.run(tri, w);
    out.split += probe.counters().triangles_split - split_before;
    // exact ray-triangle geometry: which sample rays does the triangle really contain?
    auto ray_hits = [&](int col, int row) {
      const glm::dvec3 o = fr.cam.eye, d = fr.ray_dir(col, row);
      const glm::dvec3 e1 = vw[1] - vw[0], e2 = vw[2] - vw[0], pv = glm::cross(d, e2);
      const double det = glm::dot(e1, pv);
      if (det == 0) return false;
      const glm::dvec3 tv = o - vw[0];
      const double u = glm::dot(tv, pv) / det;
      const glm::dvec3 qv = glm::cross(tv, e1);
      const double v = glm::dot(d, qv) / det;
      return u >= 0 && v >= 0 && u + v <= 1 && glm::dot(e2, qv) / det > 0;
    };
    for (const exact::ProbeWrite& x : w) {
      ++out.writes;
      out.max_ratio = std::max(out.max_ratio, x.delta_p / gamma);
      out.over += x.delta_p > std::sqrt(2.0) * gamma;
      if (!ray_hits(int(x.addr % uint32_t(fr.ws)), int(x.addr / uint32_t(fr.ws)))) ++out.claimed_miss;
    }
    // rays the triangle contains that it did not claim (near its centre's sample)
    const double cz = cw.x / -cw.z / fr.p_sub, cy = cw.y / -cw.z / fr.p_sub;
    const int c0 = int(std::floor(cz + fr.ws / 2.0)) - 1, r0 = int(std::floor(fr.hs / 2.0 - cy)) - 1;
    for (int row = r0; row < r0 + 3; ++row)
      for (int col = c0; col < c0 + 3; ++col) {
        if (col < 0 || row < 0 || col >= fr.ws || row >= fr.hs || !ray_hits(col, row)) continue;
        ++out.exact_hits;
        bool claimed = false;
        for (const exact::ProbeWrite& x : w) claimed |= x.addr == uint32_t(row * fr.ws + col);
        out.missed_hit += !claimed;
      }
  }
  return out;
}
}  // namespace

TEST_CASE("exact: δ_P never exceeds eq. (11) on 10^6 random sub-pixel triangles", "[exact][delta_p]") {
  const DeltaPRun r = random_subpixel(1, 1000000, 2026);
  INFO("writes " << r.writes << " max δ_P/γ " << r.max_ratio << " bbox claims missing the triangle "
                 << r.claimed_miss << " exact hits " << r.exact_hits << " not claimed " << r.missed_hit
                 << " split " << r.split);
  CHECK(r.writes > 30000);  // most sub-pixel triangles fall between the rays
  CHECK(r.over == 0);
  CHECK(r.max_ratio <= std::sqrt(2.0));
  // the bbox test is conservative: every ray through a triangle is claimed (up to the fixed-point
  // projection's error, some 1e-3 sub-pixel), and it claims rays the triangle misses
  CHECK(r.missed_hit <= r.exact_hits / 100000);
  CHECK(r.claimed_miss > 0);
  WARN("N_sub 1: " << r.writes << " writes, max δ_P = " << r.max_ratio << " γ, " << r.claimed_miss
                   << " bbox claims miss the triangle (" << 100.0 * double(r.claimed_miss) / double(r.writes)
                   << " %), " << r.missed_hit << " of " << r.exact_hits << " exact hits unclaimed");
}

TEST_CASE("exact: δ_P against eq. (11) with the splitter (N_sub 4, pixel-sized triangles)", "[exact][delta_p]") {
  // Triangles of one pixel at D seen at N_sub = 4: the splitter (eq. 13) makes the children
  // sub-sample; γ is now one sample.
  const DeltaPRun r = random_subpixel(4, 100000, 7, 2.0);
  INFO("writes " << r.writes << " max δ_P/γ_sub " << r.max_ratio << " split " << r.split);
  CHECK(r.writes > 10000);
  CHECK(r.over == 0);
  WARN("N_sub 4: " << r.writes << " writes, max δ_P = " << r.max_ratio << " γ_sub, split " << r.split << ", "
                   << r.missed_hit << " of " << r.exact_hits << " exact hits unclaimed");
}

TEST_CASE("exact: the δ_P pass reproduces the fast model's frame buffer", "[exact][delta_p]") {
  for (int n_sub : {1, 4}) {
    host::CameraSpec cam;
    cam.width = 128;
    cam.height = 96;
    cam.n_sub = n_sub;
    const test::DefaultView view = test::default_view(cam);
    const host::PreparedScene& sc = view.sc;
    cam = view.cam;
    const host::Frame& fr = view.fr;
    FrameBuffer fb;
    fb.reset(cam.width, cam.height, fr.S);
    fast::run(fr.regs, sc.stream.view(), fb, 2);
    const exact::DeltaP d = exact::delta_p(fr, sc.stream, 2);
    REQUIRE(d.keys.size() == fb.key.size());
    std::size_t diff = 0;
    for (std::size_t i = 0; i < fb.key.size(); ++i) diff += d.keys[i] != fb.key[i];
    CHECK(diff == 0);
    CHECK(d.samples == fb.samples_written());
    CHECK(d.over_bound == 0);
    CHECK(d.max > 0);
  }
}

TEST_CASE("exact: the UTS traced exactly against the fast model", "[exact]") {
  host::CameraSpec cam;
  cam.width = 192;
  cam.height = 144;
  const test::DefaultView view = test::default_view(cam);
  const host::PreparedScene& sc = view.sc;
  cam = view.cam;
  const host::Frame& fr = view.fr;
  FrameBuffer fb;
  fb.reset(cam.width, cam.height, fr.S);
  fb.t_shift = fr.regs.t_shift;
  fb.delta_l = sc.stream.xf.delta_l;
  fast::run(fr.regs, sc.stream.view(), fb, 2);
  const exact::Geometry g = exact::uts_geometry(sc.stream);
  CHECK(g.triangles.size() == sc.stream.stats.triangles);
  const exact::SampleBuffer ref = exact::render(g, fr);
  const exact::SampleBuffer fast = exact::from_fb(fb, &fr, sc.stream.xf.rot, "fast");
  const exact::Metrics m = exact::compare(fast, ref);
  INFO("only fast " << m.only_a << " only exact " << m.only_b << " of " << m.hit_b);
  // the bbox test only adds coverage (a ray through a triangle is always claimed)
  CHECK(m.only_b <= m.hit_b / 1000);
  CHECK(m.only_a > 0);
  CHECK(m.only_a < m.hit_b / 20);
  // the nearest vertex is within about one pixel of the true hit: depth within ~ p
  CHECK(m.depth_rel.mean < fr.p_sub);
  // the same frame through .fb form: the hits and depths survive the conversion
  const FrameBuffer rf = exact::to_fb(ref, fb, sc.stream.xf.rot);
  const exact::SampleBuffer back = exact::from_fb(rf, &fr, sc.stream.xf.rot);
  const exact::Metrics mb = exact::compare(back, ref);
  CHECK(mb.only_a + mb.only_b == 0);
  CHECK(mb.depth_rel.max < 1e-6);
  CHECK(mb.normal_deg.max < 0.5);
}

TEST_CASE("exact: classic and truth geometries of the default scene", "[exact]") {
  host::CameraSpec cam;
  cam.width = 64;
  cam.height = 48;
  host::SceneOptions so;
  const host::PreparedScene sc = host::prepare_scene(so, cam);
  const exact::Geometry cl = exact::make_geometry(exact::Variant::classic, sc, so);
  CHECK(cl.triangles.size() == 2u * 48u * 6u);
  CHECK(cl.normals.size() == cl.positions.size());
  const exact::Geometry tr = exact::make_geometry(exact::Variant::truth, sc, so);
  CHECK(tr.refine_factor == 4.0);
  CHECK(tr.triangles.size() > 8 * sc.stream.stats.triangles);
  double longest = 0;
  for (const auto& t : tr.triangles)
    for (int k = 0; k < 3; ++k) longest = std::max(longest, glm::length(tr.positions[t[k]] - tr.positions[t[(k + 1) % 3]]));
  CHECK(longest <= sc.uts.l_max / 4 * (1 + 1e-9));
  CHECK_THROWS_AS(exact::truth_geometry(so, sc.uts, sc.stream.stats.triangles, 0.0, 10), Error);
  CHECK_THROWS_AS(exact::parse_variant("nope"), Error);
}

TEST_CASE("exact: the worst case of eq. (11) is (1 + sqrt 3) / 2 γ, inside sqrt 2 γ", "[exact][delta_p]") {
  // A triangle with every edge just under L = one pixel at D: vertex A at the bounding box's low
  // corner, B and C at 15 degrees off the axes (then |BC| = L too), the ray just inside the box's
  // far corner, A nearest the screen. The ray is sqrt(2) cos 15° L = (1 + sqrt 3)/2 L from A:
  // the largest distance from a vertex to a point of the bounding box of a triangle of diameter L.
  const int W = 256, H = 192;
  const double D = 1.0;
  host::CameraSpec cam;
  cam.width = W;
  cam.height = H;
  const double p = 2.0 * std::tan(0.5 * cam.fov_deg * M_PI / 180.0) / W;
  const double L = D * p, dl = L / 1024.0;  // a fine grid: quantisation < 1/2000 pixel
  const host::Frame fr = frame_at({0, 0, 0}, {0, 0, -1}, W, H, 1, dl, {0.0, 0.0, -1.0});
  const double gamma = 2.0 * std::atan(0.5 * fr.p_sub);
  const double s = 1.0 - 1e-3, c15 = std::cos(M_PI / 12), s15 = std::sin(M_PI / 12);
  // screen positions in pixels; ray (N_z, N_y) = (1, 1) is at (0.5, 0.5)
  const double ax = 0.5 + 2e-3 - s * c15, ay = ax;
  const double scr[3][2] = {{ax, ay}, {ax + s * c15, ay + s * s15}, {ax + s * s15, ay + s * c15}};
  const double depth[3] = {D, D * (1 + 1e-5), D * (1 + 1e-5)};  // A nearest
  std::array<std::array<int32_t, 3>, 3> tri;
  glm::dvec3 vw[3];
  for (int k = 0; k < 3; ++k) {
    const glm::dvec3 w(scr[k][0] * p * depth[k], scr[k][1] * p * depth[k], -depth[k]);
    for (int q = 0; q < 3; ++q) tri[k][q] = int32_t(std::llround((w[q] - fr.xf.origin[q]) / dl));
    vw[k] = host::grid_to_world(fr.xf, tri[k].data());
  }
  for (int k = 0; k < 3; ++k) REQUIRE(glm::length(vw[k] - vw[(k + 1) % 3]) <= L);
  exact::TriangleProbe probe(fr);
  std::vector<exact::ProbeWrite> w;
  probe.run(tri, w);
  REQUIRE(w.size() == 1);
  const uint32_t want = uint32_t((H / 2 - 1) * W + (W / 2));  // col W/2, row H/2 - 1: ray (1, 1)
  CHECK(w[0].addr == want);
  const double sharp = (1.0 + std::sqrt(3.0)) / 2.0;
  INFO("δ_P / γ = " << w[0].delta_p / gamma);
  CHECK(w[0].delta_p / gamma > sharp * 0.99);
  CHECK(w[0].delta_p / gamma <= std::sqrt(2.0));
}

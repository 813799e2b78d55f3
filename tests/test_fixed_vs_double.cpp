// The bit-accurate datapath against the double-precision implementation of the same algorithm
// (models/reference), on random sub-pixel triangles seen by random cameras. Both see exactly the
// same grid geometry, so the differences are those of the fixed-point formats of h, the plane
// normals and the rounding of t.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdio>
#include <random>

#include <glm/geometric.hpp>

#include "host/camera.hpp"
#include "host/uts.hpp"
#include "hw/datapath/processor.hpp"
#include "models/reference/reference.hpp"

using namespace ptp;

namespace {
struct Agreement {
  uint64_t triangles = 0, disagree = 0, writes = 0, hits_fixed = 0, hits_ref = 0;
  double max_t_rel = 0.0;
  double max_dist_err = 0.0;   // |sqrt(t_fixed) - sqrt(t_ref)| in units of L_max
  uint64_t t_off = 0;          // writes whose t differs by more than 1e-5 relative
};

glm::dvec3 random_unit(std::mt19937_64& rng) {
  std::normal_distribution<double> nd;
  glm::dvec3 v(nd(rng), nd(rng), nd(rng));
  return glm::normalize(v);
}

Agreement run_trials(uint64_t seed, int cameras, int per_camera) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  Agreement ag;
  const int ss[3] = {1, 4, 16};
  for (int c = 0; c < cameras; ++c) {
    host::CameraSpec cam;
    cam.width = 640;
    cam.height = 480;
    cam.n_sub = ss[c % 3];
    cam.fov_deg = 30.0 + 60.0 * u01(rng);
    cam.eye = 5.0 * glm::dvec3(u01(rng) - 0.5, u01(rng) - 0.5, u01(rng) - 0.5);
    cam.view = random_unit(rng);
    cam.up = random_unit(rng);
    const double d_min = 2.0;
    const double l_max = d_min * 2.0 * std::tan(0.5 * host::pixel_gamma(cam));
    host::ObjectTransform xf;
    xf.delta_l = l_max / 32.0;
    xf.origin = cam.eye + 3.0 * glm::normalize(cam.view) + glm::dvec3(u01(rng), u01(rng), u01(rng));
    host::FrameOptions fo;
    fo.near = d_min / 8;
    fo.object_radius = 20.0;
    const host::Frame fr = host::make_frame(cam, xf, fo);
    ref::Config rc;
    rc.eye = cam.eye;
    rc.f = fr.f_w;
    rc.z = fr.z_w;
    rc.y = fr.y_w;
    rc.p_sub = fr.p_sub;
    rc.ws = fr.ws;
    rc.hs = fr.hs;
    rc.near = fo.near;
    rc.k_max = fo.k_max;
    dp::SplitScratch scr;
    for (int t = 0; t < per_camera; ++t) {
      // a point on a random ray through the screen, at distance D_min .. 4 D_min
      const double a = (u01(rng) - 0.5) * fr.ws, b = (u01(rng) - 0.5) * fr.hs;
      const glm::dvec3 dir = fr.f_w + a * fr.p_sub * fr.z_w + b * fr.p_sub * fr.y_w;
      const glm::dvec3 p = cam.eye + (d_min * (1.0 + 3.0 * u01(rng))) * dir;
      int32_t v[3][3];
      glm::dvec3 w[3];
      for (int k = 0; k < 3; ++k) {
        const glm::dvec3 q = p + (0.5 * l_max * u01(rng)) * random_unit(rng);
        const glm::dvec3 g = (q - xf.origin) / xf.delta_l;
        for (int c2 = 0; c2 < 3; ++c2) v[k][c2] = int32_t(std::lround(g[c2]));
        w[k] = host::grid_to_world(xf, v[k]);
      }
      dp::Counters n;
      std::vector<std::pair<uint32_t, uint64_t>> fx;
      auto sink = [&](uint32_t addr, uint64_t key) { fx.push_back({addr, key}); };
      const dp::VertexState s0 = dp::stage1(fr.regs, v[0]), s1 = dp::stage1(fr.regs, v[1]),
                            s2 = dp::stage1(fr.regs, v[2]);
      auto idx = [&](const dp::VertexState& s) { return s.l >= fr.regs.l_near ? dp::ray_index(s) : dp::VertexIndex{0, 0}; };
      dp::process_triangle(fr.regs, v[0], v[1], v[2], s0, s1, s2, idx(s0), idx(s1), idx(s2), scr, n, sink);
      std::vector<ref::Write> rw;
      ref::Counters rn;
      ref::triangle(rc, w[0], w[1], w[2], rw, rn);
      ++ag.triangles;
      ag.hits_fixed += fx.size();
      ag.hits_ref += rw.size();
      bool same = fx.size() == rw.size();
      for (std::size_t i = 0; same && i < fx.size(); ++i) {
        same = fx[i].first == rw[i].addr;
        if (same) {
          const double tf = std::ldexp(double(dp::fb_key_t(fx[i].second)), fr.regs.t_shift) * xf.delta_l * xf.delta_l;
          const double rel = std::fabs(tf - rw[i].t) / rw[i].t;
          ag.max_t_rel = std::max(ag.max_t_rel, rel);
          ag.t_off += rel > 1e-5;
          ag.max_dist_err = std::max(ag.max_dist_err, std::fabs(std::sqrt(tf) - std::sqrt(rw[i].t)) / l_max);
          ++ag.writes;
        }
      }
      if (!same) ++ag.disagree;
    }
  }
  return ag;
}
}  // namespace

TEST_CASE("fixed point agrees with double on 10^6 random sub-pixel triangles", "[fixed_vs_double]") {
  const Agreement ag = run_trials(20261214, 1000, 1000);
  const double rate = double(ag.disagree) / double(ag.triangles);
  std::printf("fixed vs double: %llu triangles, %llu disagree (rate %.3g), hits fixed %llu ref %llu, "
              "max relative t error %.3g, writes with t off by > 1e-5: %llu of %llu, max distance error %.3g L_max\n",
              (unsigned long long)ag.triangles, (unsigned long long)ag.disagree, rate,
              (unsigned long long)ag.hits_fixed, (unsigned long long)ag.hits_ref, ag.max_t_rel,
              (unsigned long long)ag.t_off, (unsigned long long)ag.writes, ag.max_dist_err);
  REQUIRE(ag.triangles == 1000000);
  // A decision flips only when a vertex lies within the fixed-point error of a ray line; the
  // error budget of docs/formats.md is < 2e-3 sub-pixels, i.e. a flip rate of at most about
  // 6 coordinates x 2 x 2e-3 = 2.4 %; the bound below leaves a factor of 2 to that worst case.
  CHECK(rate < 0.012);
  CHECK(ag.hits_fixed > 100000);  // the test must exercise hits, not only misses
  // t: with the same nearest vertex only h's quantisation (1/32 grid unit) and the truncation of
  // t's fraction remain, < 1e-5 relative at >= D_min (~10^4 grid units). When two vertices are
  // almost equally near the screen, the fixed l may pick the other one: then t is that of
  // another vertex of the same triangle, at most one edge (<= L_max) farther or nearer.
  CHECK(double(ag.t_off) < 0.01 * double(ag.writes));
  CHECK(ag.max_dist_err < 1.0);
}

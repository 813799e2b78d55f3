#pragma once
// Random sub-pixel triangles seen by random cameras, through the bit-accurate datapath and the
// double-precision reference: the property test of tests/test_fixed_vs_double.cpp and the long
// run of scripts/property_run.sh (ptp_property). Both see exactly the same grid geometry.
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include <glm/geometric.hpp>

#include "host/camera.hpp"
#include "host/uts.hpp"
#include "hw/datapath/processor.hpp"
#include "models/reference/reference.hpp"

namespace ptp::test {
struct Agreement {
  uint64_t triangles = 0, disagree = 0, writes = 0, hits_fixed = 0, hits_ref = 0;
  double max_t_rel = 0.0;
  double max_dist_err = 0.0;   // |sqrt(t_fixed) - sqrt(t_ref)| in units of L_max
  uint64_t t_off = 0;          // writes whose t differs by more than 1e-5 relative
};

inline glm::dvec3 random_unit(std::mt19937_64& rng) {
  std::normal_distribution<double> nd;
  glm::dvec3 v(nd(rng), nd(rng), nd(rng));
  return glm::normalize(v);
}

inline Agreement run_trials(uint64_t seed, int cameras, int per_camera) {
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
}  // namespace ptp::test

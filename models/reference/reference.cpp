#include "models/reference/reference.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <glm/geometric.hpp>

#include "hw/datapath/datapath.hpp"

namespace ptp::ref {

namespace {
struct V {
  glm::dvec3 p;
  double e, dz, dy;
  dp::VertexIndex idx;
};

int32_t index_of(double d, double l) {
  const double q = std::ceil((d + 0.5 * l) / l);  // eqs. (4), (6)
  if (q > dp::INDEX_SAT) return dp::INDEX_SAT;
  if (q < -dp::INDEX_SAT) return -dp::INDEX_SAT;
  return int32_t(q);
}

V make_vertex(const Config& c, const glm::dvec3& p) {
  V v;
  v.p = p;
  const glm::dvec3 r = p - c.eye;
  v.e = glm::dot(r, c.f);
  v.dz = glm::dot(r, c.z);
  v.dy = glm::dot(r, c.y);
  const double l = v.e * c.p_sub;
  v.idx = {index_of(v.dz, l), index_of(v.dy, l)};
  return v;
}

void emit(const Config& c, const V* v[3], const glm::dvec3& n, std::vector<Write>& out, Counters& cnt) {
  if (!dp::intersects(v[0]->idx, v[1]->idx, v[2]->idx)) return;
  const dp::VertexIndex ray = dp::ray_of(v[0]->idx, v[1]->idx, v[2]->idx);
  dp::FrameRegs g;
  g.half_w = c.ws / 2;
  g.half_h = c.hs / 2;
  uint32_t addr;
  if (!dp::fb_address(g, ray, &addr)) { ++cnt.off_screen; return; }
  int m = 0;  // eq. (9): the vertex nearest the screen, ties to the earlier one
  if (v[1]->e < v[m]->e) m = 1;
  if (v[2]->e < v[m]->e) m = 2;
  const glm::dvec3 r = v[m]->p - c.eye;
  ++cnt.hits;
  out.push_back({addr, glm::dot(r, r), n});  // eq. (10)
}
}  // namespace

void triangle(const Config& c, const glm::dvec3& a, const glm::dvec3& b, const glm::dvec3& cc,
              std::vector<Write>& out, Counters& n) {
  ++n.triangles_in;
  const V va = make_vertex(c, a), vb = make_vertex(c, b), vc = make_vertex(c, cc);
  const double e_vm = std::min(va.e, std::min(vb.e, vc.e));
  if (e_vm < c.near || !(e_vm > 0.0)) { ++n.culled_near; return; }
  const glm::dvec3 cr = glm::cross(b - a, cc - a);
  const double len = glm::length(cr);
  if (!(len > 0.0)) { ++n.culled_degenerate; return; }
  const glm::dvec3 nrm = cr / len;
  const double dd = std::max({std::fabs(va.dz - vb.dz), std::fabs(va.dz - vc.dz), std::fabs(vc.dz - vb.dz),
                              std::fabs(va.dy - vb.dy), std::fabs(va.dy - vc.dy), std::fabs(vc.dy - vb.dy)});
  const double l_vm = e_vm * c.p_sub;
  // eq. (13) with the margin of dp::split_measure (docs/accuracy.md): a parent spanning more than
  // one ray on an axis is split by max over axes of Δd + X Δl, X = max(max N, 2 - min N)
  double m = dd;
  if (!dp::span_one(va.idx, vb.idx, vc.idx)) {
    const double dl = c.p_sub * (std::max({va.e, vb.e, vc.e}) - e_vm);
    auto axis = [&](double a0, double a1, double a2, int32_t n0, int32_t n1, int32_t n2) {
      const double x = std::max(std::max({n0, n1, n2}), 2 - std::min({n0, n1, n2}));
      return std::max({a0, a1, a2}) - std::min({a0, a1, a2}) + x * dl;
    };
    m = std::max(axis(va.dz, vb.dz, vc.dz, va.idx.n_z, vb.idx.n_z, vc.idx.n_z),
                 axis(va.dy, vb.dy, vc.dy, va.idx.n_y, vb.idx.n_y, vc.idx.n_y));
  }
  int k = 0;  // split while M / 2^k >= l_vm
  while (k < c.k_max && std::ldexp(m, -k) >= l_vm) ++k;
  if (k == 0) {
    ++n.triangles_processed;
    const V* v[3] = {&va, &vb, &vc};
    emit(c, v, nrm, out, n);
    return;
  }
  ++n.triangles_split;
  const int nn = 1 << k;
  std::vector<V> grid(dp::grid_vertex_count(k));
  for (int j = 0; j <= nn; ++j)
    for (int i = 0; i + j <= nn; ++i) {
      const double wi = double(i) / nn, wj = double(j) / nn;  // eq. (14) composed: barycentric
      grid[dp::grid_vertex(i, j, k)] = make_vertex(c, a + wi * (b - a) + wj * (cc - a));
    }
  n.triangles_processed += uint64_t(dp::child_count(k));
  for (int j = 0; j < nn; ++j)
    for (int i = 0; i + j < nn; ++i) {
      const V* up[3] = {&grid[dp::grid_vertex(i, j, k)], &grid[dp::grid_vertex(i + 1, j, k)],
                        &grid[dp::grid_vertex(i, j + 1, k)]};
      emit(c, up, nrm, out, n);
      if (i + j + 1 < nn) {
        const V* dn[3] = {&grid[dp::grid_vertex(i + 1, j, k)], &grid[dp::grid_vertex(i + 1, j + 1, k)],
                          &grid[dp::grid_vertex(i, j + 1, k)]};
        emit(c, dn, nrm, out, n);
      }
    }
}

Counters render(const Config& c, const std::vector<glm::dvec3>& positions,
                const std::vector<std::array<uint32_t, 3>>& triangles, FrameBuffer& fb) {
  fb.ws = c.ws;
  fb.hs = c.hs;
  fb.t.assign(std::size_t(c.ws) * c.hs, std::numeric_limits<double>::infinity());
  fb.n.assign(fb.t.size(), glm::vec3(0.0f));
  Counters n;
  std::vector<Write> w;
  for (const auto& tri : triangles) {
    w.clear();
    triangle(c, positions[tri[0]], positions[tri[1]], positions[tri[2]], w, n);
    for (const Write& x : w)
      if (x.t < fb.t[x.addr]) {
        fb.t[x.addr] = x.t;
        fb.n[x.addr] = glm::vec3(x.n);
      }
  }
  return n;
}

}  // namespace ptp::ref

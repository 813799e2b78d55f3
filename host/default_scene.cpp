#include "host/default_scene.hpp"

#include <cmath>

#include <glm/geometric.hpp>

#include "models/util/error.hpp"

namespace ptp::host {

namespace {
// Trefoil curve c(s) and its first two derivatives.
glm::dvec3 curve(double s) {
  return KNOT_SCALE * glm::dvec3(std::sin(s) + 2 * std::sin(2 * s), std::cos(s) - 2 * std::cos(2 * s),
                                 -std::sin(3 * s));
}
glm::dvec3 curve_d1(double s) {
  return KNOT_SCALE * glm::dvec3(std::cos(s) + 4 * std::cos(2 * s), -std::sin(s) + 4 * std::sin(2 * s),
                                 -3 * std::cos(3 * s));
}
glm::dvec3 curve_d2(double s) {
  return KNOT_SCALE * glm::dvec3(-std::sin(s) - 8 * std::sin(2 * s), -std::cos(s) + 8 * std::cos(2 * s),
                                 9 * std::sin(3 * s));
}
}  // namespace

glm::dvec3 knot_point(double u, double v, glm::dvec3* normal) {
  const glm::dvec3 d1 = curve_d1(u), d2 = curve_d2(u);
  const glm::dvec3 t = glm::normalize(d1);
  const glm::dvec3 b = glm::normalize(glm::cross(d1, d2));  // Frenet binormal (never zero here)
  const glm::dvec3 n = glm::cross(b, t);
  const glm::dvec3 out = std::cos(v) * n + std::sin(v) * b;
  if (normal) *normal = out;
  return curve(u) + KNOT_TUBE * out;
}

DefaultScene make_default_scene(double l_max, std::size_t max_triangles) {
  if (!(l_max > 0.0) || !std::isfinite(l_max)) throw Error("default scene: L_max must be positive");
  DefaultScene sc;
  int nu = 48, nv = 6;  // the coarse triangulation
  std::vector<glm::dvec3> p;
  const double two_pi = 2.0 * M_PI;
  for (;;) {
    if (std::size_t(2) * nu * nv > max_triangles)
      throw Error("default scene: refining to L_max = " + std::to_string(l_max) + " needs more than " +
                  std::to_string(max_triangles) + " triangles");
    p.resize(std::size_t(nu) * nv);
    for (int j = 0; j < nv; ++j)
      for (int i = 0; i < nu; ++i) p[std::size_t(j) * nu + i] = knot_point(two_pi * i / nu, two_pi * j / nv);
    double lu = 0, lv = 0, ld = 0;
    for (int j = 0; j < nv; ++j)
      for (int i = 0; i < nu; ++i) {
        const glm::dvec3& a = p[std::size_t(j) * nu + i];
        const glm::dvec3& bu = p[std::size_t(j) * nu + (i + 1) % nu];
        const glm::dvec3& bv = p[std::size_t((j + 1) % nv) * nu + i];
        lu = std::max(lu, glm::length(bu - a));
        lv = std::max(lv, glm::length(bv - a));
        const glm::dvec3& buv = p[std::size_t((j + 1) % nv) * nu + (i + 1) % nu];
        // both diagonals: the strip uses one or the other depending on orientation
        ld = std::max(ld, std::max(glm::length(bu - bv), glm::length(buv - a)));
      }
    const double worst = std::max(lu, std::max(lv, ld));
    if (worst <= l_max) {
      sc.longest_edge = worst;
      break;
    }
    // Refine the parameter grid (new vertices on the exact surface): each direction is divided
    // finely enough that its edges are below L_max / sqrt(2), so the diagonals meet eq. (1) too;
    // the loop re-measures and refines again if the grid's skew still leaves an edge too long.
    const double target = l_max / std::sqrt(2.0);
    const int nu2 = lu > target ? int(std::ceil(nu * lu / target)) : nu;
    const int nv2 = lv > target ? int(std::ceil(nv * lv / target)) : nv;
    if (nu2 == nu && nv2 == nv) {  // the diagonal alone is too long: refine both a little
      nu = int(std::ceil(nu * 1.03));
      nv = int(std::ceil(nv * 1.03));
    } else {
      nu = nu2;
      nv = nv2;
    }
    ++sc.refinements;
  }
  DefaultScene grid = make_knot_grid(nu, nv);
  grid.refinements = sc.refinements;
  grid.longest_edge = sc.longest_edge;
  return grid;
}

DefaultScene make_knot_grid(int nu, int nv) {
  if (nu < 3 || nv < 3) throw Error("knot grid needs at least 3x3 vertices");
  DefaultScene sc;
  const double two_pi = 2.0 * M_PI;
  Positions p(std::size_t(nu) * nv);  // (every point written below)
  for (int j = 0; j < nv; ++j)
    for (int i = 0; i < nu; ++i) p[std::size_t(j) * nu + i] = knot_point(two_pi * i / nu, two_pi * j / nv);
  sc.nu = nu;
  sc.nv = nv;
  sc.mesh.positions = std::move(p);
  // Orientation: the strip's first triangle (i,j),(i,j+1),(i+1,j) has normal P_v x P_u; flip the
  // strip order if that points inwards, so every triangle's winding faces outwards.
  glm::dvec3 nrm;
  const glm::dvec3 p00 = knot_point(0, 0, &nrm);
  const glm::dvec3 pu = knot_point(1e-4, 0) - p00, pv = knot_point(0, 1e-4) - p00;
  const bool flip = glm::dot(glm::cross(pv, pu), nrm) < 0;
  auto id = [&](int i, int j) { return uint32_t(std::size_t(j % nv) * nu + (i % nu)); };
  sc.strips.begin.push_back(0);
  for (int j = 0; j < nv; ++j) {
    const int ja = flip ? j + 1 : j, jb = flip ? j : j + 1;
    for (int i = 0; i <= nu; ++i) {
      sc.strips.indices.push_back(id(i, ja));
      sc.strips.indices.push_back(id(i, jb));
    }
    sc.strips.begin.push_back(sc.strips.indices.size());
  }
  // The same triangles as an indexed list (for the reference renderer and mesh tools).
  sc.mesh.triangles.reserve(std::size_t(2) * nu * nv);
  for (std::size_t s = 0; s < sc.strips.count(); ++s)
    for (std::size_t k = sc.strips.begin[s]; k + 2 < sc.strips.begin[s + 1]; ++k) {
      const uint32_t a = sc.strips.indices[k], b = sc.strips.indices[k + 1], c = sc.strips.indices[k + 2];
      if (((k - sc.strips.begin[s]) & 1) == 0) sc.mesh.triangles.push_back({a, b, c});
      else sc.mesh.triangles.push_back({b, a, c});
    }
  return sc;
}

}  // namespace ptp::host

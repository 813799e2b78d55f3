// The near-equilateral UTS: CGAL remeshing, the regular grid split on PN patches, the local
// eq. (1) splitting after it, and the fallback for meshes CGAL cannot take.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdio>
#include <map>
#include <tuple>
#include <utility>

#include <glm/geometric.hpp>

#include "host/remesh.hpp"
#include "host/uts_grid.hpp"
#include "icosahedron.hpp"

using namespace ptp;

namespace {

host::Mesh icosphere(int subdiv_edge_len_steps) {
  host::Mesh ico = test::icosahedron();
  host::refine_to_edge_length(ico, 2.0 / subdiv_edge_len_steps, 1000000, host::RefineOptions{false, 60.0});
  for (auto& p : ico.positions) p = glm::normalize(p);
  return ico;
}

// Every undirected edge is used exactly twice, once in each direction (closed and consistently wound).
bool closed_and_oriented(const host::Mesh& m) {
  std::map<std::pair<uint32_t, uint32_t>, int> directed;
  for (const auto& t : m.triangles)
    for (int k = 0; k < 3; ++k) ++directed[{t[k], t[(k + 1) % 3]}];
  for (const auto& [e, c] : directed)
    if (c != 1 || directed.count({e.second, e.first}) == 0 || directed.at({e.second, e.first}) != 1) return false;
  return true;
}

// A unit sphere and, as a second component, a sphere of radius 0.06 with input edges of about
// 0.015 at x = 1.2.
host::Mesh two_spheres() {
  host::Mesh m = icosphere(8);
  const host::Mesh s = icosphere(8);
  const uint32_t base = uint32_t(m.positions.size());
  for (const auto& p : s.positions) m.positions.push_back(glm::dvec3(1.2, 0, 0) + 0.06 * p);
  for (const auto& t : s.triangles) m.triangles.push_back({base + t[0], base + t[1], base + t[2]});
  return m;
}

}  // namespace

TEST_CASE("grid split of one flat triangle: n^2 congruent triangles, same winding", "[uts_grid]") {
  host::CoarseMesh c;
  c.mesh.positions = {{0, 0, 0}, {3, 0, 0}, {0, 3, 0}};
  c.mesh.triangles = {{0, 1, 2}};
  c.normals = {{0, 0, 1}, {0, 0, 1}, {0, 0, 1}};  // one plane: PN is the plane itself
  for (int n : {1, 2, 3, 5}) {
    const host::Mesh g = host::grid_split(c, n, 2);
    REQUIRE(g.triangles.size() == std::size_t(n * n));
    CHECK(g.positions.size() == std::size_t((n + 1) * (n + 2) / 2));
    for (const auto& t : g.triangles) {
      const glm::dvec3 cr = glm::cross(g.positions[t[1]] - g.positions[t[0]], g.positions[t[2]] - g.positions[t[0]]);
      CHECK(cr.z == Approx(9.0 / (n * n)).epsilon(1e-9));  // area 4.5 / n^2, counter-clockwise as the parent
      CHECK(std::fabs(cr.x) + std::fabs(cr.y) < 1e-12);
      for (int k = 0; k < 3; ++k) {
        const double l = glm::length(g.positions[t[k]] - g.positions[t[(k + 1) % 3]]);
        const bool leg = std::fabs(l - 3.0 / n) < 1e-9, hyp = std::fabs(l - 3.0 * std::sqrt(2.0) / n) < 1e-9;
        CHECK((leg || hyp));
      }
    }
  }
}

TEST_CASE("grid split on PN patches: watertight and near the sphere", "[uts_grid]") {
  const host::Mesh ico = icosphere(2);  // 80 faces on the unit sphere
  host::CoarseMesh c;
  c.mesh = ico;
  c.normals.assign(ico.positions.begin(), ico.positions.end());  // the sphere's normals
  const host::Mesh g = host::grid_split(c, 4, 2);
  CHECK(g.triangles.size() == 16 * ico.triangles.size());
  CHECK(closed_and_oriented(g));
  double pn = 0;
  for (const auto& p : g.positions) pn = std::max(pn, std::fabs(glm::length(p) - 1.0));
  // The same grid on flat facets (crease everywhere: no normals).
  c.normals.assign(c.normals.size(), glm::dvec3(0.0));
  const host::Mesh f = host::grid_split(c, 4, 1);
  double flat = 0;
  for (const auto& p : f.positions) flat = std::max(flat, std::fabs(glm::length(p) - 1.0));
  CHECK(closed_and_oriented(f));
  CHECK(flat > 0.05);        // a facet's centre sits well inside the sphere
  CHECK(pn < 0.2 * flat);    // the PN patches follow it
}

TEST_CASE("grid split with per-edge n: conforming across edges of different n, area kept", "[uts_grid]") {
  // A 4 x 4 square of two triangles, each edge split into ceil(length) segments: legs 4, the
  // diagonal 6, so both faces have n_f = 6 grids whose leg rows merge 6 points onto 4.
  host::CoarseMesh c;
  c.mesh.positions = {{0, 0, 0}, {4, 0, 0}, {4, 4, 0}, {0, 4, 0}};
  c.mesh.triangles = {{0, 1, 2}, {0, 2, 3}};
  c.normals.assign(4, glm::dvec3(0, 0, 1));
  const auto n_of = [&](uint32_t a, uint32_t b) {
    return int(std::ceil(glm::length(c.mesh.positions[a] - c.mesh.positions[b]) - 1e-9));
  };
  const host::Mesh g = host::grid_split_edges(c, n_of, 2);
  // Points: 4 corners, 3 per leg, 5 on the diagonal, (6-1)(6-2)/2 = 10 inside each face.
  CHECK(g.positions.size() == 4 + 4 * 3 + 5 + 2 * 10);
  double area = 0;
  std::map<std::pair<uint32_t, uint32_t>, int> directed;
  for (const auto& t : g.triangles) {
    const glm::dvec3 cr = glm::cross(g.positions[t[1]] - g.positions[t[0]], g.positions[t[2]] - g.positions[t[0]]);
    CHECK(cr.z > 1e-9);  // no triangle flipped or degenerate by the merging
    area += 0.5 * cr.z;
    // Rows merged onto a leg stretch their edges to the row inside (the local splitting and
    // flip_long_edges take them in build_uts); every triangle off the legs keeps its grid edges.
    bool on_leg = false;
    for (uint32_t v : t) {
      const glm::dvec3& p = g.positions[v];
      on_leg = on_leg || p.y == 0.0 || p.x == 4.0 || p.x == 0.0 || p.y == 4.0;
    }
    for (int k = 0; k < 3; ++k) {
      ++directed[{t[k], t[(k + 1) % 3]}];
      CHECK(glm::length(g.positions[t[k]] - g.positions[t[(k + 1) % 3]]) <= (on_leg ? 1.5 : 1.0) + 1e-9);
    }
  }
  CHECK(area == Approx(16.0).epsilon(1e-12));
  // Every edge inside is used once each way; the border is the square's 16 unit segments.
  int border = 0;
  for (const auto& [e, cnt] : directed) {
    CHECK(cnt == 1);
    if (directed.count({e.second, e.first}) == 0) {
      ++border;
      CHECK(glm::length(g.positions[e.first] - g.positions[e.second]) == Approx(1.0));
    }
  }
  CHECK(border == 16);
  // 36 per face less one for each of the 2 x 2 leg segments merged away.
  CHECK(g.triangles.size() == 2 * (36 - 2 * 2));
  // The same n on every edge gives grid_split's n x n grids exactly.
  const host::Mesh u = host::grid_split_edges(c, [](uint32_t, uint32_t) { return 3; }, 1);
  const host::Mesh r = host::grid_split(c, 3, 1);
  CHECK(u.triangles == r.triangles);
  CHECK(u.positions == r.positions);
}

TEST_CASE("grid split zigzags thin faces: boundary points only, N - 2 triangles, conforming, every edge short",
          "[uts_grid]") {
  // Two slivers (a 6 x 0.5 strip cut along its diagonal) beside a 6 x 6 right triangle on the
  // strip's long side y = 0.5, each edge in ceil(length) segments. The slivers' grids would be
  // n_f = 7 x 7 (less their merged rows) across a width of 0.5; zigzagged, each is its boundary
  // polygon's N - 2 triangles, every diagonal <= 1; the big face keeps its grid.
  host::CoarseMesh c;
  c.mesh.positions = {{0, 0, 0}, {6, 0, 0}, {6, 0.5, 0}, {0, 0.5, 0}, {0, 6.5, 0}};
  c.mesh.triangles = {{0, 1, 2}, {0, 2, 3}, {3, 2, 4}};
  c.normals.assign(5, glm::dvec3(0, 0, 1));
  const auto n_of = [&](uint32_t a, uint32_t b) {
    return int(std::ceil(glm::length(c.mesh.positions[a] - c.mesh.positions[b]) - 1e-9));
  };
  std::vector<std::size_t> ft, ft0;
  std::size_t zz = 99, zz0 = 99;
  const host::Mesh g = host::grid_split_edges(c, n_of, 2, &ft, 1.0, &zz);
  const host::Mesh g0 = host::grid_split_edges(c, n_of, 2, &ft0, 0.0, &zz0);
  CHECK(zz == 2);
  CHECK(zz0 == 0);
  // Sliver (0, 1, 2): edges 6, 1, 7 segments -> 14 boundary points, 12 triangles; (0, 2, 3): 7,
  // 6, 1 -> 12. The big face (3, 2, 4): legs 6, hypotenuse 9: its grid, the same in both.
  REQUIRE(ft.size() == 4);
  CHECK(ft[1] - ft[0] == 12);
  CHECK(ft[2] - ft[1] == 12);
  CHECK(ft[3] - ft[2] == ft0[3] - ft0[2]);
  CHECK(ft0[2] - ft0[0] > 2 * 24);  // the slivers' grids: more
  // No inner point for the slivers: the grid's points less their (7-1)(7-2)/2 each.
  CHECK(g.positions.size() + 2 * 15 == g0.positions.size());
  double area = 0;
  std::map<std::pair<uint32_t, uint32_t>, int> directed;
  for (std::size_t t = 0; t < ft[2]; ++t) {
    const auto& T = g.triangles[t];
    const glm::dvec3 cr = glm::cross(g.positions[T[1]] - g.positions[T[0]], g.positions[T[2]] - g.positions[T[0]]);
    CHECK(cr.z > 1e-9);  // the parent's winding, none degenerate
    area += 0.5 * cr.z;
    for (int k = 0; k < 3; ++k) CHECK(glm::length(g.positions[T[k]] - g.positions[T[(k + 1) % 3]]) <= 1.0 + 1e-9);
  }
  CHECK(area == Approx(3.0).epsilon(1e-12));
  for (const auto& T : g.triangles)
    for (int k = 0; k < 3; ++k) ++directed[{T[k], T[(k + 1) % 3]}];
  // Conforming: every edge used once each way inside; the border is the outline's segments
  // (6 + 1 on the strip, 6 + 1 on the left, 9 on the hypotenuse).
  int border = 0;
  for (const auto& [e, cnt] : directed) {
    CHECK(cnt == 1);
    border += directed.count({e.second, e.first}) == 0;
  }
  CHECK(border == 6 + 1 + 1 + 6 + 9);
  // A face whose zigzag would have a diagonal over the bound keeps its grid: all of them at 0.4.
  std::size_t none = 99;
  const host::Mesh h = host::grid_split_edges(c, n_of, 1, nullptr, 0.4, &none);
  CHECK(none == 0);
  CHECK(h.triangles == g0.triangles);
}

TEST_CASE("grid split zigzags a sliver wider than L_max in bands along an inner ray", "[uts_grid]") {
  // A right triangle with legs 12 and 1.6: edges of 12, 13 and 2 segments (ceil of their length),
  // so m = 2 bands from the corner at (12, 0) to the short leg's midpoint; the inner ray's points
  // <= 0.5 apart. Every edge <= 1 with L_max = 1 (a grid would be 13^2 less its merged rows).
  host::CoarseMesh c;
  c.mesh.positions = {{0, 0, 0}, {12, 0, 0}, {0, 1.6, 0}};
  c.mesh.triangles = {{0, 1, 2}};
  c.normals.assign(3, glm::dvec3(0, 0, 1));
  const auto n_of = [&](uint32_t a, uint32_t b) {
    return int(std::ceil(glm::length(c.mesh.positions[a] - c.mesh.positions[b]) - 1e-9));
  };
  std::size_t zz = 0, zz0 = 0;
  const host::Mesh g = host::grid_split_edges(c, n_of, 1, nullptr, 1.0, &zz);
  const host::Mesh g0 = host::grid_split_edges(c, n_of, 1, nullptr, 0.0, &zz0);
  CHECK(zz == 1);
  CHECK(zz0 == 0);
  CHECK(2 * g.triangles.size() < g0.triangles.size());
  // 3 corners, 11 + 12 + 1 edge points, and the inner ray's: ceil(2 x 12.03) - 1 = 24
  CHECK(g.positions.size() == 3 + 24 + 24);
  double area = 0;
  std::map<std::pair<uint32_t, uint32_t>, int> directed;
  for (const auto& T : g.triangles) {
    const glm::dvec3 cr = glm::cross(g.positions[T[1]] - g.positions[T[0]], g.positions[T[2]] - g.positions[T[0]]);
    CHECK(cr.z > 1e-9);
    area += 0.5 * cr.z;
    for (int k = 0; k < 3; ++k) {
      CHECK(glm::length(g.positions[T[k]] - g.positions[T[(k + 1) % 3]]) <= 1.0 + 1e-9);
      ++directed[{T[k], T[(k + 1) % 3]}];
    }
  }
  CHECK(area == Approx(9.6).epsilon(1e-12));
  int border = 0;
  for (const auto& [e, cnt] : directed) {
    CHECK(cnt == 1);
    border += directed.count({e.second, e.first}) == 0;
  }
  CHECK(border == 12 + 13 + 2);
  CHECK(g.triangles.size() == std::size_t(border + 2 * 24 - 2));  // a triangulation of 51 points, 24 inside
}

TEST_CASE("grid split zigzags: watertight on a sphere with mixed segments per edge", "[uts_grid]") {
  // Segments per edge from a hash of its ends (1..9): many faces are thin in segments, and with a
  // generous bound every one of them that can zigzags. Closed and consistently wound either way.
  const host::Mesh ico = icosphere(2);
  host::CoarseMesh c;
  c.mesh = ico;
  c.normals.assign(ico.positions.begin(), ico.positions.end());
  const auto n_of = [](uint32_t a, uint32_t b) { return 1 + int((a * 7919u + b * 104729u) % 9u); };
  std::size_t zz = 0;
  const host::Mesh g = host::grid_split_edges(c, n_of, 2, nullptr, 10.0, &zz);
  CHECK(zz > 10);
  CHECK(closed_and_oriented(g));
  for (const auto& t : g.triangles) CHECK((t[0] != t[1] && t[1] != t[2] && t[2] != t[0]));
}

TEST_CASE("flip_long_edges: a long edge goes to the quad's short diagonal, never onto a bad one", "[uts_grid]") {
  // Two triangles over the long diagonal (0, 2) of a 1 x 0.4 rhombus-like quad: the other
  // diagonal (1, 3) is short.
  host::Mesh m;
  m.positions = {{-1, 0, 0}, {0, -0.4, 0}, {1, 0, 0}, {0, 0.4, 0}};
  m.triangles = {{0, 1, 2}, {2, 3, 0}};
  CHECK(host::flip_long_edges(m, 1.2) == 1);
  CHECK(host::longest_edge(m) <= 1.2);
  CHECK(host::surface_area(m) == Approx(0.8));
  for (const auto& t : m.triangles)  // still facing +z
    CHECK(glm::cross(m.positions[t[1]] - m.positions[t[0]], m.positions[t[2]] - m.positions[t[0]]).z > 0);
  // A non-convex quad: the short diagonal would fold the pair over, so nothing flips.
  host::Mesh f;
  f.positions = {{-1, 0, 0}, {0.9, -0.4, 0}, {0.5, 0, 0}, {0.9, 0.4, 0}};
  f.triangles = {{0, 1, 2}, {2, 3, 0}};
  CHECK(host::flip_long_edges(f, 1.2) == 0);
  CHECK(f.triangles == host::Triangles{{0, 1, 2}, {2, 3, 0}});
}

TEST_CASE("build_uts: near-equilateral, every edge <= L_max, close to eq. (19)", "[uts_grid]") {
  host::Mesh m = icosphere(4);  // 320 faces
  const double l_max = 0.02;
  host::UtsBuildReport rep;
  host::UtsBuildOptions opt;
  opt.near_equilateral = true;
  host::build_uts(m, l_max, opt, &rep);
  CHECK(rep.method == "remesh+grid");
  CHECK(rep.grid_n >= 2);
  CHECK(host::longest_edge(m) <= l_max);
  CHECK(closed_and_oriented(m));
  const double eq19 = 4.0 * M_PI / (std::sqrt(3.0) / 4.0 * l_max * l_max);
  const double ratio = double(m.triangles.size()) / eq19;
  std::printf("icosphere UTS: n %d, coarse %zu, grid %zu, split +%zu, %zu triangles = %.3f x eq. 19\n", rep.grid_n,
              rep.coarse_triangles, rep.grid_triangles, rep.split_triangles, m.triangles.size(), ratio);
  CHECK(ratio < 1.5);
  // Edge refinement of the same input sends more.
  host::Mesh r = icosphere(4);
  host::UtsBuildOptions ref = opt;
  ref.near_equilateral = false;
  host::build_uts(r, l_max, ref, nullptr);
  CHECK(r.triangles.size() > m.triangles.size());
  // And both describe the same sphere.
  const host::SurfaceDistance d = host::sampled_distance(m, r, 2000);
  CHECK(d.max() < 0.25 * l_max);
}

TEST_CASE("build_uts: non-manifold input is split into sheets; degenerate faces fall back to edge refinement",
          "[uts_grid]") {
  host::Mesh m;  // three triangles on one edge: orient_polygon_soup gives each its own copy of it
  m.positions = {{0, 0, 0}, {1, 0, 0}, {0.5, 1, 0}, {0.5, -1, 0}, {0.5, 0, 1}};
  m.triangles = {{0, 1, 2}, {1, 0, 3}, {0, 1, 4}};
  host::UtsBuildReport rep;
  host::UtsBuildOptions grid;
  grid.near_equilateral = true;
  host::build_uts(m, 0.1, grid, &rep);
  CHECK(rep.method == "remesh+grid");
  CHECK(host::longest_edge(m) <= 0.1);
  CHECK(host::surface_area(m) == Approx(1.5).epsilon(1e-3));  // three flat triangles of area 0.5, flat still
  host::Mesh d;  // a face with three collinear corners beside a good one
  d.positions = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}, {1, 1, 0}};
  d.triangles = {{0, 1, 3}, {0, 2, 1}};
  host::build_uts(d, 0.1, grid, &rep);
  CHECK(rep.method == "refine");
  CHECK(rep.fallback_reason.find("degenerate") != std::string::npos);
  CHECK(host::longest_edge(d) <= 0.1);
}

TEST_CASE("ClosestPoints: the triangle and barycentric coordinates of the closest point", "[uts_grid]") {
  host::Mesh m;  // two triangles of the unit square in z = 0, the second listed from another corner
  m.positions = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
  m.triangles = {{0, 1, 2}, {2, 3, 0}};
  const host::ClosestPoints cp(m);
  // Above the first triangle: its foot (0.75, 0.25) is 0.25 (0,0,0) + 0.5 (1,0,0) + 0.25 (1,1,0).
  auto [t, w] = cp.closest({0.75, 0.25, 0.3});
  CHECK(t == 0);
  CHECK(w[0] == Approx(0.25));
  CHECK(w[1] == Approx(0.5));
  CHECK(w[2] == Approx(0.25));
  // Outside the square, left of it: the foot is the edge point (0, 0.5, 0) of the second
  // triangle, 0.5 (0,1,0) + 0.5 (0,0,0) in that triangle's order (2, 3, 0).
  std::tie(t, w) = cp.closest({-2.0, 0.5, -1.0});
  CHECK(t == 1);
  CHECK(w[0] == Approx(0.0).margin(1e-12));
  CHECK(w[1] == Approx(0.5));
  CHECK(w[2] == Approx(0.5));
}

TEST_CASE("build_uts: local levels remesh the faces over dense input finer, conforming, eq. (1) kept", "[uts_grid]") {
  // A unit sphere and, as a second component, a sphere of radius 0.06 with input edges of about
  // 0.015: at L_max 0.02 and n = 8 the coarse length L_c = 0.136 is larger than the small sphere,
  // so its coarse faces are over input edges far shorter than their target and go finer.
  const double l_max = 0.02;
  host::Mesh ref = two_spheres();
  host::build_uts(ref, l_max, host::UtsBuildOptions{}, nullptr);
  auto grid = [&](int levels, host::UtsBuildReport& rep) {
    host::Mesh m = two_spheres();
    host::UtsBuildOptions opt;
    opt.near_equilateral = true;
    opt.grid_n = 8;  // L_c = 0.85 * 8 * L_max = 0.136
    opt.max_levels = levels;
    opt.keep_rings = 0;  // the levels alone (the kept input triangles: the next test)
    host::build_uts(m, l_max, opt, &rep);
    CHECK(rep.method == "remesh+grid");
    CHECK(host::longest_edge(m) <= l_max);
    CHECK(closed_and_oriented(m));  // level borders stay conforming
    return host::sampled_distance(m, ref, 4000);
  };
  host::UtsBuildReport flat_rep, lev_rep;
  const host::SurfaceDistance without = grid(0, flat_rep), with = grid(3, lev_rep);
  // Printed, not asserted: the levels do not yet bring the small sphere back (docs/stream.md,
  // "Local levels": 5.7 L_max with them, 3.4 without), which is why they are opt-in.
  std::printf("small sphere: without levels max %.3f L_max; with %d levels (%zu of %zu coarse faces finer) %.3f L_max\n",
              without.max() / l_max, lev_rep.levels, lev_rep.refined_coarse_triangles, lev_rep.coarse_triangles,
              with.max() / l_max);
  CHECK(flat_rep.refined_coarse_triangles == 0);
  CHECK(flat_rep.levels == 0);
  CHECK(lev_rep.refined_coarse_triangles > 0);
  CHECK(lev_rep.levels >= 1);
  CHECK(lev_rep.levels <= 3);
  // Only the small sphere's neighbourhood went finer: far fewer than half of the coarse faces.
  CHECK(lev_rep.refined_coarse_triangles * 4 < lev_rep.coarse_triangles);
}

TEST_CASE("build_uts: input vertices the coarse mesh misses keep their triangles, and the small sphere comes back",
          "[uts_grid]") {
  // The small sphere of two_spheres() is smaller than the coarse length L_c = 0.136: the coarse
  // remeshing collapses it and the grid there lies 3.4 L_max from the input (the levels test).
  const double l_max = 0.02;
  host::Mesh ref = two_spheres();
  host::build_uts(ref, l_max, host::UtsBuildOptions{}, nullptr);
  const host::Mesh input = two_spheres();
  auto grid = [&](int rings, host::UtsBuildReport& rep) {
    host::Mesh m = input;
    host::UtsBuildOptions opt;
    opt.near_equilateral = true;
    opt.grid_n = 8;
    opt.keep_rings = rings;
    host::build_uts(m, l_max, opt, &rep);
    CHECK(rep.method == "remesh+grid");
    CHECK(host::longest_edge(m) <= l_max);
    CHECK(closed_and_oriented(m));  // the border between kept and remeshed faces conforms
    return std::make_pair(m, host::sampled_distance(m, ref, 4000));
  };
  host::UtsBuildReport off, on;
  const auto [m_off, d_off] = grid(0, off);
  const auto [m_on, d_on] = grid(2, on);
  std::printf("small sphere: %zu far input vertices, %zu input triangles kept, %zu far after; distance to the "
              "refinement %.3f L_max (%.3f without), %zu triangles (%zu without)\n",
              on.far_input_vertices, on.kept_input_triangles, on.far_input_vertices_after, d_on.max() / l_max,
              d_off.max() / l_max, m_on.triangles.size(), m_off.triangles.size());
  CHECK(off.far_input_vertices == 0);  // not checked with 0 rings
  CHECK(off.kept_input_triangles == 0);
  CHECK(d_off.max() > l_max);  // the collapse this is about
  // Every vertex of the small sphere is far from the collapsed grid; the big sphere's are not.
  const std::size_t small_vertices = input.positions.size() / 2;
  CHECK(on.far_input_vertices > small_vertices / 2);
  CHECK(on.far_input_vertices <= small_vertices + small_vertices / 10);
  CHECK(on.kept_input_triangles > input.triangles.size() / 4);  // most of the small sphere's triangles
  CHECK(on.kept_input_triangles < input.triangles.size() / 2 + input.triangles.size() / 10);
  CHECK(on.far_input_vertices_after == 0);
  CHECK(d_on.max() < 0.25 * l_max);
  // A kept input triangle (edges about 0.015 < L_max) takes its own n per edge (1 here), not the
  // uniform 8: the small sphere's kept triangles and the coarse faces beside them (8 x 8 grids)
  // cost a few triangles per kept one (measured: 7,892 more for 1,583 kept), not 64.
  CHECK(m_on.triangles.size() < m_off.triangles.size() + 8 * on.kept_input_triangles);
}

TEST_CASE("far_input_vertices: the input vertices farther than tol from the grid, by exact distance", "[uts_grid]") {
  host::CoarseMesh c;  // the unit square in z = 0, flat (no normals)
  c.mesh.positions = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
  c.mesh.triangles = {{0, 1, 2}, {2, 3, 0}};
  c.normals.assign(4, glm::dvec3(0.0));
  std::vector<std::size_t> ft;
  const host::Mesh g = host::grid_split(c, 4, 1, &ft);
  REQUIRE(ft == std::vector<std::size_t>{0, 16, 32});
  host::Mesh in;  // on the square, 0.04 above it, 0.15 above it, beside it (0.3 out), unused
  in.positions = {{0.2, 0.3, 0}, {0.9, 0.1, 0.04}, {0.5, 0.8, 0.15}, {1.3, 0.5, 0}, {0.5, 0.5, 9}};
  in.triangles = {{0, 1, 2}, {0, 2, 3}};
  CHECK(host::far_input_vertices(in, c, g, ft, 0.1) == std::vector<uint32_t>{2, 3});
  CHECK(host::far_input_vertices(in, c, g, ft, 0.2) == std::vector<uint32_t>{3});
  CHECK(host::far_input_vertices(in, c, g, ft, 0.31).empty());
  // Only grid triangles count: with the second face's grid taken away, (0.2, 0.3) (in face 1)
  // is 0.1/sqrt(2) from face 0's grid and (0.5, 0.8) farther.
  host::Mesh half = g;
  half.triangles.resize(16);
  const std::vector<std::size_t> ft_half = {0, 16, 16};
  CHECK(host::far_input_vertices(in, c, half, ft_half, 0.05) == std::vector<uint32_t>{0, 2, 3});
}

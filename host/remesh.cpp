// CGAL, in this translation unit only (header-only and slow to compile): isotropic remeshing and
// the sampled surface distance. See host/remesh.hpp.
#include "host/remesh.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <random>
#include <utility>

#include <glm/geometric.hpp>

#include <CGAL/AABB_face_graph_triangle_primitive.h>
#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/detect_features.h>
#include <CGAL/Polygon_mesh_processing/orient_polygon_soup.h>
#include <CGAL/Polygon_mesh_processing/polygon_soup_to_polygon_mesh.h>
#include <CGAL/Polygon_mesh_processing/remesh.h>
#include <CGAL/Polygon_mesh_processing/shape_predicates.h>
#include <CGAL/Surface_mesh.h>

namespace ptp::host {
namespace {

namespace PMP = CGAL::Polygon_mesh_processing;
using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point = K::Point_3;
using SM = CGAL::Surface_mesh<Point>;
using Primitive = CGAL::AABB_face_graph_triangle_primitive<SM>;
using Tree = CGAL::AABB_tree<CGAL::AABB_traits<K, Primitive>>;

glm::dvec3 g(const Point& p) { return {p.x(), p.y(), p.z()}; }

// The surface mesh of `m`; false when the triangles do not form a polygon mesh.
bool to_surface_mesh(const Mesh& m, SM& sm) {
  std::vector<Point> pts;
  pts.reserve(m.positions.size());
  for (const auto& p : m.positions) pts.emplace_back(p.x, p.y, p.z);
  std::vector<std::array<std::size_t, 3>> polys;
  polys.reserve(m.triangles.size());
  for (const auto& t : m.triangles) polys.push_back({t[0], t[1], t[2]});
  if (!PMP::is_polygon_soup_a_polygon_mesh(polys)) {
    // Non-manifold edges and vertices get their own copies of the points (so they become
    // boundaries, kept by the remeshing) and faces are turned to one orientation per component.
    PMP::orient_polygon_soup(pts, polys);
    if (!PMP::is_polygon_soup_a_polygon_mesh(polys)) return false;
  }
  PMP::polygon_soup_to_polygon_mesh(pts, polys, sm);
  return true;
}

uint64_t key(uint32_t a, uint32_t b) { return a < b ? (uint64_t(a) << 32) | b : (uint64_t(b) << 32) | a; }

// Tangential spring relaxation towards the mean edge length of each refinement level (CGAL's own
// relaxation equalises areas, which leaves the longest edges about 1.3 times the mean; the grid's
// n is set by the longest). Vertices on constrained edges and between levels stay; the final
// closest-point query puts the others back on the input.
template <class ECM, class LevelMap, class KeepMap>
void equalise_edges(SM& sm, const ECM& ecm, const LevelMap& level, const KeepMap& keep, int iterations) {
  const std::size_t nv = sm.number_of_vertices();
  std::vector<char> fixed(nv, 0);
  for (SM::Face_index f : sm.faces())
    if (keep[f])
      for (SM::Vertex_index v : sm.vertices_around_face(sm.halfedge(f))) fixed[v.idx()] = 1;
  std::vector<std::pair<uint32_t, uint32_t>> edges;
  std::vector<int> edge_level;
  int levels = 1;
  for (SM::Edge_index e : sm.edges()) {
    const uint32_t a = uint32_t(sm.vertex(e, 0).idx()), b = uint32_t(sm.vertex(e, 1).idx());
    edges.emplace_back(a, b);
    const SM::Halfedge_index h = sm.halfedge(e), o = sm.opposite(h);
    const int la = sm.is_border(h) ? -1 : level[sm.face(h)], lb = sm.is_border(o) ? -1 : level[sm.face(o)];
    edge_level.push_back(std::max(la, lb));
    levels = std::max(levels, edge_level.back() + 1);
    if (ecm[e] || sm.is_border(e) || la != lb) fixed[a] = fixed[b] = 1;
  }
  std::vector<glm::dvec3> p(nv), f(nv), n(nv);
  std::vector<int> deg(nv, 0);
  for (SM::Vertex_index v : sm.vertices()) p[v.idx()] = g(sm.point(v));
  for (const auto& e : edges) ++deg[e.first], ++deg[e.second];
  std::vector<double> mean(static_cast<std::size_t>(levels)), count(static_cast<std::size_t>(levels));
  for (int it = 0; it < iterations; ++it) {
    std::fill(mean.begin(), mean.end(), 0.0);
    std::fill(count.begin(), count.end(), 0.0);
    for (std::size_t i = 0; i < edges.size(); ++i) {
      mean[std::size_t(edge_level[i])] += glm::length(p[edges[i].second] - p[edges[i].first]);
      count[std::size_t(edge_level[i])] += 1;
    }
    for (int l = 0; l < levels; ++l) mean[std::size_t(l)] /= std::max(1.0, count[std::size_t(l)]);
    std::fill(f.begin(), f.end(), glm::dvec3(0.0));
    std::fill(n.begin(), n.end(), glm::dvec3(0.0));
    for (SM::Face_index fi : sm.faces()) {
      auto h = sm.halfedge(fi);
      const uint32_t a = sm.source(h).idx(), b = sm.target(h).idx(), c = sm.target(sm.next(h)).idx();
      const glm::dvec3 fn = glm::cross(p[b] - p[a], p[c] - p[a]);
      n[a] += fn, n[b] += fn, n[c] += fn;
    }
    for (std::size_t i = 0; i < edges.size(); ++i) {
      const auto& e = edges[i];
      const glm::dvec3 d = p[e.second] - p[e.first];
      const double l = glm::length(d);
      if (!(l > 0)) continue;
      // pulls a long edge together, pushes a short one apart
      const glm::dvec3 s = (l - mean[std::size_t(edge_level[i])]) / l * d;
      f[e.first] += s;
      f[e.second] -= s;
    }
    for (std::size_t v = 0; v < nv; ++v) {
      if (fixed[v] || deg[v] == 0) continue;
      const double nl = glm::length(n[v]);
      if (!(nl > 0)) continue;
      const glm::dvec3 nn = n[v] / nl;
      glm::dvec3 d = 0.5 * f[v] / double(deg[v]);
      d -= glm::dot(d, nn) * nn;
      p[v] += d;
    }
  }
  for (SM::Vertex_index v : sm.vertices()) sm.point(v) = Point(p[v.idx()].x, p[v.idx()].y, p[v.idx()].z);
}

// Barycentric coordinates of q (a point of the triangle's plane) in triangle (pa, pb, pc).
std::array<double, 3> barycentric(const glm::dvec3& pa, const glm::dvec3& pb, const glm::dvec3& pc, const glm::dvec3& q) {
  const glm::dvec3 n = glm::cross(pb - pa, pc - pa);
  const double nn = glm::dot(n, n);
  if (!(nn > 0)) return {1.0 / 3, 1.0 / 3, 1.0 / 3};
  const double wb = glm::dot(glm::cross(q - pa, pc - pa), n) / nn, wc = glm::dot(glm::cross(pb - pa, q - pa), n) / nn;
  return {1.0 - wb - wc, wb, wc};
}

// Projects remeshed vertices onto the input surface (CGAL's default projects a refinement pass
// onto the coarse patch it starts from, which has lost what the pass is to bring back).
struct OntoInput {
  const Tree* tree;
  const SM* sm;
  Point operator()(SM::Vertex_index v) const { return tree->closest_point(sm->point(v)); }
};

}  // namespace

bool remesh_isotropic(const Mesh& in, const RemeshOptions& opt, CoarseMesh& out, std::string& why) {
  SM sm;
  if (!to_surface_mesh(in, sm)) {
    why = "not a polygon mesh (non-manifold or inconsistently oriented)";
    return false;
  }
  for (SM::Face_index f : sm.faces())
    if (PMP::is_degenerate_triangle_face(f, sm)) {
      why = "degenerate faces";
      return false;
    }
  // Which input vertex each mesh vertex is: faces keep the soup's order, and a corner is found
  // in its input triangle by position (orient_polygon_soup may copy points and turn faces).
  std::vector<uint32_t> orig(sm.number_of_vertices(), UINT32_MAX);
  {
    std::size_t f = 0;
    for (SM::Face_index fi : sm.faces()) {
      if (fi.idx() != f || f >= in.triangles.size()) {
        why = "CGAL renumbered the input";
        return false;
      }
      const auto& u = in.triangles[f++];
      for (SM::Vertex_index v : sm.vertices_around_face(sm.halfedge(fi))) {
        const glm::dvec3 p = g(sm.point(v));
        for (int k = 0; k < 3; ++k)
          if (in.positions[u[k]] == p) orig[v.idx()] = u[k];
        if (orig[v.idx()] == UINT32_MAX) {
          why = "CGAL renumbered the input";
          return false;
        }
      }
    }
  }
  // Normals of the input surface, to be read off at the remeshed vertices.
  const SM ref = sm;
  std::vector<glm::dvec3> ref_n(ref.number_of_vertices(), glm::dvec3(0.0));
  for (SM::Face_index f : ref.faces()) {
    auto h = ref.halfedge(f);
    const SM::Vertex_index a = ref.source(h), b = ref.target(h), c = ref.target(ref.next(h));
    const glm::dvec3 n = glm::cross(g(ref.point(b)) - g(ref.point(a)), g(ref.point(c)) - g(ref.point(a)));
    for (SM::Vertex_index v : {a, b, c}) ref_n[v.idx()] += n;
  }
  try {
    auto ecm = sm.add_property_map<SM::Edge_index, bool>("e:crease", false).first;
    PMP::detect_sharp_edges(sm, opt.crease_deg, ecm);
    auto keep = sm.add_property_map<SM::Face_index, bool>("f:keep", false).first;
    std::vector<SM::Face_index> patch;
    for (SM::Face_index f : sm.faces()) {
      keep[f] = f.idx() < opt.keep_faces.size() && opt.keep_faces[f.idx()];
      if (!keep[f]) patch.push_back(f);
    }
    auto kept = [&](SM::Halfedge_index h) { return !sm.is_border(h) && keep[sm.face(h)]; };
    std::vector<SM::Edge_index> constrained;
    for (SM::Edge_index e : sm.edges()) {
      if (sm.is_border(e)) ecm[e] = true;
      // the kept faces' own edges stay as they are
      if (ecm[e] && !(kept(sm.halfedge(e)) && kept(sm.opposite(sm.halfedge(e))))) constrained.push_back(e);
    }
    // Long constrained edges first (CGAL's own advice), then the remeshing proper.
    PMP::split_long_edges(constrained, opt.target * 4.0 / 3.0, sm, CGAL::parameters::edge_is_constrained_map(ecm));
    // Constrained polylines are split but never collapsed: the coarse mesh keeps every vertex of
    // the input's creases and boundaries, as the edge refinement does (collapsing along them cut
    // the corners of the bunny's jagged hole rims, 2.4 L_max from the refined surface).
    PMP::isotropic_remeshing(patch, opt.target, sm,
                             CGAL::parameters::number_of_iterations(opt.iterations)
                                 .edge_is_constrained_map(ecm)
                                 .collapse_constraints(false));
    sm.collect_garbage();
    auto level = sm.add_property_map<SM::Face_index, int>("f:level", 0).first;
    equalise_edges(sm, ecm, level, keep, opt.relax_iterations);
    Tree tree(ref.faces().begin(), ref.faces().end(), ref);
    tree.accelerate_distance_queries();
    out = CoarseMesh{};
    auto extract = [&] {
      out.mesh.positions.assign(sm.number_of_vertices(), glm::dvec3(0.0));
      out.normals.assign(sm.number_of_vertices(), glm::dvec3(0.0));
      out.foot_triangle.assign(sm.number_of_vertices(), 0);
      out.foot_bary.assign(sm.number_of_vertices(), {});
      for (SM::Vertex_index v : sm.vertices()) {
        const Point p = sm.point(v);
        out.mesh.positions[v.idx()] = g(p);
        const auto hit = tree.closest_point_and_primitive(p);
        auto h = ref.halfedge(hit.second);
        const SM::Vertex_index a = ref.source(h), b = ref.target(h), c = ref.target(ref.next(h));
        // Barycentric coordinates of the closest point in its input triangle.
        const auto w = barycentric(g(ref.point(a)), g(ref.point(b)), g(ref.point(c)), g(hit.first));
        out.foot_triangle[v.idx()] = uint32_t(hit.second.idx());
        // In the input triangle's own vertex order (its first halfedge may start at any corner).
        const auto& it = in.triangles[hit.second.idx()];
        for (int k = 0; k < 3; ++k)
          out.foot_bary[v.idx()][k] = it[k] == orig[a.idx()] ? w[0] : it[k] == orig[b.idx()] ? w[1] : w[2];
        glm::dvec3 vn = w[0] * glm::normalize(ref_n[a.idx()]) + w[1] * glm::normalize(ref_n[b.idx()]) +
                        w[2] * glm::normalize(ref_n[c.idx()]);
        const double l = glm::length(vn);
        out.normals[v.idx()] = l > 0 ? vn / l : glm::dvec3(0.0);
      }
      out.mesh.triangles.clear();
      out.mesh.triangles.reserve(sm.number_of_faces());
      out.face_level.clear();
      out.kept_faces = 0;
      out.face_kept.clear();
      for (SM::Face_index f : sm.faces()) {
        out.kept_faces += keep[f];
        out.face_kept.push_back(keep[f]);
        auto h = sm.halfedge(f);
        out.mesh.triangles.push_back({uint32_t(sm.source(h).idx()), uint32_t(sm.target(h).idx()),
                                      uint32_t(sm.target(sm.next(h)).idx())});
        out.face_level.push_back(uint8_t(level[f]));
      }
      out.crease_edges.clear();
      for (SM::Edge_index e : sm.edges())
        if (ecm[e] || sm.is_border(e))
          out.crease_edges.push_back(key(uint32_t(sm.vertex(e, 0).idx()), uint32_t(sm.vertex(e, 1).idx())));
      std::sort(out.crease_edges.begin(), out.crease_edges.end());
    };
    extract();
    for (int round = 0; round < opt.max_levels && opt.refine_where; ++round) {
      const std::vector<char> flag = opt.refine_where(out);
      // The flagged faces and every face touching them go up one level.
      std::vector<char> vflag(sm.number_of_vertices(), 0);
      for (std::size_t f = 0; f < flag.size() && f < out.mesh.triangles.size(); ++f)
        if (flag[f])
          for (uint32_t v : out.mesh.triangles[f]) vflag[v] = 1;
      std::vector<char> changed(std::size_t(opt.max_levels) + 1, 0);
      for (SM::Face_index f : sm.faces()) {
        bool touch = false;
        for (SM::Vertex_index v : sm.vertices_around_face(sm.halfedge(f))) touch = touch || vflag[v.idx()];
        if (touch && level[f] < opt.max_levels) changed[std::size_t(++level[f])] = 1;
      }
      bool any = false;
      const OntoInput onto{&tree, &sm};
      for (int l = 1; l <= opt.max_levels; ++l) {
        if (!changed[std::size_t(l)]) continue;
        any = true;
        std::vector<SM::Face_index> faces;
        for (SM::Face_index f : sm.faces())
          if (level[f] == l && !keep[f]) faces.push_back(f);
        PMP::isotropic_remeshing(faces, opt.target / double(1 << l), sm,
                                 CGAL::parameters::number_of_iterations(opt.iterations)
                                     .edge_is_constrained_map(ecm)
                                     .collapse_constraints(false)
                                     .face_patch_map(level)
                                     .projection_functor(onto));
        sm.collect_garbage();
      }
      if (!any) break;
      equalise_edges(sm, ecm, level, keep, opt.relax_iterations);
      extract();
    }
  } catch (const std::exception& e) {
    why = std::string("CGAL failed: ") + e.what();
    return false;
  }
  if (out.mesh.triangles.empty()) {
    why = "remeshing left no triangles";
    return false;
  }
  return true;
}

struct ClosestPoints::Impl {
  SM sm;
  std::unique_ptr<Tree> tree;
};

ClosestPoints::ClosestPoints(const Mesh& m) : impl_(new Impl) {
  // A triangle soup: face i is triangle i, its corners in the triangle's order.
  for (const auto& t : m.triangles) {
    SM::Vertex_index v[3];
    for (int k = 0; k < 3; ++k) {
      const glm::dvec3& p = m.positions[t[k]];
      v[k] = impl_->sm.add_vertex(Point(p.x, p.y, p.z));
    }
    impl_->sm.add_face(v[0], v[1], v[2]);
  }
  impl_->tree.reset(new Tree(impl_->sm.faces().begin(), impl_->sm.faces().end(), impl_->sm));
  impl_->tree->accelerate_distance_queries();
  // CGAL builds the tree and its search structure on the first query: once here, so that the
  // queries from several threads only read.
  if (!m.triangles.empty()) impl_->tree->closest_point(Point(0, 0, 0));
}

ClosestPoints::~ClosestPoints() = default;

std::pair<uint32_t, std::array<double, 3>> ClosestPoints::closest(const glm::dvec3& q) const {
  const auto hit = impl_->tree->closest_point_and_primitive(Point(q.x, q.y, q.z));
  const SM& sm = impl_->sm;
  const uint32_t f = uint32_t(hit.second.idx());
  const uint32_t b = 3 * f;  // the soup's vertices of face f
  return {f, barycentric(g(sm.point(SM::Vertex_index(b))), g(sm.point(SM::Vertex_index(b + 1))),
                         g(sm.point(SM::Vertex_index(b + 2))), g(hit.first))};
}

SurfaceDistance sampled_distance(const Mesh& a, const Mesh& b, std::size_t samples) {
  auto one_way = [samples](const Mesh& from, const Mesh& to, double& mx, double& mean, double& p999) {
    SM sm;
    std::vector<Point> pts;
    for (const auto& p : to.positions) pts.emplace_back(p.x, p.y, p.z);
    std::vector<std::array<std::size_t, 3>> polys;
    for (const auto& t : to.triangles) polys.push_back({t[0], t[1], t[2]});
    // A triangle soup (no connectivity needed): every triangle its own face.
    for (const auto& t : polys) {
      const SM::Vertex_index v0 = sm.add_vertex(pts[t[0]]), v1 = sm.add_vertex(pts[t[1]]), v2 = sm.add_vertex(pts[t[2]]);
      sm.add_face(v0, v1, v2);
    }
    Tree tree(sm.faces().begin(), sm.faces().end(), sm);
    tree.accelerate_distance_queries();
    std::vector<double> cdf(from.triangles.size());
    double acc = 0;
    for (std::size_t i = 0; i < from.triangles.size(); ++i) {
      const auto& t = from.triangles[i];
      acc += glm::length(glm::cross(from.positions[t[1]] - from.positions[t[0]], from.positions[t[2]] - from.positions[t[0]]));
      cdf[i] = acc;
    }
    std::mt19937_64 rng(12345);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    mx = 0;
    mean = 0;
    std::vector<double> all;
    all.reserve(samples);
    for (std::size_t s = 0; s < samples; ++s) {
      const std::size_t i = std::size_t(std::lower_bound(cdf.begin(), cdf.end(), u(rng) * acc) - cdf.begin());
      const auto& t = from.triangles[std::min(i, cdf.size() - 1)];
      double r1 = std::sqrt(u(rng)), r2 = u(rng);
      const glm::dvec3 p = (1 - r1) * from.positions[t[0]] + r1 * (1 - r2) * from.positions[t[1]] +
                           r1 * r2 * from.positions[t[2]];
      const double d = std::sqrt(tree.squared_distance(Point(p.x, p.y, p.z)));
      mx = std::max(mx, d);
      mean += d;
      all.push_back(d);
    }
    p999 = 0;
    if (!all.empty()) {
      const std::size_t k = std::min(all.size() - 1, std::size_t(0.999 * double(all.size())));
      std::nth_element(all.begin(), all.begin() + std::ptrdiff_t(k), all.end());
      p999 = all[k];
    }
    mean /= double(std::max<std::size_t>(samples, 1));
  };
  SurfaceDistance d;
  one_way(a, b, d.a_to_b_max, d.a_to_b_mean, d.a_to_b_p999);
  one_way(b, a, d.b_to_a_max, d.b_to_a_mean, d.b_to_a_p999);
  return d;
}

}  // namespace ptp::host

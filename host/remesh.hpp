#pragma once
// The one translation unit that uses CGAL (it compiles slowly): isotropic remeshing of an input
// mesh at a coarse edge length, and a sampled two-sided distance between two surfaces (what
// docs/stream.md measures the near-equilateral UTS against). Everything else of the UTS
// construction is in host/uts_grid.hpp.
#include <array>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <utility>
#include <string>
#include <vector>

#include "host/mesh.hpp"

namespace ptp::host {

// The remeshed coarse surface with what the grid split needs: per vertex the input's smooth
// normal at the vertex's closest input point (barycentric blend of the input's area-weighted
// vertex normals), and which edges are creases (feature edges at more than crease_deg, and
// boundaries), as sorted keys (min << 32 | max).
struct CoarseMesh {
  Mesh mesh;
  std::vector<glm::dvec3> normals;
  std::vector<uint64_t> crease_edges;
  // Per coarse vertex: the input triangle holding its closest input point and the barycentric
  // coordinates there (what lifts it onto the input's PN surface, host/uts_grid.cpp).
  std::vector<uint32_t> foot_triangle;
  std::vector<std::array<double, 3>> foot_bary;
  // Per coarse face: its refinement level; the face was remeshed at target / 2^level.
  std::vector<uint8_t> face_level;
  // Per coarse face: 1 when it is an input triangle kept (RemeshOptions::keep_faces), and how many.
  std::vector<char> face_kept;
  std::size_t kept_faces = 0;
};

struct RemeshOptions {
  double target = 0.0;       // CGAL's target edge length (edges come out in about 0.8..1.33 of it)
  double crease_deg = 60.0;  // dihedral angle above which an input edge is a feature edge (kept)
  int iterations = 3;
  int relax_iterations = 10;  // of the edge-length equalisation after CGAL (0: none; build_uts gives 30)
  // Local refinement of the coarse mesh (CGAL 5.5's isotropic_remeshing takes one target length,
  // no sizing field): after each pass, refine_where(coarse) flags the faces whose surface strays
  // too far from the input; they and the faces around them go up one level and are remeshed at
  // target / 2^level (projected onto the input), at most max_levels times.
  int max_levels = 0;
  std::function<std::vector<char>(const CoarseMesh&)> refine_where;
  // Per input triangle, 1: not remeshed, kept as it is in the coarse mesh (the thin features the
  // coarse remeshing would collapse, host/uts_grid.cpp); the border to the remeshed part is kept
  // as CGAL keeps a patch's border. Empty: every face is remeshed.
  std::vector<char> keep_faces;
};

// CGAL::Polygon_mesh_processing::isotropic_remeshing with feature edges and boundaries kept as
// constrained polylines. Returns false, with the reason in `why`, for a mesh CGAL cannot take
// (not a polygon mesh: non-manifold edges or vertices, inconsistent orientation; degenerate faces;
// or CGAL throwing); the caller then falls back to edge refinement.
bool remesh_isotropic(const Mesh& in, const RemeshOptions& opt, CoarseMesh& out, std::string& why);

// Closest points on a triangle mesh (CGAL's AABB tree over its triangles; const queries may run
// on several threads at once).
class ClosestPoints {
 public:
  explicit ClosestPoints(const Mesh& m);
  ~ClosestPoints();
  ClosestPoints(const ClosestPoints&) = delete;
  ClosestPoints& operator=(const ClosestPoints&) = delete;
  // The triangle of m holding q's closest point, and its barycentric coordinates there (in the
  // triangle's own vertex order).
  std::pair<uint32_t, std::array<double, 3>> closest(const glm::dvec3& q) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Distance from `samples` points spread over A by area (a fixed seed) to the surface B, and the
// same from B to A: the two-sided sampled (Hausdorff-like) distance of docs/stream.md.
struct SurfaceDistance {
  double a_to_b_max = 0, a_to_b_mean = 0, b_to_a_max = 0, b_to_a_mean = 0;
  double a_to_b_p999 = 0, b_to_a_p999 = 0;  // 99.9th percentiles
  double max() const { return a_to_b_max > b_to_a_max ? a_to_b_max : b_to_a_max; }
};
SurfaceDistance sampled_distance(const Mesh& a, const Mesh& b, std::size_t samples);

}  // namespace ptp::host

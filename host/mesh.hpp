#pragma once
// Meshes as the host sees them before quantisation: world/file coordinates in double, triangles
// only. Loading goes through OpenMesh (OBJ, PLY ascii/binary, OFF, STL); refinement and strips
// prepare the ultimate triangulated surface (UTS, eq. 1 of the paper).
#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include <glm/vec3.hpp>

namespace ptp::host {

struct Mesh {
  std::vector<glm::dvec3> positions;
  std::vector<std::array<uint32_t, 3>> triangles;  // indices into positions
};

// What load_mesh kept and dropped, and why (counts, for the summary).
struct LoadReport {
  std::size_t vertices_read = 0;       // vertices in the file
  std::size_t faces_read = 0;          // faces in the file (any valence)
  std::size_t triangles = 0;           // triangles kept (after fan triangulation of polygons)
  std::size_t dropped_degenerate = 0;  // zero-area or repeated-vertex triangles
  std::size_t dropped_duplicate = 0;   // faces with the same vertex set as an earlier face
  std::size_t dropped_invalid = 0;     // faces OpenMesh could not add (complex/non-manifold), or bad indices
  std::size_t unreferenced_vertices = 0;  // vertices no kept triangle uses (removed)
};

// Loads a mesh file. Throws ptp::Error with a message naming the file and the problem on:
// missing/unreadable file, unknown extension, parse failure or truncation, NaN/Inf coordinates,
// no faces left. Never crashes on dirty input; see LoadReport for what was dropped.
Mesh load_mesh(const std::string& path, LoadReport* report = nullptr);

// Axis-aligned bounds and area.
struct Bounds {
  glm::dvec3 lo{0.0}, hi{0.0};
  glm::dvec3 extent() const { return hi - lo; }
  glm::dvec3 centre() const { return 0.5 * (lo + hi); }
};
Bounds bounds(const Mesh& m);
double surface_area(const Mesh& m);
double longest_edge(const Mesh& m);

// How refine_to_edge_length places the vertex that splits an edge.
struct RefineOptions {
  // false: flat midpoints (the refined mesh keeps the input's facets exactly).
  // true: normal-based — the midpoint of the edge's PN-triangle cubic curve (Vlachos et al.
  // 2001), built from the edge's two end points and their vertex normals, so the refined mesh
  // approaches the smooth surface the normals describe. The curve depends on the edge alone, so
  // neighbours agree and the mesh stays watertight. Edges whose two faces meet at more than
  // crease_deg, and non-manifold edges, are creases and are split flat.
  bool normal_based = false;
  double crease_deg = 60.0;
};

// How refine_to_edge_length made each vertex it added (for re-evaluating a moving surface of
// fixed topology without refining again, host/uts_reeval.hpp): vertex m_in + i is the split point
// of edge (parents[i][0], parents[i][1]), flat (the edge's midpoint) or on its PN curve; the
// vertices added by pass p are [m_in + pass_begin[p], m_in + pass_begin[p+1]) and their parents
// all come before them.
struct RefineTrace {
  std::size_t input_vertices = 0;
  std::vector<std::array<uint32_t, 2>> parents;
  std::vector<uint8_t> flat;
  std::vector<std::size_t> pass_begin;  // size = passes + 1
  bool normal_based = false;
};

// Red-green refinement until every edge is <= l_max. Shared edges are split once for both
// neighbours, so the mesh stays conforming (no T-junctions). Throws ptp::Error if the result would
// exceed max_triangles. trace: when given, records how every added vertex was made.
void refine_to_edge_length(Mesh& m, double l_max, std::size_t max_triangles = 200000000,
                           const RefineOptions& opt = {}, RefineTrace* trace = nullptr);

// The split point of edge (a, b) on its PN-triangle cubic curve (Vlachos et al. 2001) from the end
// points' normals, and the normal there (what normal-based refinement places).
void pn_edge_midpoint(const glm::dvec3& a, const glm::dvec3& b, const glm::dvec3& na, const glm::dvec3& nb,
                      glm::dvec3& p, glm::dvec3& n);

// Area-weighted vertex normals (zero for vertices of degenerate faces only).
std::vector<glm::dvec3> vertex_normals(const Mesh& m);

// Standard triangle strips (the default scene's parameter-grid rows; the stream itself uses the
// generalized strips of host/encode.hpp): strip s covers indices[begin[s] .. begin[s+1]); triangle
// i of a strip is (v_i, v_{i+1}, v_{i+2}) with the winding of odd i reversed, so every decoded
// triangle keeps the mesh's orientation.
struct Strips {
  std::vector<uint32_t> indices;
  std::vector<std::size_t> begin;  // size = strip count + 1
  std::size_t count() const { return begin.empty() ? 0 : begin.size() - 1; }
};

// nbr[3t + k]: the triangle across edge (T[t][k], T[t][k+1]) when that edge is manifold and both
// triangles wind it oppositely (consistently oriented); UINT32_MAX otherwise (boundary,
// non-manifold, inconsistent winding, degenerate).
std::vector<uint32_t> triangle_neighbours(const Mesh& m);

}  // namespace ptp::host

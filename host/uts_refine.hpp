#pragma once
// Stage 2 of the host, UTS construction by edge refinement: red-green refinement of a mesh until
// every edge satisfies eq. (1) of the paper (edge <= L_max), with flat or PN midpoints. The
// default UTS (`--uts-method refine`); the near-equilateral UTS (host/uts_grid.hpp) uses it as
// its fallback and for its local split. Parameters of eq. (1): host/uts.hpp. Next stage:
// quantisation and encoding (host/encode.hpp).
#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include <glm/vec3.hpp>

#include "host/mesh.hpp"

namespace ptp::host {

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

// Per vertex of m: on a crease as the edge refinement sees one (an edge whose faces meet at more
// than crease_deg, or a non-manifold edge; boundaries are not creases). Edges touching such a
// vertex are split flat.
std::vector<char> crease_vertices(const Mesh& m, double crease_deg);

// Red-green refinement until every edge is <= l_max. Shared edges are split once for both
// neighbours, so the mesh stays conforming (no T-junctions). Throws ptp::Error if the result would
// exceed max_triangles. trace: when given, records how every added vertex was made.
// neighbours: when given, set to triangle_neighbours(m) of the refined mesh, carried through the
// refinement (a split triangle's children know their neighbours) instead of rebuilt; left empty
// when the input does not allow it (a triangle repeating a vertex, two triangles on the same three
// vertices): the caller then builds it. root_end: when given, one per input triangle: one past the
// last of the refined triangles it became (they follow each other in input order).
// longest: when given, set to longest_edge(m) of the result (the passes measured every final edge
// when they left it unsplit: the same value without another walk over the refined mesh).
void refine_to_edge_length(Mesh& m, double l_max, std::size_t max_triangles = 200000000,
                           const RefineOptions& opt = {}, RefineTrace* trace = nullptr,
                           Adjacency* neighbours = nullptr, std::vector<uint32_t>* root_end = nullptr,
                           double* longest = nullptr);

// The split point of edge (a, b) on its PN-triangle cubic curve (Vlachos et al. 2001) from the end
// points' normals, and the normal there (what normal-based refinement places).
void pn_edge_midpoint(const glm::dvec3& a, const glm::dvec3& b, const glm::dvec3& na, const glm::dvec3& nb,
                      glm::dvec3& p, glm::dvec3& n);
// Its split point alone (the same value), for a vertex no later split takes as a parent.
glm::dvec3 pn_edge_point(const glm::dvec3& a, const glm::dvec3& b, const glm::dvec3& na, const glm::dvec3& nb);

}  // namespace ptp::host

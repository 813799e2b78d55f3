#pragma once
// The host's mesh, shared by every stage: world/file coordinates in double, triangles only, and
// its measures. The stages, in the order of the data path: mesh input (host/mesh_load.hpp), UTS
// construction (host/uts.hpp, host/uts_refine.hpp, host/uts_grid.hpp, host/uts_reeval.hpp),
// quantisation and encoding (host/encode.hpp, host/uts_file.hpp), culling (host/cull.hpp,
// host/occlusion.hpp), scenes (host/scene.hpp, host/scene_json.hpp, host/default_scene.hpp).
#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include <glm/vec3.hpp>

#include "host/parallel.hpp"

namespace ptp::host {

// The mesh's two arrays are UninitVector (host/parallel.hpp): resize(n) and Positions(n) leave the
// new elements unwritten, so the stages that fill them on both cores touch their fresh pages
// first instead of one core writing zeros (the UTS's 24 B per vertex and 12 B per triangle).
// Every element must be written before it is read.
using Positions = UninitVector<glm::dvec3>;
using Triangles = UninitVector<std::array<uint32_t, 3>>;  // indices into positions
// The quantised mesh's grid coordinates (GridMesh::v, host/encode.hpp), the same kind of array.
using GridVertices = UninitVector<std::array<int32_t, 3>>;

struct Mesh {
  Positions positions;
  Triangles triangles;
};

// Axis-aligned bounds and area.
struct Bounds {
  glm::dvec3 lo{0.0}, hi{0.0};
  glm::dvec3 extent() const { return hi - lo; }
  glm::dvec3 centre() const { return 0.5 * (lo + hi); }
};
Bounds bounds(const Mesh& m);
double surface_area(const Mesh& m);
double longest_edge(const Mesh& m);

// Area-weighted vertex normals (zero for vertices of degenerate faces only).
std::vector<glm::dvec3> vertex_normals(const Mesh& m);

// nbr[3t + k]: the triangle across edge (T[t][k], T[t][k+1]) when that edge is manifold and both
// triangles wind it oppositely (consistently oriented); UINT32_MAX otherwise (boundary,
// non-manifold, inconsistent winding, degenerate).
std::vector<uint32_t> triangle_neighbours(const Mesh& m);
// The same adjacency as the edge refinement carries it to the encoder (refine_to_edge_length's
// `neighbours`, EncodeOptions::neighbours): UninitVector, so its 12 B per UTS triangle are first
// written by the loop that fills them on both cores, not zeroed on one core first.
using Adjacency = UninitVector<uint32_t>;

// Small helpers of the host's mesh code (host/mesh.cpp, host/mesh_load.cpp, host/uts_refine.cpp).
namespace mesh_detail {
// A 64-bit finaliser (MurmurHash3's fmix64): hashes of edge keys and welded positions.
inline uint64_t mix64(uint64_t h) {
  h ^= h >> 33;
  h *= 0xff51afd7ed558ccdULL;
  h ^= h >> 33;
  h *= 0xc4ceb9fe1a85ec53ULL;
  h ^= h >> 33;
  return h;
}

// The undirected edge {a, b} as one key.
inline uint64_t edge_key(uint32_t a, uint32_t b) {
  return a < b ? (static_cast<uint64_t>(a) << 32) | b : (static_cast<uint64_t>(b) << 32) | a;
}

inline double len2(const glm::dvec3& a, const glm::dvec3& b) {
  const glm::dvec3 d = a - b;
  return d.x * d.x + d.y * d.y + d.z * d.z;
}

// Throws ptp::Error naming `who` if a triangle references a vertex beyond m.positions.
void check_indices(const Mesh& m, const char* who);
}  // namespace mesh_detail

}  // namespace ptp::host

#pragma once
// The near-equilateral UTS (docs/stream.md "From mesh to stream"): the input remeshed once,
// isotropically, at a coarse edge length L_c (host/remesh.hpp), then every coarse triangle split
// on its PN patch into the regular grid of n × n triangles (n segments per coarse edge), then
// every edge still longer than L_max split locally (eq. 1 holds for every edge). A mesh CGAL
// cannot remesh falls back to edge refinement (refine_to_edge_length), and the report says why.
#include <cstddef>
#include <functional>
#include <string>

#include "host/mesh.hpp"
#include "host/remesh.hpp"
#include "host/uts_refine.hpp"

namespace ptp::host {

struct UtsBuildOptions {
  bool near_equilateral = false; // true: remesh + regular grids (opt-in: docs/stream.md says why)
  int grid_n = 0;                // segments per coarse edge, the same on all; 0: per edge, from its length
  bool choose_uniform = true;    // per-edge n: also build the uniform n and keep the smaller (--grid-n 0)
  double edge_stretch = 1.0;     // per-edge n: n_e = ceil(edge_stretch * curve length / L_max)
  bool zigzag = true;             // thin faces zigzagged, not gridded (grid_split_edges)
  double alpha = 0.85;           // coarse target edge L_c = alpha * n * L_max
  int iterations = 3;            // of CGAL's remeshing
  int relax_iterations = 30;     // of the edge-length equalisation after it (host/remesh.hpp)
  // Local refinement of the coarse mesh (host/remesh.hpp): a coarse face whose target length
  // exceeds size_factor times the mean edge of the input triangles under it is remeshed at half
  // that length, at most max_levels times (the input's dense parts: a teapot's rim and spout).
  double size_factor = 1.25;
  int max_levels = 0;  // opt-in (--grid-levels): no measured gain on the teapot, more triangles
  // Thin features: input vertices farther than far_tol x L_max from the grid make their input
  // triangles (and keep_rings rings around them) stay unremeshed, and the coarse mesh is made
  // again with them (host/remesh.hpp keep_faces); 0 rings: not checked.
  double far_tol = 0.25;
  int keep_rings = 2;
  RefineOptions refine{true, 60.0};
  std::size_t max_triangles = 100000000;
  unsigned threads = 0;          // grid split workers; 0: one per core
  RefineTrace* trace = nullptr;  // edge refinement only: records how each vertex was made
  // Edge refinement only: the result's triangle_neighbours, carried through the refinement (left
  // empty when it is not: the grid, or an input refine_to_edge_length cannot carry it through).
  Adjacency* neighbours = nullptr;
  std::function<void(const char*)> on_stage;  // told as each stage begins (progress), may be empty
};

struct UtsBuildReport {
  std::string method = "refine";   // "remesh+grid" or "refine"
  std::string fallback_reason;     // why "refine" when near_equilateral was asked for
  int grid_n = 0;                  // n of the uniform grid; per-edge n: the largest n_e
  double grid_n_mean = 0;          // per-edge n: the mean n_e (0 for the uniform grid)
  std::size_t far_input_vertices = 0;        // input vertices > L_max / 4 from the first grid
  std::size_t far_input_vertices_after = 0;  // the same after keeping their input triangles
  std::size_t kept_input_triangles = 0;      // input triangles kept unremeshed around them
  std::string grid_choice;         // "per-edge" or "uniform": which grid was kept
  int uniform_n = 0;               // the uniform n also tried (0: not tried, its grid alone was larger)
  std::size_t uniform_triangles = 0;  // what the uniform grid gave when tried
  double coarse_target = 0.0;      // L_c given to CGAL, world units
  std::size_t coarse_triangles = 0;
  std::size_t refined_coarse_triangles = 0;  // of them, remeshed finer than L_c (level > 0)
  int levels = 0;                            // deepest level used (target L_c / 2^level)
  std::size_t grid_triangles = 0;  // n^2 per coarse triangle
  std::size_t zigzag_faces = 0;    // thin coarse faces zigzagged instead of gridded (grid_split_edges)
  std::size_t flipped_edges = 0;   // long edges flipped to the short diagonal before it (flip_long_edges)
  std::size_t split_triangles = 0; // added by the local eq. (1) splitting afterwards
  double remesh_seconds = 0, grid_seconds = 0, split_seconds = 0;
  double refined_longest_edge = 0;  // method "refine": longest_edge of the result, from the refinement (else 0)
};

// Splits every coarse triangle into its n × n grid on the PN patch of its corners' normals
// (flat across crease edges and at crease vertices, as refine_to_edge_length). Points on a coarse
// edge depend on that edge alone, so the result is conforming. Triangles keep the coarse winding;
// the grid of coarse triangle f is triangles [f n², (f+1) n²), row by row.
Mesh grid_split(const CoarseMesh& c, int n, unsigned threads = 0, std::vector<std::size_t>* face_triangles = nullptr);

// The same with n_e segments per coarse edge (edge_n(a, b) for the edge of coarse vertices a < b):
// a face's grid has n_f = the most of its three edges, and on an edge with fewer the boundary
// points merge onto the edge's own (t / n_f onto the nearest of its n_e points; the collapsed
// triangles are dropped). Still conforming: both faces of an edge use exactly its points.
// face_triangles, when given, gets F + 1 offsets: the grid of coarse face f is triangles
// [face_triangles[f], face_triangles[f + 1]).
// zigzag_l_max > 0: a thin face (a kept input sliver: its grid is n_f^2 triangles however narrow
// it is; at most n_f / 2 segments on its shortest edge CA) is zigzagged instead when that has
// fewer triangles: rays from the corner B opposite CA to each of CA's points (the outer two are
// BA and BC; inner ones on the PN patch, points <= zigzag_l_max / 2 apart) and one zigzag per
// band between neighbouring rays, every diagonal <= zigzag_l_max (before any move onto the
// input), else the grid. One band (CA one segment) is the boundary polygon alone: N points, N - 2
// triangles. Same winding, still conforming (edges keep their points); zigzag_faces counts them.
Mesh grid_split_edges(const CoarseMesh& c, const std::function<int(uint32_t, uint32_t)>& edge_n, unsigned threads = 0,
                      std::vector<std::size_t>* face_triangles = nullptr, double zigzag_l_max = 0,
                      std::size_t* zigzag_faces = nullptr);

// The vertices of `input` (those of its triangles) farther than tol from the grid `g` of the
// coarse mesh c (face_triangles as grid_split_edges gives them, before any splitting): each is
// measured against the grid triangles of the coarse face nearest to it and, if that is not
// enough, of every coarse face around that face's corners. These are where the coarse remeshing
// lost a thin feature (the teapot's rim bead): the grid there lies on the input's other side.
std::vector<uint32_t> far_input_vertices(const Mesh& input, const CoarseMesh& c, const Mesh& g,
                                         const std::vector<std::size_t>& face_triangles, double tol, unsigned threads = 0);

// Eq. (1) for every edge, locally: the triangles with an edge longer than l_max, and only they, are
// refined (refine_to_edge_length on them as a submesh, opt.refine); the others keep their order at
// the front of m.triangles and the children follow them. Returns which of the triangles given were
// split (one flag each). The submesh's border edges are edges of untouched triangles, hence short,
// and are never split: the whole stays conforming. root_end: when given, one per split triangle (in
// their order): one past its last child, counted from the first child.
std::vector<char> split_long_edges_locally(Mesh& m, double l_max, const UtsBuildOptions& opt,
                                           std::vector<uint32_t>* root_end = nullptr);

// Before the splitting: every edge longer than l_max whose two triangles (consistently wound)
// form a quad with the other diagonal <= l_max, not an edge yet, and both new triangles facing
// as the old pair, is flipped to it (the grid's merged rows, host/uts_grid.cpp, stretch such
// edges). Same triangle count. Returns the number flipped.
std::size_t flip_long_edges(Mesh& m, double l_max);

// The UTS of `m` for edge length l_max (eq. 1): replaces m. Throws ptp::Error as
// refine_to_edge_length does (limits, bad l_max).
void build_uts(Mesh& m, double l_max, const UtsBuildOptions& opt, UtsBuildReport* report = nullptr);

}  // namespace ptp::host

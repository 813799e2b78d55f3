#pragma once
// A moving surface of fixed topology without re-preparation (issue 12 item 4, docs/stream.md
// "Moving surfaces"): the UTS connectivity and the strip walk are made once; each frame every UTS
// vertex is re-evaluated from the moved input — the split point of the same edge of the same
// parents, flat or on the edge's PN curve from the moved vertex normals, as the refinement made it
// (host/uts_refine.hpp RefineTrace) — eq. (1) is checked for every edge and only the triangles that
// stretched past L_max are split (locally, counted), then quantised and encoded along the same
// strips (host/encode.hpp encode_planned), with the prepared stream's strip starts where they hold
// (StartTraces: no search of the history for them).
#include <array>
#include <chrono>
#include <cstddef>
#include <functional>
#include <optional>
#include <vector>

#include "host/cull.hpp"
#include "host/encode.hpp"
#include "host/mesh.hpp"
#include "host/scene.hpp"
#include "host/uts_refine.hpp"

namespace ptp::host {

// What prepare_scene records for re-evaluation (SceneOptions::record).
struct DynamicRecord {
  Mesh input;                 // the placed input before the deformation (the generated scene: its UTS)
  Bounds wave_bounds;         // the undeformed bounds the deformation is defined on
  bool generated = false;     // the default scene: the input is the UTS itself
  Positions probe;  // the default scene: its fine sampling (what its bounds come from)
  bool refined = false;       // mesh files: the UTS came from edge refinement (trace is valid)
  RefineTrace trace;
  Triangles uts_triangles;  // the UTS connectivity
  StripPlan plan;
  StartTraces starts;  // the prepared stream's strip starts and their candidates (re-used by each frame)
};

// Per frame: what re-evaluation did and what it cost (wall seconds, this machine; cpu_seconds: the
// process's CPU time over the whole re-evaluation, every core, which the others' load does not inflate).
struct ReevalReport {
  std::size_t uts_vertices = 0;
  std::size_t stretched_triangles = 0;  // base triangles with an edge past L_max this frame (split)
  std::size_t split_triangles = 0;      // the triangles they became
  double longest_edge = 0.0;            // world, after the local splitting (<= L_max: eq. 1)
  double seconds = 0, deform_seconds = 0, vertex_seconds = 0, check_seconds = 0, split_seconds = 0,
         quantise_seconds = 0, encode_seconds = 0;  // encode: strips and chunk bounds
  double cpu_seconds = 0;
  bool format_reencoded = false;  // the frame's residual widths were not the prepared stream's: encoded twice
  std::size_t chunks_unencoded = 0, triangles_unencoded = 0;  // left out of the encoding (FrameCull)
  std::size_t chunks_rewound = 0, chunks_walked_sent = 0;      // where the guess was wrong (DroppedChunks)
};

// A frame's camera, so that the chunks it culls are left out before they are encoded: from the
// frame's world bounds (PreparedScene::bounds) and its stream's grid transform, radius, closedness
// and orientation, the chunk test the render will apply (tb/render.cpp places the camera as render
// does); std::nullopt: culling is off. whole: encode the whole surface as well (PreparedScene::whole,
// outside the frame's timed host work).
struct FrameCull {
  std::function<std::optional<ChunkCull>(const Bounds& bounds, const ObjectTransform& xf, double radius, bool closed,
                                         int orientation)>
      cull;
  bool whole = false;
};

// The vertices refine_to_edge_length would make from `input` (same connectivity as when `trace`
// was recorded, vertices moved): input's positions followed by every traced split point.
// Bit-identical to refining `input` again when the same edges are split.
Positions replay_refinement(const Mesh& input, const RefineTrace& trace, unsigned threads = 0);

class DynamicScene {
 public:
  // Prepares the surface at opt.deform (its phase included) as prepare_scene does, recording what
  // re-evaluation needs. Throws ptp::Error when the surface cannot be re-evaluated (the
  // near-equilateral grid method) or prepare_scene would.
  DynamicScene(const SceneOptions& opt, const CameraSpec& cam);
  const PreparedScene& prepared() const { return base_; }
  bool reevaluable() const { return reevaluable_; }
  // The surface at deformation phase `phase` (the amplitude of the options), re-evaluated.
  // With `cull`, the chunks its camera culls (and that no local split touched) are not encoded.
  PreparedScene frame(double phase, ReevalReport* report = nullptr, unsigned threads = 0,
                      const FrameCull* cull = nullptr) const;
  // The surface with its input vertices at `input` (placed, world; the same connectivity and
  // vertex order as the prepared input, one position per vertex): a sequence of vertex positions
  // over one connectivity. Throws ptp::Error on a wrong count or a non-finite position.
  PreparedScene frame_positions(Positions input, ReevalReport* report = nullptr,
                                unsigned threads = 0, const FrameCull* cull = nullptr) const;
  const Positions& input_positions() const { return rec_.input.positions; }
  std::size_t record_bytes() const;

 private:
  PreparedScene evaluate(Positions moved, const Deformation* wave, std::chrono::steady_clock::time_point t0,
                         ReevalReport* report, unsigned threads, const FrameCull* cull) const;
  SceneOptions opt_;
  DynamicRecord rec_;
  PreparedScene base_;
  bool reevaluable_ = false;
};

}  // namespace ptp::host

#pragma once
// Scene-level operation counts: the proposed pipeline's (the processor over the encoded stream,
// frame_ops) and the classic caster's on the same camera and sample positions, over (i) the
// coarse original mesh and (ii) the same UTS. `ptp opcount` prints and plots these (tb/bench.cpp).
#include <string>
#include <vector>

#include "host/scene.hpp"
#include "models/cost/classic.hpp"
#include "models/cost/opcost.hpp"

namespace ptp::cost {

// The processor (dp::process_encoded, the fast model's loop) over the stream with a sink that
// only counts: the counters — and so the operation counts — of a fast-model frame, without the
// frame buffer (which at 1024x768 and 16x16 would take 1.6 GB). threads <= 0: one per core.
dp::Counters run_counters(const dp::FrameRegs& regs, const dp::StreamView& s, int threads);

// The decoded UTS of a prepared scene in world coordinates (one vertex per triangle corner).
host::Mesh uts_world_mesh(const host::PreparedScene& sc);
// The coarse original surface: the mesh file as loaded, or the default scene's coarse knot grid.
host::Mesh coarse_mesh(const host::SceneOptions& opt);

struct ScenePoint {           // one supersampling degree of one scene
  int S = 1;                  // per axis
  uint64_t rays = 0;          // R * N_sub
  dp::Counters counters;
  FrameOps proposed;
  FrameTrace classic_coarse, classic_uts;
  Ops saarcor_coarse() const { return classic_coarse.scale() * saarcor_ops(classic_coarse.counts); }
  Ops saarcor_uts() const { return classic_uts.scale() * saarcor_ops(classic_uts.counts); }
  Ops mt_coarse() const { return classic_coarse.scale() * implemented_ops(classic_coarse.counts); }
  Ops mt_uts() const { return classic_uts.scale() * implemented_ops(classic_uts.counts); }
  Ops eq21a_pred;             // eq. (21a) with this frame's T_scene, k = log2 S and T_ray = hits / rays
  Ops eq21b_coarse;           // eq. (21b) with T_ray = the coarse caster's triangle tests per ray
  double seconds_proposed = 0, seconds_classic = 0;
};

struct SceneCounts {
  std::string name;
  uint64_t uts_triangles = 0, coarse_triangles = 0;
  int width = 0, height = 0, k_max = 6;
  std::vector<ScenePoint> points;
};

struct MeasureOptions {
  host::SceneOptions scene;
  host::CameraSpec cam;            // width, height, fov; eye/view are placed as ptp render does
  std::vector<int> per_axis{1, 2, 4, 8, 16};
  uint64_t max_rays = 1u << 18;    // classic rays traced per point (sampled beyond)
  int threads = 0;
  int k_max = 6;
  bool classic_uts = true;         // also trace the UTS (its BVH costs memory and time)
};

SceneCounts measure_scene(const MeasureOptions& opt);

}  // namespace ptp::cost

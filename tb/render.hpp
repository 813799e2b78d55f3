#pragma once
// `ptp render`: scene → UTS → stream → model → frame buffer → picture and summary.
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "host/camera.hpp"
#include "host/occlusion.hpp"
#include "host/scene.hpp"
#include "host/scene_json.hpp"
#include "models/fb/framebuffer.hpp"

namespace ptp {

struct RenderOptions {
  host::SceneOptions scene;
  std::string uts;              // render a prepared .uts file instead of preparing a scene
  std::string dump_uts;         // write the rendered triangles (world coordinates) as PLY
  host::CameraSpec cam;
  std::optional<glm::dvec3> eye, look_at, view;
  std::string model = "fast";   // fast | tlm | cycle
  // tlm and cycle: the bus the stream crosses, and the processor's clock
  std::string bus = "pcie16";   // built-in name or FILE.json
  std::string timing = "lt";    // lt | at
  double quantum_ns = 1000;
  double frame_ms = 33;
  double clock_mhz = 200;
  int units = 1;                // K special processors
  int lanes = 4;                // splitter children per clock
  // cycle: VCD
  std::string vcd;
  uint64_t vcd_from = 0, vcd_to = UINT64_MAX;
  std::vector<std::string> vcd_modules;
  std::string png = "ptp.png";  // empty: no picture
  std::string fb;               // empty: no .fb file
  std::string json;             // empty: no JSON file
  int threads = 0;
  int k_max = 6;
  std::string coverage = "bbox";  // bbox (eq. 7, the paper) | exact (dp::covers_exact)
  std::optional<double> near;   // unset: D_min / 8
  std::vector<host::SceneOptions> objects;  // --scene: several objects (empty: scene/uts above)
  int levels = 1;               // levels of detail per object (level k: UTS for 2^k D_min)
  int frames = 1;               // > 1: a sequence (render_sequence)
  bool reprepare = false;       // deforming sequences: prepare every frame anew (no re-evaluation)
  std::vector<host::CameraKey> camera_path;  // per-frame eye and look-at (empty: the fixed camera)
  bool cull = true;             // skip chunks the frame cannot use (--no-cull: off)
  bool cull_backface = true;    // ... including back-facing chunks of closed surfaces (--no-backface)
  bool occlusion = false;       // ... and chunks hidden behind the frame's depth, two passes (--occlusion)
  double occlusion_readback_factor = 4.0;  // defer to a second pass only this many read-backs' bytes (0: always)
  bool quiet = false;
  // The exact Embree reference (tb/compare.hpp, docs/accuracy.md)
  std::string reference;        // exact-uts | classic | truth: --png/--fb write Embree's frame
  std::string compare_to;       // exact-uts | classic | truth: metrics of the written frame against it
  double truth_factor = 0.0;    // truth: refine to L_max / factor (0: 4, or 2 if 4 is too large)
  int peer_speed = 0;           // > 0: fast model against Embree build+trace, best of this many
  std::string diff_png;         // prefix of the difference images
};

struct RenderResult {
  FrameBuffer fb;
  nlohmann::json summary;
};

// Validates the options (throws ptp::Error naming the problem), renders, writes the requested
// files (each atomically) and returns the frame buffer and summary.
// pre: an already prepared scene to render (frames of a static scene); nullptr: prepare it.
// carry: occlusion culling across frames (host/occlusion.hpp): the previous frame's pyramid on
// entry (empty: a first frame or a cut), this frame's on return; nullptr: a single frame.
RenderResult render(const RenderOptions& opt, const host::MultiScene* pre = nullptr,
                    host::DepthPyramid* carry = nullptr);

// The scene the options describe (--uts, --scene objects, --mesh or the default), every level.
host::MultiScene prepare_for(const RenderOptions& opt, const host::CameraSpec& cam);

// A sequence of opt.frames frames: the camera follows opt.camera_path, deforming objects
// (SceneOptions::deform) take phase f / frames; one deforming object at one level of detail is
// prepared once and re-evaluated each frame (host/uts_reeval.hpp: same connectivity and strips,
// eq. 1 checked and split locally), others (or with reprepare) are prepared anew each frame
// (refined, quantised, encoded: no acceleration structure survives a frame); static scenes are
// prepared once.
// Per-frame outputs: --png/--fb paths get the frame number (FILE_0007.png, or a printf pattern
// with %d); --json holds one summary per frame and the totals.
nlohmann::json render_sequence(const RenderOptions& opt);

// Applies a scene file to the options (objects, UTS parameters, levels, frames, camera and its
// path); fields the command line gave explicitly (given(name) true) keep the command line's value.
void apply_scene_file(const host::SceneFile& sf, RenderOptions& opt, const std::function<bool(const char*)>& given);

// `ptp prepare`: scene → UTS → encoded stream → .uts file (and optionally a PLY dump).
struct PrepareOptions {
  host::SceneOptions scene;
  host::CameraSpec cam;  // only its width, height and fov: the defaults of γ and D_min
  std::string out;       // the .uts file (required)
  std::string dump_uts;
  std::string json;
  // > 0: also prepare today's edge refinement and report the two-sided sampled distance between
  // the two surfaces (this many samples each way; docs/stream.md).
  std::size_t distance_samples = 0;
  bool quiet = false;  // no progress on stderr (and, from the command line, no summary)
};
nlohmann::json prepare(const PrepareOptions& opt);

// The UTS and stream part of a summary.
nlohmann::json uts_summary(const host::PreparedScene& sc);

// The summary as readable "key: value" lines.
std::string format_summary(const nlohmann::json& j);

}  // namespace ptp

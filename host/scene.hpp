#pragma once
// A scene ready for the processor: the mesh (default or from a file) refined into a UTS for the
// camera's D_min and γ, stripified and quantised to the object grid.
#include <memory>
#include <string>

#include "host/camera.hpp"
#include "host/encode.hpp"
#include "host/mesh.hpp"
#include "host/mesh_load.hpp"
#include "host/uts.hpp"
#include "host/uts_grid.hpp"
#include "host/uts_refine.hpp"

namespace ptp::host {

// Where an object sits in the world, applied to its mesh before refinement (so eq. (1) holds for
// the placed surface): scale, then rotations about x, y, z (degrees), then translation. The
// object's grid stays axis-aligned in the world (docs/scene.md says why).
struct Placement {
  glm::dvec3 translate{0.0};
  glm::dvec3 rotate_deg{0.0};
  double scale = 1.0;
  bool identity() const { return translate == glm::dvec3(0.0) && rotate_deg == glm::dvec3(0.0) && scale == 1.0; }
};

// A procedural deformation for dynamic scenes: a travelling wave that displaces every point
// across the object's long axis, amplitude `amplitude` (fraction of the object size), one
// wavelength over the object, phase 2*pi*phase. Zero amplitude: none.
struct Deformation {
  double amplitude = 0.0;
  double phase = 0.0;
};

struct DynamicRecord;  // host/uts_reeval.hpp

struct SceneOptions {
  std::string mesh;          // empty: the generated default scene
  Placement place;
  Deformation deform;
  double d_min = 0.0;        // 0: eq. (15)
  double gamma = 0.0;        // 0: one pixel's angular size
  int m = 32;                // M (eq. 17)
  std::size_t max_triangles = 100000000;
  RefineOptions refine{true, 60.0};  // normal-based (PN edge curves) by default
  // Mesh files: how the UTS is built (host/uts_grid.hpp; its refine and max_triangles are the
  // ones above).
  UtsBuildOptions build;
  bool keep_mesh = false;
  std::function<void(const char*)> on_stage;  // told as each preparation stage begins (progress)           // keep the UTS in world coordinates (PreparedScene::uts_mesh)
  int offset_bits = 0;       // n_off of the stream; 0: log2(M) + 1
  uint32_t chunk_triangles = 4096;  // largest chunk (the unit of culling), triangles
  double chunk_cone_deg = 15.0;     // widest normal cone of a chunk (host/encode.hpp)
  // When given, prepare_scene records there what re-evaluating the surface as it moves needs
  // (the input before the deformation, how the UTS vertices were made, the strip walk).
  DynamicRecord* record = nullptr;
};

struct PreparedScene {
  std::string name;
  bool from_file = false;
  LoadReport load;                 // from_file only
  Bounds bounds;                   // world
  double area = 0.0;               // world units^2
  std::size_t input_triangles = 0; // before refinement
  UtsParams uts;
  EncodedStream stream;            // what the host holds and streams: the encoded form only
  // A moving frame encoded without the chunks its camera culls (stream.dropped): when asked, the
  // whole surface's stream beside it, for what needs every triangle (--peer-speed, --reference).
  std::shared_ptr<const EncodedStream> whole;
  std::size_t uts_triangles = 0;   // triangles of the refined surface
  UtsBuildReport build;            // how the UTS was made (from_file only)
  Mesh uts_mesh;                   // keep_mesh only
  double longest_edge = 0.0;       // of the refined surface, world
  double quant_max_error = 0.0;    // vertex displacement by quantisation, world units
  double quant_rms_error = 0.0;
  double prep_seconds = 0.0;
};

PreparedScene prepare_scene(const SceneOptions& opt, const CameraSpec& cam);

// Applies the travelling wave of `d` to points of an object whose undeformed bounds are `b`.
void deform_points(Positions& points, const Bounds& b, const Deformation& d);

// World bounds and area of the placed (and deformed) object before refinement, without preparing it.
struct ObjectExtent {
  Bounds bounds;
  double area = 0.0;
};
ObjectExtent object_extent(const SceneOptions& opt);

// Several objects, each prepared at `levels` levels of detail: level k is the UTS for D_min * 2^k
// (edges ≤ 2^k L_max, grid step 2^k Δl), for viewing from 2^k times farther. All objects share
// D_min, γ and M, hence Δl: their t values are comparable in one frame buffer.
struct SceneObject {
  std::string name;
  std::vector<PreparedScene> levels;  // levels[0] is the UTS for D_min
  Bounds bounds;                      // world, of the placed surface
};
struct MultiScene {
  std::vector<SceneObject> objects;
  Bounds bounds;          // union, world
  double d_min = 0.0;     // common D_min
  double prep_seconds = 0.0;
};
// d_min <= 0: eq. (15) for the union's size. Throws ptp::Error naming the object on failure.
MultiScene prepare_objects(const std::vector<SceneOptions>& objects, const CameraSpec& cam, int levels,
                           double d_min);

// The level of detail to stream: the coarsest whose edges still satisfy eq. (1) for the object's
// nearest point at `distance` (world) with S sub-rays per pixel axis: the largest k with
// D_min * 2^k * S <= distance (0 when none).
int choose_level(double distance, double d_min, int S, int levels);

// Distance from a point to a box (0 inside).
double distance_to_box(const glm::dvec3& p, const Bounds& b);

// Where the camera looks from when the user gives no eye: on the +Z side of the object's
// bounding-box centre, far enough that the box's near face is at D_min (eq. 15's "just fills
// the screen"), looking along -Z with +Y up.
void place_default_camera(const PreparedScene& sc, CameraSpec& cam);
void place_default_camera(const Bounds& b, double d_min, CameraSpec& cam);

}  // namespace ptp::host

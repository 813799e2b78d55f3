#pragma once
// A scene ready for the processor: the mesh (default or from a file) refined into a UTS for the
// camera's D_min and γ, stripified and quantised to the object grid.
#include <string>

#include "host/camera.hpp"
#include "host/encode.hpp"
#include "host/mesh.hpp"
#include "host/uts.hpp"

namespace ptp::host {

struct SceneOptions {
  std::string mesh;          // empty: the generated default scene
  double d_min = 0.0;        // 0: eq. (15)
  double gamma = 0.0;        // 0: one pixel's angular size
  int m = 32;                // M (eq. 17)
  std::size_t max_triangles = 100000000;
  RefineOptions refine{true, 60.0};  // normal-based (PN edge curves) by default
  int offset_bits = 0;       // n_off of the stream; 0: log2(M) + 1
  uint32_t chunk_triangles = 4096;  // largest chunk (the unit of culling), triangles
  double chunk_cone_deg = 15.0;     // widest normal cone of a chunk (host/encode.hpp)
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
  std::size_t uts_triangles = 0;   // triangles of the refined surface
  double longest_edge = 0.0;       // of the refined surface, world
  double quant_max_error = 0.0;    // vertex displacement by quantisation, world units
  double quant_rms_error = 0.0;
  double prep_seconds = 0.0;
};

PreparedScene prepare_scene(const SceneOptions& opt, const CameraSpec& cam);

// Where the camera looks from when the user gives no eye: on the +Z side of the object's
// bounding-box centre, far enough that the box's near face is at D_min (eq. 15's "just fills
// the screen"), looking along -Z with +Y up.
void place_default_camera(const PreparedScene& sc, CameraSpec& cam);

}  // namespace ptp::host

#pragma once
// The scene file (`ptp render --scene FILE.json`, docs/scene.md): several objects, each a mesh (or
// the generated default) with its own placement, a camera with an optional path over frames, the
// shared UTS parameters, levels of detail and a deformation for dynamic sequences.
#include <optional>
#include <string>
#include <vector>

#include <glm/vec3.hpp>

#include "host/scene.hpp"

namespace ptp::host {

// A camera key: the eye and the point looked at, at a frame index; frames between keys
// interpolate linearly, frames outside hold the nearest key.
struct CameraKey {
  int frame = 0;
  glm::dvec3 eye{0.0}, look_at{0.0};
};

struct SceneFile {
  std::vector<SceneOptions> objects;
  std::optional<glm::dvec3> eye, look_at, up;
  std::optional<double> fov_deg;
  std::optional<int> width, height, supersample;
  double d_min = 0.0;   // 0: eq. (15) for the whole scene
  double gamma = 0.0;   // 0: one pixel
  int m = 32;
  int levels = 1;
  int frames = 1;
  std::vector<CameraKey> camera_path;  // sorted by frame, distinct frames
};

// Parses and validates a scene (JSON text). Mesh paths are relative to base_dir unless absolute.
// Every problem is a ptp::Error naming the field ("objects[1].scale must be positive", ...).
SceneFile parse_scene_json(const std::string& text, const std::string& base_dir = ".");
SceneFile load_scene_json(const std::string& path);

// The camera of frame f on the path (path must not be empty).
CameraKey camera_at(const std::vector<CameraKey>& path, int frame);

}  // namespace ptp::host

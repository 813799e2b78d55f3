#pragma once
// `ptp render`: scene → UTS → stream → model → frame buffer → picture and summary.
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "host/camera.hpp"
#include "host/scene.hpp"
#include "models/fb/framebuffer.hpp"

namespace ptp {

struct RenderOptions {
  host::SceneOptions scene;
  host::CameraSpec cam;
  std::optional<glm::dvec3> eye, look_at, view;
  std::string model = "fast";
  std::string png = "ptp.png";  // empty: no picture
  std::string fb;               // empty: no .fb file
  std::string json;             // empty: no JSON file
  int threads = 0;
  int k_max = 6;
  double near = -1.0;           // < 0: D_min / 8
  bool quiet = false;
};

struct RenderResult {
  FrameBuffer fb;
  nlohmann::json summary;
};

// Validates the options (throws ptp::Error naming the problem), renders, writes the requested
// files (each atomically) and returns the frame buffer and summary.
RenderResult render(const RenderOptions& opt);

// The summary as readable "key: value" lines.
std::string format_summary(const nlohmann::json& j);

}  // namespace ptp

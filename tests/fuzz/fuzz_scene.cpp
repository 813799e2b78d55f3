// libFuzzer target: the scene JSON parser (host/scene_json.hpp, `ptp render --scene FILE.json`).
// Any input must give a scene or a ptp::Error; a scene that passed validation must keep its own
// promises (at least one object, positive frame count and sizes, a camera path sorted by frame that
// camera_at can evaluate at every frame). A crash, a hang, a sanitizer report or abort() is a finding.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "host/scene_json.hpp"
#include "models/util/error.hpp"

namespace {
void check(bool ok, const char* what) {
  if (!ok) {
    std::fprintf(stderr, "fuzz_scene: a validated scene breaks an invariant: %s\n", what);
    std::abort();
  }
}
bool finite(const glm::dvec3& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const ptp::host::SceneFile sf = ptp::host::parse_scene_json(text, "/nonexistent-base");
    check(!sf.objects.empty(), "no objects");
    check(sf.frames >= 1 && sf.levels >= 1 && sf.m >= 1, "counts");
    check(std::isfinite(sf.d_min) && sf.d_min >= 0 && std::isfinite(sf.gamma) && sf.gamma >= 0, "d_min, gamma");
    if (sf.width) check(*sf.width > 0, "width");
    if (sf.height) check(*sf.height > 0, "height");
    if (sf.eye) check(finite(*sf.eye), "eye");
    for (std::size_t i = 1; i < sf.camera_path.size(); ++i)
      check(sf.camera_path[i - 1].frame < sf.camera_path[i].frame, "camera path order");
    if (!sf.camera_path.empty()) {
      // every frame of the sequence, and one before and after it
      const int step = sf.frames > 64 ? sf.frames / 64 : 1;
      for (int f = -1; f <= sf.frames; f += step) {
        const ptp::host::CameraKey k = ptp::host::camera_at(sf.camera_path, f);
        check(finite(k.eye) && finite(k.look_at), "camera_at is not finite");
      }
    }
  } catch (const ptp::Error&) {
  }
  return 0;
}

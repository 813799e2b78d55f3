#pragma once
#include <cstdio>
#include <string>

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>
#include <sys/wait.h>

#include "host/camera.hpp"
#include "host/scene.hpp"

#ifndef PTP_SOURCE_DIR
#define PTP_SOURCE_DIR "."
#endif

namespace ptp::test {
// A child process (SystemC elaborates once per process): its exit code, its output (stdout and
// stderr) and the JSON object in it, if any.
struct Run {
  int rc = -1;
  std::string out;
  nlohmann::json j;
};
inline Run run(const std::string& cmd) {
  Run r;
  std::FILE* p = popen((cmd + " 2>&1").c_str(), "r");
  REQUIRE(p);
  char buf[4096];
  std::size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) r.out.append(buf, n);
  const int st = pclose(p);
  r.rc = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  const std::size_t brace = r.out.find('{');
  if (brace != std::string::npos) {
    try {
      r.j = nlohmann::json::parse(r.out.substr(brace));
    } catch (const std::exception&) {
    }
  }
  return r;
}

// The shared meshes live beside the repository (../shared/meshes); never copied into it.
inline std::string shared_mesh(const std::string& name) {
  return std::string(PTP_SOURCE_DIR) + "/../shared/meshes/" + name;
}

// The default scene prepared for cam and seen as `ptp render` sees it by default: the camera placed
// in front of the object at D_min, near = D_min / 8, the whole (unculled) stream's radius.
struct DefaultView {
  host::PreparedScene sc;
  host::CameraSpec cam;
  host::FrameOptions fo;
  host::Frame fr;
};
inline DefaultView default_view(const host::CameraSpec& cam) {
  DefaultView v;
  v.cam = cam;
  v.sc = host::prepare_scene(host::SceneOptions{}, v.cam);
  host::place_default_camera(v.sc, v.cam);
  v.fo.near = v.sc.uts.d_min / 8;
  v.fo.object_radius = v.sc.stream.radius;
  v.fr = host::make_frame(v.cam, v.sc.stream.xf, v.fo);
  return v;
}
}  // namespace ptp::test

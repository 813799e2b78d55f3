// ptp: the command-line face of the project (render, bench-core).
#include <cmath>
#include <cstdio>
#include <iostream>
#include <sstream>

#include <CLI/CLI.hpp>

#include "models/util/error.hpp"
#include "tb/bench_core.hpp"
#include "tb/render.hpp"

namespace {
glm::dvec3 parse_vec3(const std::string& flag, const std::string& s) {
  std::stringstream in(s);
  glm::dvec3 v;
  char c1 = 0, c2 = 0;
  if (!(in >> v.x >> c1 >> v.y >> c2 >> v.z) || c1 != ',' || c2 != ',' || !(in >> std::ws).eof() ||
      !std::isfinite(v.x) || !std::isfinite(v.y) || !std::isfinite(v.z))
    throw ptp::Error(flag + " expects three finite numbers x,y,z (got '" + s + "')");
  return v;
}
}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"ptp: a SystemC/TLM model of the UTS special processor (simplified backward ray casting)"};
  app.require_subcommand(1);

  ptp::RenderOptions ro;
  std::string eye, look, view, up;
  CLI::App* render = app.add_subcommand("render", "render a scene (default: the generated trefoil knot)");
  render->add_option("--mesh", ro.scene.mesh, "mesh file (OBJ, PLY, OFF, STL)");
  render->add_option("--width", ro.cam.width, "image width in pixels (even)")->capture_default_str();
  render->add_option("--height", ro.cam.height, "image height in pixels (even)")->capture_default_str();
  render->add_option("--fov", ro.cam.fov_deg, "horizontal field of view, degrees")->capture_default_str();
  render->add_option("--supersample", ro.cam.n_sub, "N_sub = S*S sub-rays per pixel, S a power of two")
      ->capture_default_str();
  render->add_option("--eye", eye, "eye point h, world x,y,z (default: in front of the object at D_min)");
  render->add_option("--look-at", look, "point looked at, world x,y,z (default: object centre)");
  render->add_option("--view", view, "viewing direction x,y,z (instead of --look-at)");
  render->add_option("--up", up, "up vector x,y,z (default 0,1,0)");
  render->add_option("--dmin", ro.scene.d_min, "D_min in world units (default: eq. 15)");
  render->add_option("--gamma", ro.scene.gamma, "angular error gamma, radians (default: one pixel)");
  render->add_option("--m", ro.scene.m, "vertex positioning coefficient M (eq. 17)")->capture_default_str();
  render->add_option("--model", ro.model, "fast | tlm | cycle")->capture_default_str();
  render->add_option("--png", ro.png, "shaded picture (empty string: none)")->capture_default_str();
  render->add_option("--fb", ro.fb, "raw frame buffer file (docs/formats.md)");
  render->add_option("--json", ro.json, "summary as JSON");
  render->add_option("--threads", ro.threads, "worker threads of the fast model (0: one per core)")
      ->capture_default_str();
  render->add_option("--max-split", ro.k_max, "deepest Sierpinski split k_max")->capture_default_str();
  render->add_option("--near", ro.near, "near distance, world units (default D_min/8)");
  render->add_option("--max-triangles", ro.scene.max_triangles, "refuse UTS larger than this")
      ->capture_default_str();
  render->add_flag("--quiet", ro.quiet, "print nothing on success");

  ptp::BenchCoreOptions bo;
  CLI::App* bench = app.add_subcommand("bench-core", "fast-model throughput on a UTS-shaped strip stream");
  bench->add_option("--triangles", bo.triangles, "triangles in the stream")->capture_default_str();
  bench->add_option("--supersample", bo.n_sub, "N_sub")->capture_default_str();
  bench->add_option("--width", bo.width, "pixels")->capture_default_str();
  bench->add_option("--height", bo.height, "pixels")->capture_default_str();
  bench->add_option("--threads", bo.threads, "0: one per core")->capture_default_str();
  bench->add_option("--repeat", bo.repeat, "runs; the best is reported")->capture_default_str();
  bench->add_option("--json", bo.json, "result as JSON");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  try {
    if (*render) {
      if (!eye.empty()) ro.eye = parse_vec3("--eye", eye);
      if (!look.empty()) ro.look_at = parse_vec3("--look-at", look);
      if (!view.empty()) ro.view = parse_vec3("--view", view);
      if (!up.empty()) ro.cam.up = parse_vec3("--up", up);
      if (ro.look_at && ro.view) throw ptp::Error("give --look-at or --view, not both");
      const ptp::RenderResult r = ptp::render(ro);
      if (!ro.quiet) std::cout << ptp::format_summary(r.summary);
    } else if (*bench) {
      const nlohmann::json j = ptp::bench_core(bo);
      std::cout << ptp::format_summary(j);
    }
  } catch (const ptp::Error& e) {
    std::cerr << "ptp: error: " << e.what() << "\n";
    return 2;
  } catch (const std::bad_alloc&) {
    std::cerr << "ptp: error: out of memory\n";
    return 3;
  } catch (const std::exception& e) {
    std::cerr << "ptp: internal error: " << e.what() << "\n";
    return 4;
  }
  return 0;
}

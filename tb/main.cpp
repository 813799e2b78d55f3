// ptp: the command-line face of the project (render, bench-core).
#include <cmath>
#include <cstdio>
#include <iostream>
#include <sstream>

#include <CLI/CLI.hpp>
#ifdef __GLIBC__
#include <malloc.h>
#endif

#include "host/uts_refine.hpp"
#include "models/util/error.hpp"
#include "tb/bench.hpp"
#include "tb/bench_core.hpp"
#include "tb/compare.hpp"
#include "tb/render.hpp"
#include "tb/sweep.hpp"
#include "tb/tables.hpp"
#include "tb/tables_measured.hpp"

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
#ifdef __GLIBC__
  // Buffers of 1 MiB and more always mapped, so freeing one returns it: glibc's dynamic threshold
  // rises to every freed block's size and then serves the next grid from the heap, whose holes
  // stay resident (airplane grid UTS: peak RSS 160 MB without, 114 MB with; docs/stream.md).
  mallopt(M_MMAP_THRESHOLD, 1 << 20);
#endif
  CLI::App app{"ptp: a SystemC/TLM model of the UTS special processor (simplified backward ray casting)"};
  app.require_subcommand(1);

  ptp::RenderOptions ro;
  std::string eye, look, view, up;
  CLI::App* render = app.add_subcommand("render", "render a scene (default: the generated trefoil knot)");
  render->add_option("--mesh", ro.scene.mesh, "mesh file (OBJ, PLY, OFF, STL)");
  render->add_option("--uts", ro.uts, "prepared .uts file (from ptp prepare) instead of --mesh");
  render->add_option("--dump-uts", ro.dump_uts, "write the rendered triangles (world coordinates) as PLY");
  render->add_option("--offset-bits", ro.scene.offset_bits, "bits of an offset component (default log2(M)+1)");
  render->add_option("--chunk-triangles", ro.scene.chunk_triangles, "largest chunk of the stream (the unit of culling)")
      ->capture_default_str();
  render->add_option("--chunk-cone", ro.scene.chunk_cone_deg, "widest normal cone of a chunk, degrees")
      ->capture_default_str();
  std::string refine_r = "pn";
  std::string uts_method_r = "refine";
  render->add_option("--uts-method", uts_method_r,
                     "mesh files: refine (edge refinement, default) or grid (remesh + regular grids, opt-in)")
      ->capture_default_str();
  render->add_option("--refine", refine_r, "UTS refinement: pn (normal-based, default) or flat")->capture_default_str();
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
  render->add_option("--model", ro.model, "fast | tlm | cycle | rtl (cycle with the blocks of hw/rtl/ as Verilated RTL, one lane)")->capture_default_str();
  render->add_option("--png", ro.png, "shaded picture (empty string: none)")->capture_default_str();
  render->add_option("--fb", ro.fb, "raw frame buffer file (docs/formats.md)");
  render->add_option("--json", ro.json, "summary as JSON");
  render->add_option("--threads", ro.threads, "worker threads of the fast model (0: one per core)")
      ->capture_default_str();
  render->add_option("--max-split", ro.k_max, "deepest Sierpinski split k_max")->capture_default_str();
  render->add_option("--coverage", ro.coverage,
                     "bbox (the paper's bounding-box test, eq. 7) | exact (integer edge test on the eq. 8 ray)")
      ->check(CLI::IsMember({"bbox", "exact"}))
      ->capture_default_str();
  double near_opt = 0.0;
  render->add_option("--near", near_opt, "near distance, world units (default D_min/8)");
  render->add_option("--max-triangles", ro.scene.max_triangles, "refuse UTS larger than this")
      ->capture_default_str();
  render->add_flag("--quiet", ro.quiet, "print nothing on success");
  std::string scene_file;
  double deform = 0.0;
  render->add_option("--scene", scene_file, "scene file (JSON: objects, camera, path, levels; docs/scene.md)");
  render->add_option("--levels", ro.levels, "levels of detail per object (level k: UTS for 2^k D_min)")
      ->capture_default_str();
  render->add_option("--frames", ro.frames, "render a sequence of N frames (camera path, deformation)")
      ->capture_default_str();
  render->add_option("--deform", deform, "dynamic surface: travelling-wave amplitude, fraction of the object size (0..0.2)");
  render->add_flag("--reprepare", ro.reprepare, "deforming: prepare every frame anew instead of re-evaluating the UTS");
  bool no_cull = false, no_backface = false;
  render->add_flag("--no-cull", no_cull, "send every chunk (no frustum or back-face culling before the bus)");
  render->add_flag("--no-backface", no_backface, "keep frustum culling but send back-facing chunks");
  bool occlusion = false, no_occlusion = false;
  CLI::Option* occlusion_on =
      render->add_flag("--occlusion", occlusion, "also skip chunks hidden behind the frame's depth, in two passes (docs/stream.md)");
  render->add_flag("--no-occlusion", no_occlusion, "send chunks hidden behind the frame's depth (the default)")->excludes(occlusion_on);
  render->add_option("--occlusion-defer", ro.occlusion_readback_factor,
                     "defer chunks to the second occlusion pass only when they weigh this many frame-buffer read-backs (0: always)")
      ->capture_default_str();
  render->add_option("--reference", ro.reference, "render with Embree instead: exact-uts | classic | truth (docs/accuracy.md)");
  render->add_option("--compare", ro.compare_to, "add error metrics against exact-uts | classic | truth");
  render->add_option("--truth-factor", ro.truth_factor, "truth: refine to L_max/factor (default: 4, or 2 if too large)");
  render->add_option("--peer-speed", ro.peer_speed, "time the fast model against Embree build+trace, best of N");
  render->add_option("--diff-png", ro.diff_png, "difference images PREFIX_{coverage,depth,normal}.png");
  render->add_option("--bus", ro.bus, "tlm/cycle: bus NAME (agp8x, pcie16, pcie32, ddr533x2, ddr2-800x2, fbdimm667) or FILE.json")
      ->capture_default_str();
  render->add_option("--timing", ro.timing, "tlm/cycle: bus timing style lt | at")->capture_default_str();
  render->add_option("--quantum-ns", ro.quantum_ns, "LT quantum of the temporal decoupling")->capture_default_str();
  render->add_option("--frame-ms", ro.frame_ms, "frame budget T_frame, ms")->capture_default_str();
  render->add_option("--clock-mhz", ro.clock_mhz, "processor clock")->capture_default_str();
  render->add_option("--units", ro.units, "K special processors sharing the stream")->capture_default_str();
  render->add_option("--lanes", ro.lanes, "splitter children issued per clock")->capture_default_str();
  render->add_option("--vcd", ro.vcd, "cycle: write a VCD trace of the pipeline");
  render->add_option("--vcd-from", ro.vcd_from, "cycle: first traced cycle");
  render->add_option("--vcd-to", ro.vcd_to, "cycle: one past the last traced cycle");
  render->add_option("--vcd-modules", ro.vcd_modules, "cycle: trace only these modules (repeatable)");

  ptp::PrepareOptions po;
  std::string refine_p = "pn";
  CLI::App* prep = app.add_subcommand("prepare", "mesh -> UTS -> offset-encoded strips -> .uts file");
  prep->add_option("--mesh", po.scene.mesh, "mesh file (OBJ, PLY, OFF, STL); default: the generated scene");
  prep->add_option("-o,--out", po.out, "output .uts file")->required();
  prep->add_option("--dmin", po.scene.d_min, "D_min in world units (default: eq. 15)");
  prep->add_option("--gamma", po.scene.gamma, "angular error gamma, radians (default: one pixel)");
  prep->add_option("--m", po.scene.m, "vertex positioning coefficient M (eq. 17)")->capture_default_str();
  prep->add_option("--offset-bits", po.scene.offset_bits, "bits of an offset component (default log2(M)+1)");
  prep->add_option("--chunk-triangles", po.scene.chunk_triangles, "largest chunk of the stream (the unit of culling)")
      ->capture_default_str();
  prep->add_option("--chunk-cone", po.scene.chunk_cone_deg, "widest normal cone of a chunk, degrees")
      ->capture_default_str();
  prep->add_option("--refine", refine_p, "pn (normal-based, default) or flat")->capture_default_str();
  prep->add_option("--width", po.cam.width, "pixels (for the default gamma and D_min)")->capture_default_str();
  prep->add_option("--height", po.cam.height, "pixels")->capture_default_str();
  prep->add_option("--fov", po.cam.fov_deg, "horizontal field of view, degrees")->capture_default_str();
  prep->add_option("--max-triangles", po.scene.max_triangles, "refuse UTS larger than this")->capture_default_str();
  prep->add_option("--dump-uts", po.dump_uts, "write the UTS triangles (world coordinates) as PLY");
  prep->add_option("--json", po.json, "summary as JSON");
  prep->add_flag("--quiet", po.quiet, "no progress on stderr and no summary on stdout");
  prep->add_option("--distance-samples", po.distance_samples,
                   "also build today's edge refinement and report the sampled two-sided distance (samples each way)");
  std::string uts_method_p = "refine";
  prep->add_option("--uts-method", uts_method_p, "refine (edge refinement, default) or grid (remesh + regular grids, opt-in)")
      ->capture_default_str();
  prep->add_option("--relax-iterations", po.scene.build.relax_iterations,
                   "iterations of the edge-length equalisation after the remeshing")->capture_default_str();
  prep->add_option("--grid-n", po.scene.build.grid_n, "grid method: N segments on every coarse edge (0: per edge, from its length)");
  prep->add_option("--grid-levels", po.scene.build.max_levels,
                   "grid method: coarse faces over dense input remeshed up to this many times finer")->capture_default_str();
  prep->add_option("--grid-keep-rings", po.scene.build.keep_rings,
                   "grid method: input vertices > L_max/4 from the grid keep their input triangles and this many rings (0: no check)")
      ->capture_default_str();
  prep->add_flag("!--no-grid-zigzag", po.scene.build.zigzag, "grid method: grid thin faces too (no zigzag)");
  prep->add_option("--grid-alpha", po.scene.build.alpha, "coarse edge target L_c = alpha * n * L_max")->capture_default_str();
  prep->add_option("--remesh-iterations", po.scene.build.iterations, "iterations of the isotropic remeshing")
      ->capture_default_str();

  ptp::BenchCoreOptions bo;
  CLI::App* bench = app.add_subcommand("bench-core", "fast-model throughput on a UTS-shaped strip stream");
  bench->add_option("--triangles", bo.triangles, "triangles in the stream")->capture_default_str();
  bench->add_option("--supersample", bo.n_sub, "N_sub")->capture_default_str();
  bench->add_option("--width", bo.width, "pixels")->capture_default_str();
  bench->add_option("--height", bo.height, "pixels")->capture_default_str();
  bench->add_option("--threads", bo.threads, "0: one per core")->capture_default_str();
  bench->add_option("--repeat", bo.repeat, "runs; the best is reported")->capture_default_str();
  bench->add_option("--json", bo.json, "result as JSON");

  ptp::CompareOptions cmpo;
  CLI::App* cmp = app.add_subcommand("compare", "error metrics between two frame buffers A (model) and B (reference)");
  cmp->add_option("A", cmpo.a, "frame buffer under test (.fb of ptp render --fb)")->required();
  cmp->add_option("B", cmpo.b, "reference frame buffer (.fb)")->required();
  cmp->add_option("--json", cmpo.json, "metrics as JSON");
  cmp->add_option("--diff-png", cmpo.diff_png, "difference images PREFIX_{coverage,depth,normal}.png");

  ptp::TablesOptions to;
  CLI::App* tables = app.add_subcommand("tables", "Tables 1 and 2 of the paper: computed, simulated, paper");
  tables->add_option("--json", to.json, "the tables as JSON");
  tables->add_option("--timing", to.timing, "lt | at (simulated columns)")->capture_default_str();
  tables->add_option("--quantum-ns", to.quantum_ns, "LT quantum")->capture_default_str();
  tables->add_option("--frame-ms", to.frame_ms, "T_frame")->capture_default_str();
  tables->add_option("--bus", to.buses, "extra bus for Table 1: NAME|FILE.json (repeatable)");
  tables->add_option("--bits-per-triangle", to.bits_per_triangle, "extra V_T in bits for Table 1 (repeatable)");
  tables->add_option("--table2-bus", to.table2_bus, "bus for Table 2's simulated columns")->capture_default_str();
  tables->add_flag("--quiet", to.quiet, "no Markdown on stdout");
  // --measured: Table 2's surfaces rendered at the paper's settings (tb/tables_measured.hpp)
  ptp::TablesMeasuredOptions tmo;
  bool tables_measured = false;
  std::string tm_rows;
  tables->add_flag("--measured", tables_measured, "render Table 2's two surfaces and measure every row");
  tables->add_option("--rows", tm_rows, "--measured: Table 2 rows, e.g. 1,3 (default all)");
  tables->add_option("--dmin-scale", tmo.dmin_scale, "--measured: D_min and D times this (a cheap check)");
  tables->add_option("--human", tmo.human, "--measured: the human mesh (metres)")->capture_default_str();
  tables->add_option("--aircraft", tmo.aircraft, "--measured: the aircraft mesh (scaled to 700 m2)")->capture_default_str();
  tables->add_option("--uts-method", tmo.uts_method, "--measured: refine | grid")->capture_default_str();

  ptp::sweep::Options so;
  int sweep_jobs = 0;
  CLI::App* sweep = app.add_subcommand("sweep", "buses x scenes x distances x supersampling x units x timing: CSV and plots (docs/sweep.md)");
  sweep->add_option("--buses", so.buses, "comma list of NAME|FILE.json")->capture_default_str();
  sweep->add_option("--scenes", so.scenes, "comma list of default | mesh file | .uts file")->capture_default_str();
  sweep->add_option("--distances", so.distances, "comma list: multiples of D_min (2), or metres (5m)")->capture_default_str();
  sweep->add_option("--supersample", so.supersample, "comma list of N_sub")->capture_default_str();
  sweep->add_option("--units", so.units, "comma list of K")->capture_default_str();
  sweep->add_option("--timing", so.timing, "comma list of lt, at")->capture_default_str();
  sweep->add_option("--model", so.model, "tlm | cycle")->capture_default_str();
  sweep->add_option("--width", so.width, "pixels (even)")->capture_default_str();
  sweep->add_option("--height", so.height, "pixels (even)")->capture_default_str();
  sweep->add_option("--frame-ms", so.frame_ms, "frame budget T_frame, ms")->capture_default_str();
  sweep->add_option("--dmin", so.dmin, "D_min for every scene but .uts files (default: eq. 15 per scene)");
  sweep->add_option("--out", so.out, "directory: sweep.csv, plan.json, *.png, runs/")->capture_default_str();
  sweep->add_option("--jobs", sweep_jobs, "runs at a time (default: one per core)");
  sweep->add_option("--job-list", so.job_list, "write one shell command per run here (GNU parallel) instead of running");
  sweep->add_option("--job-dir", so.job_dir, "with --job-list: the runs directory the commands write (default OUT/runs)");
  sweep->add_option("--ptp-bin", so.ptp_bin, "the ptp the commands call (default: this one)");
  sweep->add_option("--collect", so.collect, "only build sweep.csv and the plots of DIR (after a job list ran)");
  sweep->add_flag("--quiet", so.quiet, "no progress bar or summary");

  ptp::OpcountOptions oco;
  std::string oc_scenes = "default", oc_nsub = "1,4,16,64,256";
  CLI::App* opcount = app.add_subcommand("opcount", "operation counts: the pipeline against a classic BVH ray caster (Table 3, eq. 21, Fig. 2)");
  opcount->add_option("--scenes", oc_scenes, "comma list of default | mesh file")->capture_default_str();
  opcount->add_option("--supersample", oc_nsub, "comma list of N_sub (S <= 16; 32x32 is formula only)")->capture_default_str();
  opcount->add_option("--width", oco.width, "pixels (even)")->capture_default_str();
  opcount->add_option("--height", oco.height, "pixels (even)")->capture_default_str();
  opcount->add_option("--fov", oco.fov_deg, "horizontal field of view, degrees")->capture_default_str();
  opcount->add_option("--max-rays", oco.max_rays, "classic rays traced per point (a uniform sample beyond)")->capture_default_str();
  opcount->add_option("--max-split", oco.k_max, "deepest Sierpinski split k_max")->capture_default_str();
  opcount->add_option("--threads", oco.threads, "0: one per core")->capture_default_str();
  bool oc_no_uts = false;
  opcount->add_flag("--no-classic-uts", oc_no_uts, "do not trace the UTS with the classic caster");
  opcount->add_option("--json", oco.json, "everything as JSON");
  opcount->add_option("--csv", oco.csv, "one row per scene and supersampling degree");
  opcount->add_option("--png", oco.png, "K_op plot like Fig. 2 (also STEM_alu.png, STEM_mult.png)");
  opcount->add_flag("--quiet", oco.quiet, "no table on stdout");

  ptp::BenchOptions bno;
  std::string bn_scenes = "default", bn_nsub = "1,4,16,64", bn_m = "8,16,32,64", bn_models = "fast,tlm,cycle",
              bn_coverage = "bbox";
  CLI::App* benchc = app.add_subcommand("bench", "run time against error: models, fixed vs double, M, N_sub, Embree (a)-(c)");
  benchc->add_option("--scenes", bn_scenes, "comma list of default | mesh file")->capture_default_str();
  benchc->add_option("--supersample", bn_nsub, "comma list of N_sub")->capture_default_str();
  benchc->add_option("--m", bn_m, "comma list of M")->capture_default_str();
  benchc->add_option("--models", bn_models, "comma list of fast, tlm, cycle")->capture_default_str();
  benchc->add_option("--coverage", bn_coverage, "comma list of coverage modes: bbox, exact")->capture_default_str();
  benchc->add_option("--cycle-max-nsub", bno.cycle_max_nsub, "cycle model only up to this N_sub (and at M = 32)")->capture_default_str();
  benchc->add_option("--width", bno.width, "pixels (even)")->capture_default_str();
  benchc->add_option("--height", bno.height, "pixels (even)")->capture_default_str();
  benchc->add_option("--fov", bno.fov_deg, "horizontal field of view, degrees")->capture_default_str();
  benchc->add_option("--threads", bno.threads, "0: one per core")->capture_default_str();
  benchc->add_option("--truth-factor", bno.truth_factor, "ground truth refined to L_max/factor (0: default)");
  benchc->add_option("--max-memory-gb", bno.max_memory_gb, "refuse frames whose sample buffers need more")->capture_default_str();
  benchc->add_option("--out", bno.out, "directory: bench.csv, bench.md, bench.json, bench_*.png")->capture_default_str();
  bool bn_no_ref = false, bn_no_embree = false;
  benchc->add_flag("--no-reference", bn_no_ref, "skip the double-precision reference");
  benchc->add_flag("--no-embree", bn_no_embree, "skip the Embree variants (a) and (b) (the truth is always traced)");
  benchc->add_flag("--quick", bno.quick, "tiny frame of the default scene, M 32, N_sub 1 and 4 (seconds)");
  benchc->add_flag("--quiet", bno.quiet, "no progress or table");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  auto refine_mode = [](const std::string& flag, const std::string& v) {
    if (v == "pn") return ptp::host::RefineOptions{true, 60.0};
    if (v == "flat") return ptp::host::RefineOptions{false, 60.0};
    throw ptp::Error(flag + " must be pn or flat (got '" + v + "')");
  };
  auto uts_method = [](const std::string& flag, const std::string& v) {
    if (v != "grid" && v != "refine") throw ptp::Error(flag + " must be grid or refine (got '" + v + "')");
    return v == "grid";
  };
  try {
    if (*prep) {
      po.scene.refine = refine_mode("--refine", refine_p);
      po.scene.build.near_equilateral = uts_method("--uts-method", uts_method_p);
      const nlohmann::json j = ptp::prepare(po);
      if (!po.quiet) std::cout << ptp::format_summary(j);
    } else if (*render) {
      ro.scene.refine = refine_mode("--refine", refine_r);
      ro.scene.build.near_equilateral = uts_method("--uts-method", uts_method_r);
      if (render->count("--near")) ro.near = near_opt;
      ro.cull = !no_cull;
      ro.cull_backface = !no_backface;
      ro.occlusion = occlusion;
      if (!eye.empty()) ro.eye = parse_vec3("--eye", eye);
      if (!look.empty()) ro.look_at = parse_vec3("--look-at", look);
      if (!view.empty()) ro.view = parse_vec3("--view", view);
      if (!up.empty()) ro.cam.up = parse_vec3("--up", up);
      if (ro.look_at && ro.view) throw ptp::Error("give --look-at or --view, not both");
      if (render->count("--deform")) {
        if (!(deform >= 0.0 && deform <= 0.2)) throw ptp::Error("--deform must lie in 0..0.2 (fraction of the object size)");
        ro.scene.deform.amplitude = deform;
      }
      if (!scene_file.empty()) {
        if (!ro.uts.empty() || !ro.scene.mesh.empty()) throw ptp::Error("give --scene or --mesh/--uts, not both");
        ptp::apply_scene_file(ptp::host::load_scene_json(scene_file), ro,
                              [&](const char* name) { return render->count(name) > 0; });
        if (render->count("--deform"))
          for (auto& o : ro.objects) o.deform.amplitude = deform;
      }
      if (ro.frames != 1 || ro.scene.deform.amplitude > 0) {
        const nlohmann::json j = ptp::render_sequence(ro);
        if (!ro.quiet) std::cout << ptp::format_summary(j["totals"]);
      } else {
        if (!ro.camera_path.empty()) {
          const ptp::host::CameraKey k = ptp::host::camera_at(ro.camera_path, 0);
          ro.eye = k.eye;
          ro.look_at = k.look_at;
        }
        const ptp::RenderResult r = ptp::render(ro);
        if (!ro.quiet) std::cout << ptp::format_summary(r.summary);
      }
    } else if (*bench) {
      const nlohmann::json j = ptp::bench_core(bo);
      std::cout << ptp::format_summary(j);
    } else if (*cmp) {
      std::cout << ptp::format_summary(ptp::compare_files(cmpo));
    } else if (*opcount) {
      oco.scenes = ptp::sweep::parse_list("--scenes", oc_scenes);
      oco.n_sub = ptp::sweep::parse_int_list("--supersample", oc_nsub);
      oco.classic_uts = !oc_no_uts;
      if (oco.threads < 0) throw ptp::Error("--threads must be >= 0 (0 = one per core)");
      ptp::run_opcount(oco);
    } else if (*benchc) {
      bno.scenes = ptp::sweep::parse_list("--scenes", bn_scenes);
      bno.n_sub = ptp::sweep::parse_int_list("--supersample", bn_nsub);
      bno.m = ptp::sweep::parse_int_list("--m", bn_m);
      bno.models = ptp::sweep::parse_list("--models", bn_models);
      bno.coverage = ptp::sweep::parse_list("--coverage", bn_coverage);
      bno.reference = !bn_no_ref;
      bno.embree = !bn_no_embree;
      ptp::run_bench(bno);
    } else if (*tables) {
      if (tables_measured) {
        if (!tm_rows.empty()) tmo.rows = ptp::sweep::parse_int_list("--rows", tm_rows);
        tmo.json = to.json;
        tmo.quiet = to.quiet;
        ptp::run_tables_measured(tmo);
      } else {
        for (const char* f : {"--rows", "--dmin-scale", "--human", "--aircraft", "--uts-method"})
          if (tables->count(f)) throw ptp::Error(std::string(f) + " needs --measured");
        ptp::run_tables(to);
      }
    } else if (*sweep) {
      if (sweep->count("--jobs") && sweep_jobs < 1)
        throw ptp::Error("--jobs must be at least 1 (got " + std::to_string(sweep_jobs) + ")");
      so.jobs = sweep_jobs;
      if (!so.collect.empty()) return ptp::sweep::collect(so.collect, {}, so.quiet) ? 1 : 0;
      return ptp::sweep::run(so);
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

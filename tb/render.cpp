#include "tb/render.hpp"

#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <sstream>

#include <glm/geometric.hpp>

#include "host/cull.hpp"
#include "host/remesh.hpp"
#include "host/uts_file.hpp"
#include "host/uts_reeval.hpp"
#include "models/bus/bus_spec.hpp"
#include "models/bus/frame_timing.hpp"
#include "models/cycle/cycle_model.hpp"
#include "models/cycle/input_port.hpp"
#include "models/fast/fast_model.hpp"
#include "models/util/atomic_file.hpp"
#include "models/util/cpu_time.hpp"
#include "models/util/error.hpp"
#include "tb/compare.hpp"
#include "tb/image.hpp"
#include "tb/two_pass.hpp"

namespace ptp {

namespace {
nlohmann::json vec(const glm::dvec3& v) { return {v.x, v.y, v.z}; }

nlohmann::json mesh_load_json(const host::LoadReport& l) {
  return {{"vertices_read", l.vertices_read},         {"faces_read", l.faces_read},
          {"triangles", l.triangles},                 {"dropped_degenerate", l.dropped_degenerate},
          {"dropped_duplicate", l.dropped_duplicate}, {"dropped_invalid", l.dropped_invalid},
          {"unreferenced_vertices", l.unreferenced_vertices}};
}

nlohmann::json formats_json() {
  nlohmann::json f = nlohmann::json::array();
  for (const dp::Format& x : dp::ALL_FORMATS)
    f.push_back({{"name", x.name}, {"signed", x.is_signed}, {"int_bits", x.int_bits},
                 {"frac_bits", x.frac_bits}, {"width", x.width()}});
  return f;
}
}  // namespace

host::MultiScene prepare_for(const RenderOptions& opt, const host::CameraSpec& cam) {
  if (!opt.uts.empty()) {
    host::MultiScene ms;
    host::SceneObject ob;
    ob.levels.push_back(host::read_uts(opt.uts));
    ob.levels[0].name = opt.uts + " (" + ob.levels[0].name + ")";
    ob.name = ob.levels[0].name;
    ob.bounds = ms.bounds = ob.levels[0].bounds;
    ms.d_min = ob.levels[0].uts.d_min;
    ms.prep_seconds = ob.levels[0].prep_seconds;
    ms.objects.push_back(std::move(ob));
    return ms;
  }
  return host::prepare_objects(opt.objects.empty() ? std::vector<host::SceneOptions>{opt.scene} : opt.objects, cam,
                               opt.levels, opt.scene.d_min);
}

namespace {
// A frame's camera as render() places it: the default for the scene's bounds and D_min, then
// --eye, --view, --look-at; and the frame options and culling tests for it.
host::CameraSpec frame_camera(const RenderOptions& opt, const host::Bounds& b, double d_min) {
  host::CameraSpec cam = opt.cam;
  host::place_default_camera(b, d_min, cam);
  if (opt.eye) cam.eye = *opt.eye;
  if (opt.view) cam.view = *opt.view;
  else if (opt.look_at) cam.view = *opt.look_at - cam.eye;
  else if (opt.eye) cam.view = b.centre() - cam.eye;
  return cam;
}
host::FrameOptions frame_options(const RenderOptions& opt, double d_min) {
  host::FrameOptions fo;
  fo.near = opt.near ? *opt.near : d_min / 8.0;
  fo.k_max = opt.k_max;
  fo.coverage_exact = opt.coverage == "exact";
  return fo;
}
host::CullOptions cull_options(const RenderOptions& opt) {
  host::CullOptions c;
  c.frustum = opt.cull;
  c.backface = opt.cull && opt.cull_backface;
  return c;
}

void check_output_dir(const std::string& path) {
  const std::size_t slash = path.find_last_of('/');
  const std::string dir = slash == std::string::npos ? "." : (slash == 0 ? "/" : path.substr(0, slash));
  if (::access(dir.c_str(), W_OK | X_OK) != 0)
    throw Error("cannot write " + path + ": directory '" + dir + "': " + std::strerror(errno));
}
}  // namespace

RenderResult render(const RenderOptions& opt, const host::MultiScene* pre, host::DepthPyramid* carry) {
  const auto t0 = std::chrono::steady_clock::now();
  if (opt.model != "fast" && opt.model != "tlm" && opt.model != "cycle" && opt.model != "rtl")
    throw Error("unknown --model '" + opt.model + "' (choose fast, tlm, cycle or rtl)");
  // cycle, and rtl (the cycle model with the blocks of hw/rtl/ as Verilated RTL): clock by clock
  const bool clocked = opt.model == "cycle" || opt.model == "rtl";
  const bool timed = opt.model != "fast";
  bus::BusSpec bus_spec;
  bus::TimingOptions to;
  if (timed) {  // validate the bus and timing before any heavy work
    bus_spec = bus::load_bus(opt.bus);
    to.timing = bus::parse_timing(opt.timing);
    if (!(opt.quantum_ns > 0)) throw Error("--quantum-ns must be positive");
    if (!(opt.frame_ms > 0)) throw Error("--frame-ms must be positive");
    if (!(opt.clock_mhz > 0) || !std::isfinite(opt.clock_mhz)) throw Error("--clock-mhz must be positive");
    if (opt.units < 1 || opt.units > 16) throw Error("--units must lie in 1..16");
    to.quantum_ns = opt.quantum_ns;
    to.frame_budget_ms = opt.frame_ms;
    to.clock_mhz = opt.clock_mhz;
    to.units = opt.units;
  }
  if (!opt.vcd.empty() && !clocked) throw Error("--vcd needs --model cycle (or rtl)");
  if (opt.threads < 0) throw Error("--threads must be >= 0 (0 = one per core)");
  validate_exact_options(opt);
  if (!(opt.occlusion_readback_factor >= 0.0) || !std::isfinite(opt.occlusion_readback_factor))
    throw Error("--occlusion-defer must be a non-negative number of read-backs");
  // Outputs are written at the end, each whole (write_file_atomic); an output whose directory
  // cannot take a file fails here, before any of them is written (docs/robustness.md).
  for (const std::string* out : {&opt.png, &opt.fb, &opt.json, &opt.dump_uts, &opt.vcd})
    if (!out->empty()) check_output_dir(*out);
  if (opt.near && (!std::isfinite(*opt.near) || *opt.near < 0))
    throw Error("--near must be a non-negative distance (got " + std::to_string(*opt.near) + ")");
  host::CameraSpec cam = opt.cam;
  // Validate the camera before any heavy work.
  host::make_frame(cam, host::ObjectTransform{}, host::FrameOptions{0.0, opt.k_max, 0.0});

  if (!opt.uts.empty() && !opt.scene.mesh.empty()) throw Error("give --mesh or --uts, not both");
  if (!opt.objects.empty() && (!opt.uts.empty() || !opt.scene.mesh.empty()))
    throw Error("give --scene or --mesh/--uts, not both");
  if (opt.levels < 1 || opt.levels > 6) throw Error("--levels must lie in 1..6 (got " + std::to_string(opt.levels) + ")");
  // The scene: one object (--uts, --mesh, the default) or several (--scene), each at opt.levels
  // levels of detail, sharing D_min, gamma and M.
  host::MultiScene own;
  if (!pre) own = prepare_for(opt, cam);
  const host::MultiScene& ms = pre ? *pre : own;
  const host::PreparedScene& sc = ms.objects[0].levels[0];  // the first object: its UTS summary
  cam = frame_camera(opt, ms.bounds, ms.d_min);
  host::FrameOptions fo = frame_options(opt, ms.d_min);
  // One draw per object: its level of detail for the distance, its frame registers (h and the
  // plane normals in its own grid), and the chunks it needs (host/cull.hpp).
  struct Draw {
    std::size_t object = 0;
    int level = 0;
    double distance = 0.0;
    const host::PreparedScene* lv = nullptr;
    host::Frame fr;
    host::CulledStream culled;
  };
  std::vector<Draw> draws;
  const host::CullOptions cull_opt = cull_options(opt);
  const int S_axis = host::supersample_per_axis(cam.n_sub);
  for (std::size_t i = 0; i < ms.objects.size(); ++i) {
    const host::SceneObject& ob = ms.objects[i];
    Draw d;
    d.object = i;
    d.distance = host::distance_to_box(cam.eye, ob.bounds);
    d.level = opt.cull ? host::choose_level(d.distance, ms.d_min, S_axis, int(ob.levels.size())) : 0;
    d.lv = &ob.levels[std::size_t(d.level)];
    fo.object_radius = d.lv->stream.radius;
    d.fr = host::make_frame(cam, d.lv->stream.xf, fo);
    draws.push_back(std::move(d));
  }
  // One t scale for the frame: t in units of the finest grid step, so level k (grid step 2^k dl)
  // shifts 2k bits less. A single draw keeps its own shift.
  int t_common = 0;
  for (const Draw& d : draws) t_common = std::max(t_common, d.fr.regs.t_shift + 2 * d.level);
  for (Draw& d : draws) {
    d.fr.regs.t_shift = t_common - 2 * d.level;
    d.culled = host::cull_chunks(d.lv->stream, d.fr, fo.near, cull_opt);
  }
  const host::Frame& fr = draws[0].fr;
  host::CullStats cs;
  for (const Draw& d : draws) cs += d.culled.stats;
  if (draws.size() > 1 && (!opt.reference.empty() || !opt.compare_to.empty() || opt.peer_speed > 0))
    throw Error("--reference, --compare and --peer-speed take one object (not a --scene of several)");

  RenderResult rr;
  rr.fb.reset(cam.width, cam.height, fr.S);
  rr.fb.t_shift = t_common;
  rr.fb.delta_l = ms.objects[0].levels[0].stream.xf.delta_l;
  // Occlusion culling (host/occlusion.hpp): pass 1 the chunks the previous frame's pyramid does
  // not hide (a first frame: a cheap occluder set), pass 2 those pass 1's own depth does not hide.
  host::OcclusionOptions occ_opt;
  occ_opt.enabled = opt.cull && opt.occlusion;
  occ_opt.readback_bytes = uint64_t(rr.fb.key.size()) * 8;
  occ_opt.readback_factor = opt.occlusion_readback_factor;
  std::vector<host::OcclusionDraw> occ_draws;
  for (const Draw& d : draws) occ_draws.push_back({&d.lv->stream, &d.fr.regs, &d.culled});
  host::TwoPassPlan plan(occ_draws, carry, occ_opt);
  // The frame: the functional pipeline (fast, tlm) or the SystemC modules clock by clock (cycle),
  // pass by pass (occlusion) and draw by draw (objects).
  fast::Result res;
  cycle::Result cyc;       // cycle: the first run's details, counters and cycles summed over all runs
  uint64_t pipeline_cycles = 0;
  uint32_t passes = 1;     // frame-buffer bands (docs/hw.md)
  uint64_t pass_cycles[2] = {0, 0};
  dp::Counters pass_counters[2];
  std::vector<bus::FrameTiming> cosim_runs;  // cycle: one co-simulated transfer per run
  uint64_t cycle_runs = 0;
  cycle::Options co;
  if (clocked) {
    bus::elaborate();  // both SystemC tops are built before the first sc_start
    co.units = opt.units;
    co.lanes = opt.model == "rtl" ? 1 : opt.lanes;  // (the RTL has one splitter lane)
    co.rtl = opt.model == "rtl";
    co.clock_mhz = opt.clock_mhz;
    co.vcd = opt.vcd;
    co.vcd_from = opt.vcd_from;
    co.vcd_to = opt.vcd_to;
    co.vcd_modules = opt.vcd_modules;
    co.bus = &bus_spec;  // co-simulation: the bus model's FIFO feeds the decoders (docs/bus.md)
    co.bus_timing = to;
  } else {
    // A frame larger than the on-chip frame-buffer RAM is rendered in bands of whole even rows,
    // the stream replayed for each (docs/hw.md): the same passes as the cycle model.
    const uint32_t ws = uint32_t(rr.fb.ws()), hs = uint32_t(rr.fb.hs());
    const uint32_t rows = std::min<uint32_t>(hs, (cycle::fb_capacity_samples() / ws) & ~1u);
    passes = rows ? (hs + rows - 1) / rows : 1;
  }
  for (int pass = 1; pass <= 2; ++pass) {
    if (pass == 2) {
      if (!plan.needs_second_pass()) break;
      plan.plan_second_pass(rr.fb);  // the mid-frame read-back's pyramid
    }
    dp::Counters& pc = pass_counters[pass - 1];
    uint64_t strips = 0, chunks = 0;
    for (std::size_t i = 0; i < draws.size(); ++i) {  // every object into the one frame buffer (the min-key rule)
      const dp::StreamView v = plan.view(i, pass);
      for (uint64_t k = 0; k < v.n_chunks; ++k) strips += v.chunks[k].strips;
      chunks += v.n_chunks;
      if (v.n_chunks == 0) continue;
      if (clocked) {
        // Each draw of each pass is one hardware frame with its own registers and stream; the
        // host merges its read-back into the frame by the frame buffer's min-key rule.
        if (cycle_runs > 0) co.vcd.clear();  // the VCD holds the first run
        FrameBuffer part;
        part.reset(cam.width, cam.height, fr.S);
        const cycle::Result r = cycle::run(draws[i].fr.regs, v, part, co);
        merge_min(rr.fb, part);
        if (cycle_runs++ == 0) cyc = r;
        else {
          cyc.cycles += r.cycles;
          cyc.cycles_stream += r.cycles_stream;
          cyc.cycles_readback += r.cycles_readback;
          cyc.port_bytes += r.port_bytes;
          cyc.port_empty_cycles += r.port_empty_cycles;
          cyc.port_stall_cycles += r.port_stall_cycles;
          cyc.wall_seconds += r.wall_seconds;
          cyc.cpu_seconds += r.cpu_seconds;
          for (std::size_t s = 0; s < cyc.stages.size() && s < r.stages.size(); ++s) cyc.stages[s] += r.stages[s];
        }
        pc.add(r.counters);
        res.seconds += r.wall_seconds;
        res.threads = 1;
        passes = r.passes;
        // co-simulated: the hardware's demand, as the bus model accounts it
        pass_cycles[pass - 1] += r.cosim ? r.bus.pipeline_cycles : r.cycles_stream;
        if (r.cosim) cosim_runs.push_back(r.bus);
      } else {
        const fast::Result r = fast::run(draws[i].fr.regs, v, rr.fb, opt.threads);
        pc.add(r.counters);
        res.seconds += r.seconds;
        res.cpu_seconds += r.cpu_seconds;
        res.threads = r.threads;
      }
    }
    res.counters.add(pc);
    if (!clocked) {
      // The pipeline's cycle cost (tlm): one strip vertex per clock per processor (so a strip
      // start costs two clocks more than a step), a split's children issued `lanes` per clock,
      // plus the pipeline's fill. It leaves out the frame-buffer write conflicts of splits (see
      // docs/benchmarks.md for the error against --model cycle).
      const uint64_t lanes = uint64_t(std::max(1, opt.lanes));
      const uint64_t child_cycles = (pc.split_children + lanes - 1) / lanes;
      constexpr uint64_t FILL = 7;  // measured on the cycle model: cycles - vertices at N_sub = 1
      // the decoder block: about 1.7 clocks per chunk (descriptor, window fill; measured on the
      // cycle model, docs/bus.md)
      const uint64_t work = pc.triangles_in + 2 * strips - pc.triangles_split + child_cycles + (17 * chunks + 9) / 10;
      pass_cycles[pass - 1] = ((work + uint64_t(opt.units) - 1) / uint64_t(opt.units) + FILL) * passes;
    }
    pipeline_cycles += pass_cycles[pass - 1];
  }
  if (clocked && cycle_runs == 0) {  // nothing to draw: one empty hardware frame
    cyc = cycle::run(fr.regs, plan.view(0, 1), rr.fb, co);
    if (cyc.cosim) cosim_runs.push_back(cyc.bus);
    passes = cyc.passes;
    pipeline_cycles = cyc.cosim ? cyc.bus.pipeline_cycles : cyc.cycles_stream;
    cycle_runs = 1;
  }
  if (clocked) {
    cyc.counters = res.counters;
    cyc.cosim = !cosim_runs.empty();
  }
  // What occlusion culling kept off the bus leaves the cull statistics' "sent".
  const host::OcclusionStats& os = plan.stats();
  cs.chunks_sent -= os.chunks_occluded;
  cs.triangles_sent -= os.triangles_occluded;
  cs.bits_sent -= os.bits_occluded;
  cs.strips_sent = os.strips_pass1 + os.strips_pass2;
  const dp::Counters& c = res.counters;
  bus::FrameTiming ft;
  const uint64_t fb_bytes = uint64_t(rr.fb.key.size()) * 8;
  const double host_model_s = host::modelled_host_seconds(os, rr.fb.key.size(), clocked ? cycle_runs : 0);
  if (timed) {
    // The bus carries the encoded stream down and the frame buffer up; the processor consumes
    // at its measured (cycle) or modelled (tlm) rate. Each occlusion pass is one such transfer
    // (cycle: each run); pass 2 waits for pass 1's read-back and the host's pyramid and tests.
    auto transfer = [&](int pass, double budget_ms) {
      uint64_t port_bytes = 0;  // the chunks sent as the processor's input packets (docs/hw.md), once per band
      for (std::size_t i = 0; i < draws.size(); ++i) port_bytes += cycle::port_bytes(plan.view(i, pass));
      bus::TimingOptions t = to;
      t.frame_budget_ms = budget_ms;
      const dp::Counters& k = pass_counters[pass - 1];
      t.triangles_per_clock =
          pass_cycles[pass - 1] ? double(k.triangles_in) / double(pass_cycles[pass - 1]) / opt.units : 0.0;
      // the pipeline consumes the packets: their bytes per triangle, not the raw stream's
      t.bits_per_triangle = k.triangles_in ? 8.0 * double(port_bytes) / double(k.triangles_in) : 0.0;
      return bus::simulate_frame(bus_spec, std::max<uint64_t>(1, port_bytes * passes), fb_bytes, t);
    };
    // the frame's figures (both passes): packet bytes per triangle, triangles per clock
    uint64_t port_total = 0;
    for (int pass = 1; pass <= (os.second_pass ? 2 : 1); ++pass)
      for (std::size_t i = 0; i < draws.size(); ++i) port_total += cycle::port_bytes(plan.view(i, pass));
    to.bits_per_triangle = c.triangles_in ? 8.0 * double(port_total) / double(c.triangles_in) : 0.0;
    to.triangles_per_clock = pipeline_cycles ? double(c.triangles_in) / double(pipeline_cycles) / opt.units : 0.0;
    if (cosim_runs.size() == 1 && host_model_s == 0.0) {
      ft = cosim_runs[0];  // the bus and the modules ran as one simulation
    } else if (!cosim_runs.empty()) {  // ... run by run
      ft = cosim_runs[0];
      for (std::size_t k = 1; k < cosim_runs.size(); ++k) ft = chain_frames(ft, &cosim_runs[k], 0.0, opt.frame_ms);
      ft = chain_frames(ft, nullptr, host_model_s, opt.frame_ms);
    } else if (!os.second_pass) {
      ft = transfer(1, opt.frame_ms);
      if (host_model_s > 0) ft = chain_frames(ft, nullptr, host_model_s, opt.frame_ms);
    } else {
      const bus::FrameTiming a = transfer(1, opt.frame_ms);
      const double left_ms = opt.frame_ms - 1e3 * (a.frame_seconds + host_model_s);
      const bus::FrameTiming b = transfer(2, std::max(left_ms, 1e-6));
      ft = chain_frames(a, &b, host_model_s, opt.frame_ms);
    }
  }
  if (carry) {  // the next frame's pyramid, from this frame's read-back
    if (occ_opt.enabled) *carry = host::build_pyramid(rr.fb);
    else *carry = host::DepthPyramid{};
  }

  nlohmann::json j;
  j["model"] = opt.model;
  j["scene"] = sc.name;
  j["width"] = cam.width;
  j["height"] = cam.height;
  j["supersample"] = cam.n_sub;
  j["supersample_per_axis"] = fr.S;
  j["camera"] = {
      {"world", {{"eye", vec(cam.eye)}, {"view", vec(fr.f_w)}, {"up", vec(fr.y_w)}, {"right", vec(fr.z_w)},
                 {"fov_deg", cam.fov_deg}, {"fov_v_deg", fr.fov_v_deg}}},
      {"object", {{"eye", vec(fr.h_o)}, {"view", vec(fr.f_o)}, {"up", vec(fr.y_o)}, {"right", vec(fr.z_o)},
                  {"units", "grid (delta_l)"}}},
      {"object_to_world", {{"origin", vec(sc.stream.xf.origin)}, {"delta_l", sc.stream.xf.delta_l},
                           {"rotation", "identity"}}},
      {"p_sub", fr.p_sub},
      {"rays", "sample (col,row) of the W*S x H*S grid, row 0 at the top: direction = view + "
               "(col+0.5-W*S/2)*p_sub*right + (H*S/2-row-0.5)*p_sub*up, from eye"}};
  j["uts"] = uts_summary(sc);
  if (sc.from_file)
    j["mesh_load"] = mesh_load_json(sc.load);
  j["fixed_point"] = {{"formats", formats_json()}, {"t_shift", fr.regs.t_shift}, {"k_max", fr.regs.k_max},
                      {"l_near_raw", fr.regs.l_near}, {"coverage_exact", fr.regs.coverage_exact}};
  j["coverage"] = fr.regs.coverage_exact ? "exact" : "bbox";
  j["near"] = fo.near;
  j["triangles_in"] = c.triangles_in;
  j["triangles_processed"] = c.triangles_processed();
  j["triangles_culled"] = {{"near", c.culled_near},
                           {"degenerate", c.culled_degenerate},
                           {"frustum", cs.triangles_frustum},
                           {"backface", cs.triangles_backface},
                           {"occlusion", os.triangles_occluded}};
  j["cull"] = {{"frustum", cull_opt.frustum},
               {"backface", cull_opt.backface},
               {"backface_applied", cs.backface_applied},
               {"closed_surface", sc.stream.closed},
               {"chunks", cs.chunks},
               {"chunks_sent", cs.chunks_sent},
               {"chunks_frustum", cs.chunks_frustum},
               {"chunks_backface", cs.chunks_backface},
               {"chunks_occlusion", os.chunks_occluded},
               {"chunks_unencoded", cs.chunks_unencoded},
               {"triangles_unencoded", cs.triangles_unencoded},
               {"triangles_stream", cs.triangles},
               {"triangles_sent", cs.triangles_sent},
               {"sent_fraction", cs.triangles ? double(cs.triangles_sent) / double(cs.triangles) : 0.0},
               {"stream_bytes", cs.bytes()},
               {"stream_bytes_sent", cs.bytes_sent()}};
  j["bus_bytes_saved"] = (cs.bytes() - cs.bytes_sent()) * passes;
  j["occlusion"] = {{"enabled", os.enabled},
                    {"pass1_from", !os.enabled ? "-" : (os.previous ? "previous frame" : "occluder pass (first frame)")},
                    {"second_pass", os.second_pass},
                    {"second_pass_declined", os.second_pass_declined},
                    {"chunks_pass1", os.chunks_pass1},
                    {"chunks_pass2", os.chunks_pass2},
                    {"chunks_occluded", os.chunks_occluded},
                    {"triangles_pass1", os.triangles_pass1},
                    {"triangles_pass2", os.triangles_pass2},
                    {"triangles_occluded", os.triangles_occluded},
                    {"bytes_saved", (os.bits_occluded + 7) / 8 * passes},
                    {"readbacks", os.second_pass ? 2 : 1},
                    {"readback_bytes_extra", os.second_pass ? fb_bytes : 0},
                    {"pyramid_cells", os.pyramid_cells},
                    {"chunk_tests", os.chunk_tests},
                    {"footprints", os.footprints},
                    {"host_seconds_measured", os.host_seconds},
                    {"host_seconds_modelled", host_model_s}};
  j["levels"] = opt.levels;
  {
    nlohmann::json objs = nlohmann::json::array();
    for (const Draw& d : draws) {
      const host::CullStats& o = d.culled.stats;
      objs.push_back({{"name", ms.objects[d.object].name},
                      {"distance", d.distance},
                      {"level", d.level},
                      {"level_triangles", o.triangles},
                      {"level0_triangles", ms.objects[d.object].levels[0].stream.stats.triangles},
                      {"triangles_sent", o.triangles_sent},
                      {"triangles_frustum", o.triangles_frustum},
                      {"triangles_backface", o.triangles_backface},
                      {"stream_bytes_sent", o.bytes_sent()},
                      {"t_shift", d.fr.regs.t_shift},
                      {"delta_l", d.lv->stream.xf.delta_l}});
    }
    j["objects"] = objs;
  }
  j["triangles_split"] = c.triangles_split;
  j["split_children"] = c.split_children;
  j["split_limited"] = c.split_limited;
  j["max_split_depth"] = c.max_depth;
  j["vertices_stage1"] = c.vertices_stage1;
  j["hits"] = c.hits;
  j["off_screen"] = c.off_screen;
  j["exact_rejected"] = c.exact_rejected;
  j["samples_written"] = rr.fb.samples_written();
  j["samples_total"] = rr.fb.key.size();
  // Every run-time saturation of a fixed-point format, by stage (docs/robustness.md): t (eq. 10)
  // and the ray indices N_z, N_y (eqs. 4, 6). The other formats cannot overflow (docs/formats.md).
  j["overflow_count"] = c.t_saturations + c.index_saturations;
  j["overflow_by_stage"] = {{"t", c.t_saturations}, {"index", c.index_saturations}};
  j["fb_sha256"] = fb_sha256(rr.fb);
  j["model_seconds"] = res.seconds;
  if (opt.model == "fast") j["model_cpu_seconds"] = res.cpu_seconds;
  j["threads"] = res.threads;
  j["triangles_per_second"] = res.seconds > 0 ? double(c.triangles_in) / res.seconds : 0.0;
  if (timed) {
    j["bus"] = ft.bus;
    j["timing"] = opt.timing;
    j["bus_bytes"] = ft.bus_bytes;
    j["bits_per_triangle"] = to.bits_per_triangle;
    j["bus_seconds"] = ft.bus_seconds;
    j["pipeline_cycles"] = pipeline_cycles;
    j["fb_passes"] = passes;
    j["pipeline_seconds"] = double(pipeline_cycles) / (opt.clock_mhz * 1e6);
    j["frame_seconds"] = ft.frame_seconds;
    j["fps"] = ft.fps;
    j["meets_frame_budget"] = ft.meets_frame_budget;
    j["frame_budget_ms"] = opt.frame_ms;
    j["bound_by"] = ft.bound_by;
    j["bus_utilisation"] = ft.bus_utilisation;
    j["bus_detail"] = bus::to_json(ft);
    j["clock_mhz"] = opt.clock_mhz;
    j["units"] = opt.units;
  }
  if (clocked) {
    nlohmann::json stages = nlohmann::json::array();
    for (const auto& st : cyc.stages)
      stages.push_back({{"name", st.name}, {"in", st.in}, {"out", st.out}, {"stall", st.stall}, {"idle", st.idle},
                        {"utilisation", st.utilisation}});
    j["cycle"] = {{"cycles", cyc.cycles},
                  {"cycles_stream", cyc.cycles_stream},
                  {"cycles_readback", cyc.cycles_readback},
                  {"cycles_per_triangle", cyc.cycles_per_triangle()},
                  {"passes", cyc.passes},
                  {"runs", cycle_runs},
                  {"fb_ram_bits", cyc.fb_ram_bits},
                  {"lanes", cyc.lanes},
                  {"stages", stages},
                  {"elaboration_seconds", cyc.elaboration_seconds},
                  {"vcd_bytes", cyc.vcd_bytes},
                  {"cosim", cyc.cosim},
                  {"port_bytes", cyc.port_bytes},
                  {"port_empty_cycles", cyc.port_empty_cycles},
                  {"port_stall_cycles", cyc.port_stall_cycles},
                  {"wall_seconds", cyc.wall_seconds},
                  {"cpu_seconds", cyc.cpu_seconds}};  // (the simulation's, this thread)
    if (!opt.vcd.empty()) j["vcd"] = opt.vcd;
    if (!cyc.rtl_blocks.empty()) {  // --model rtl: which blocks ran as RTL (the rest as SystemC)
      std::string names;
      for (const std::string& b : cyc.rtl_blocks) names += (names.empty() ? "" : " ") + b;
      j["rtl_blocks"] = names;
    }
  }

  // --reference / --compare / --peer-speed: Embree (tb/compare.hpp); a reference replaces rr.fb
  const nlohmann::json exact_j = exact_hook(opt, *draws[0].lv, fr, rr.fb);
  for (auto it = exact_j.begin(); it != exact_j.end(); ++it) j[it.key()] = it.value();
  if (!opt.png.empty()) {
    write_png(shade(rr.fb, sc.stream.xf.rot, fr.f_w, fr.y_w, fr.z_w), opt.png);
    j["png"] = opt.png;
  }
  if (!opt.fb.empty()) {
    write_fb_file(rr.fb, opt.fb);
    j["fb"] = opt.fb;
  }
  if (!opt.dump_uts.empty()) {
    if (draws.size() != 1) throw Error("--dump-uts takes one object (not a --scene of several)");
    host::dump_uts_ply(draws[0].lv->stream.view(), draws[0].lv->stream.xf, opt.dump_uts);
    j["dump_uts"] = opt.dump_uts;
  }
  j["wall_seconds"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (!opt.json.empty())
    write_file_atomic(opt.json, [&](std::ostream& out) { out << j.dump(2) << "\n"; });
  rr.summary = std::move(j);
  return rr;
}

namespace {
// FILE.png -> FILE_0007.png; a path with a printf pattern (%d, %04d) takes the frame number there.
std::string frame_path(const std::string& path, int f) {
  if (path.empty()) return path;
  const std::size_t pc = path.find('%');
  if (pc != std::string::npos) {
    char buf[4096];
    std::snprintf(buf, sizeof buf, path.c_str(), f);
    return buf;
  }
  char num[16];
  std::snprintf(num, sizeof num, "_%04d", f);
  const std::size_t dot = path.find_last_of('.');
  const std::size_t slash = path.find_last_of('/');
  if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) return path + num;
  return path.substr(0, dot) + num + path.substr(dot);
}

void check_frame_pattern(const std::string& path, const char* flag) {
  const std::size_t pc = path.find('%');
  if (pc == std::string::npos) return;
  std::size_t i = pc + 1;
  while (i < path.size() && (std::isdigit((unsigned char)path[i]) || path[i] == '0')) ++i;
  if (i >= path.size() || path[i] != 'd' || path.find('%', i) != std::string::npos)
    throw Error(std::string(flag) + ": a frame pattern must hold exactly one %d (got '" + path + "')");
}
}  // namespace

nlohmann::json render_sequence(const RenderOptions& opt) {
  const auto t0 = std::chrono::steady_clock::now();
  if (opt.frames < 1 || opt.frames > 100000) throw Error("--frames must lie in 1..100000 (got " + std::to_string(opt.frames) + ")");
  check_frame_pattern(opt.png, "--png");
  check_frame_pattern(opt.fb, "--fb");
  std::vector<host::SceneOptions> objs = opt.objects.empty() ? std::vector<host::SceneOptions>{opt.scene} : opt.objects;
  bool dynamic = false;
  for (const auto& o : objs) dynamic = dynamic || o.deform.amplitude > 0;
  if (dynamic && !opt.uts.empty()) throw Error("a .uts stream cannot deform (give --mesh or --scene)");
  host::MultiScene fixed;
  if (!dynamic) fixed = prepare_for(opt, opt.cam);
  // One deforming object at one level: prepared once, re-evaluated each frame (host/uts_reeval.hpp)
  // unless --reprepare; otherwise (several objects, levels, the grid UTS) prepared anew each frame.
  std::unique_ptr<host::DynamicScene> dyn;
  std::string reeval_off;
  if (dynamic && !opt.reprepare) {
    if (!opt.objects.empty()) reeval_off = "a --scene is prepared anew each frame";
    else if (opt.levels != 1) reeval_off = "levels of detail are prepared anew each frame";
    else {
      host::SceneOptions so = objs[0];
      so.deform.phase = 0.0;
      dyn = std::make_unique<host::DynamicScene>(so, opt.cam);
      if (!dyn->reevaluable()) {
        reeval_off = "the near-equilateral UTS (--uts-method grid) is prepared anew each frame";
        dyn.reset();
      }
    }
  }
  nlohmann::json per = nlohmann::json::array();
  double model_s = 0, prep_s = dynamic ? 0.0 : fixed.prep_seconds, frame_s = 0, reeval_s = 0;
  std::size_t reeval_frames = 0, stretched = 0, split = 0;
  uint64_t sent = 0, stream = 0, bytes_sent = 0;
  host::DepthPyramid carry;  // occlusion: the previous frame's read-back
  for (int f = 0; f < opt.frames; ++f) {
    const auto tf = std::chrono::steady_clock::now();
    RenderOptions o = opt;
    o.png = frame_path(opt.png, f);
    o.fb = frame_path(opt.fb, f);
    o.json.clear();
    o.dump_uts.clear();
    if (!opt.camera_path.empty()) {
      const host::CameraKey k = host::camera_at(opt.camera_path, f);
      o.eye = k.eye;
      o.look_at = k.look_at;
      o.view.reset();
    }
    host::MultiScene moving;
    host::ReevalReport rv;
    if (dyn) {  // frame 0: the preparation itself; then re-evaluated
      // The chunks this frame's camera culls (render's tests) are not encoded; what needs every
      // triangle (the exact models, Embree) gets the whole surface's stream as well.
      host::FrameCull fc;
      const double d_min = dyn->prepared().uts.d_min;
      if (opt.cull) {
        fc.whole = !opt.reference.empty() || !opt.compare_to.empty() || opt.peer_speed > 0;
        fc.cull = [&o, d_min](const host::Bounds& b, const host::ObjectTransform& xf, double radius, bool closed,
                              int orientation) -> std::optional<host::ChunkCull> {
          host::FrameOptions fo = frame_options(o, d_min);
          fo.object_radius = radius;
          return host::ChunkCull(host::make_frame(frame_camera(o, b, d_min), xf, fo), fo.near, cull_options(o), closed,
                                 orientation);
        };
      }
      host::SceneObject ob;
      if (f == 0) ob.levels.push_back(dyn->prepared());
      else ob.levels.push_back(dyn->frame(double(f) / double(opt.frames), &rv, unsigned(opt.threads), &fc));
      ob.name = ob.levels[0].name;
      ob.bounds = moving.bounds = ob.levels[0].bounds;
      moving.d_min = ob.levels[0].uts.d_min;
      moving.prep_seconds = ob.levels[0].prep_seconds;
      moving.objects.push_back(std::move(ob));
      prep_s += moving.prep_seconds;
      if (f > 0) {
        reeval_s += rv.seconds;
        ++reeval_frames;
        stretched += rv.stretched_triangles;
        split += rv.split_triangles;
      }
    } else if (dynamic) {
      for (auto& ob : objs) ob.deform.phase = double(f) / double(opt.frames);
      if (opt.objects.empty()) o.scene = objs[0];
      else o.objects = objs;
      moving = prepare_for(o, o.cam);
      prep_s += moving.prep_seconds;
    }
    const RenderResult r = render(o, dynamic ? &moving : &fixed, &carry);
    const nlohmann::json& j = r.summary;
    nlohmann::json e = {{"frame", f},
                        {"eye", j["camera"]["world"]["eye"]},
                        {"fb_sha256", j["fb_sha256"]},
                        {"triangles_stream", j["cull"]["triangles_stream"]},
                        {"triangles_in", j["triangles_in"]},
                        {"sent_fraction", j["cull"]["sent_fraction"]},
                        {"occlusion", j["occlusion"]},
                        {"samples_written", j["samples_written"]},
                        {"prep_seconds", dynamic ? moving.prep_seconds : 0.0},
                        {"model_seconds", j["model_seconds"]},
                        {"objects", j["objects"]}};
    if (j.contains("model_cpu_seconds")) e["model_cpu_seconds"] = j["model_cpu_seconds"];
    for (const char* k : {"bus_bytes", "frame_seconds", "fps", "meets_frame_budget", "bound_by", "png", "fb", "peer_speed"})
      if (j.contains(k)) e[k] = j[k];
    if (dyn && f > 0) {
      e["reeval"] = {{"uts_vertices", rv.uts_vertices},
                     {"stretched_triangles", rv.stretched_triangles},
                     {"split_triangles", rv.split_triangles},
                     {"longest_edge", rv.longest_edge},
                     {"longest_edge_over_l_max", rv.longest_edge / moving.objects[0].levels[0].uts.l_max},
                     {"host_seconds", rv.seconds},
                     {"host_cpu_seconds", rv.cpu_seconds},
                     {"format_reencoded", rv.format_reencoded},
                     {"chunks_unencoded", rv.chunks_unencoded},
                     {"triangles_unencoded", rv.triangles_unencoded},
                     {"chunks_guessed_wrong", {{"encoded_then_dropped", rv.chunks_rewound},
                                               {"walked_then_sent", rv.chunks_walked_sent}}},
                     {"stages", {{"deform", rv.deform_seconds}, {"vertices", rv.vertex_seconds},
                                 {"eq1_check", rv.check_seconds}, {"split", rv.split_seconds},
                                 {"quantise", rv.quantise_seconds}, {"encode", rv.encode_seconds}}}};
      if (j.contains("peer_speed")) {
        // Host + fast model against Embree's best dynamic path on the same triangles and rays.
        const nlohmann::json& ps = j["peer_speed"];
        const double ours = rv.seconds + ps["fast_seconds"].get<double>();
        const double embree = std::min(ps["embree_dynamic_seconds"].get<double>(),
                                       ps["embree_refit_dynamic_seconds"].get<double>());
        e["dynamic_comparison"] = {{"host_seconds", rv.seconds},
                                   {"fast_seconds", ps["fast_seconds"]},
                                   {"host_plus_fast_seconds", ours},
                                   {"embree_best_dynamic_seconds", embree},
                                   {"speedup", ours > 0 ? embree / ours : 0.0},
                                   {"host_within_fast", rv.seconds <= ps["fast_seconds"].get<double>()}};
        // the same in CPU seconds of the process (the load moves wall seconds far more)
        const double ours_cpu = rv.cpu_seconds + ps["fast_cpu_seconds"].get<double>();
        const double embree_cpu = ps["embree_dynamic_cpu_seconds"].get<double>();
        e["dynamic_comparison"].update({{"host_cpu_seconds", rv.cpu_seconds},
                                        {"fast_cpu_seconds", ps["fast_cpu_seconds"]},
                                        {"embree_best_dynamic_cpu_seconds", embree_cpu},
                                        {"cpu_speedup", ours_cpu > 0 ? embree_cpu / ours_cpu : 0.0},
                                        {"host_within_fast_cpu", rv.cpu_seconds <= ps["fast_cpu_seconds"].get<double>()}});
      }
    }
    e["wall_seconds"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - tf).count();
    model_s += j["model_seconds"].get<double>();
    if (j.contains("frame_seconds")) frame_s += j["frame_seconds"].get<double>();
    sent += j["triangles_in"].get<uint64_t>();
    stream += j["cull"]["triangles_stream"].get<uint64_t>();
    bytes_sent += j["cull"]["stream_bytes_sent"].get<uint64_t>();
    if (!opt.quiet)
      std::printf("frame %d/%d: %llu of %llu triangles sent, prep %.2f s, model %.3f s%s\n", f + 1, opt.frames,
                  (unsigned long long)j["triangles_in"].get<uint64_t>(),
                  (unsigned long long)j["cull"]["triangles_stream"].get<uint64_t>(),
                  dynamic ? moving.prep_seconds : 0.0, j["model_seconds"].get<double>(),
                  o.png.empty() ? "" : (", " + o.png).c_str());
    per.push_back(std::move(e));
  }
  nlohmann::json out;
  out["frames"] = opt.frames;
  out["dynamic"] = dynamic;
  out["model"] = opt.model;
  out["per_frame"] = per;
  out["totals"] = {{"prep_seconds", prep_s},
                   {"model_seconds", model_s},
                   {"triangles_stream", stream},
                   {"triangles_sent", sent},
                   {"stream_bytes_sent", bytes_sent},
                   {"mean_prep_seconds_per_frame", dynamic ? prep_s / opt.frames : 0.0},
                   {"mean_model_seconds_per_frame", model_s / opt.frames}};
  if (dynamic) {
    out["reevaluated"] = bool(dyn);
    if (!reeval_off.empty()) out["reeval_off"] = reeval_off;
    if (opt.reprepare) out["reeval_off"] = "--reprepare";
    if (dyn) {
      out["totals"]["reeval_frames"] = reeval_frames;
      out["totals"]["mean_reeval_seconds_per_frame"] = reeval_frames ? reeval_s / double(reeval_frames) : 0.0;
      out["totals"]["stretched_triangles"] = stretched;
      out["totals"]["split_triangles"] = split;
      out["totals"]["first_prep_seconds"] = dyn->prepared().prep_seconds;
      out["totals"]["record_bytes"] = dyn->record_bytes();
    }
  }
  if (opt.model != "fast") out["totals"]["frame_seconds"] = frame_s;
  out["wall_seconds"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (!opt.json.empty()) write_file_atomic(opt.json, [&](std::ostream& os) { os << out.dump(2) << "\n"; });
  return out;
}

void apply_scene_file(const host::SceneFile& sf, RenderOptions& opt, const std::function<bool(const char*)>& given) {
  opt.objects = sf.objects;
  for (auto& o : opt.objects) {
    o.max_triangles = opt.scene.max_triangles;
    o.chunk_triangles = opt.scene.chunk_triangles;
    o.chunk_cone_deg = opt.scene.chunk_cone_deg;
    if (given("--m")) o.m = opt.scene.m;
    if (given("--gamma")) o.gamma = opt.scene.gamma;
    if (given("--dmin")) o.d_min = opt.scene.d_min;
    if (given("--offset-bits")) o.offset_bits = opt.scene.offset_bits;
  }
  if (!given("--dmin")) opt.scene.d_min = sf.d_min;
  if (!given("--levels")) opt.levels = sf.levels;
  if (!given("--frames")) opt.frames = sf.frames;
  if (sf.eye && !given("--eye")) opt.eye = *sf.eye;
  if (sf.look_at && !given("--look-at") && !given("--view")) opt.look_at = *sf.look_at;
  if (sf.up && !given("--up")) opt.cam.up = *sf.up;
  if (sf.fov_deg && !given("--fov")) opt.cam.fov_deg = *sf.fov_deg;
  if (sf.width && !given("--width")) opt.cam.width = *sf.width;
  if (sf.height && !given("--height")) opt.cam.height = *sf.height;
  if (sf.supersample && !given("--supersample")) opt.cam.n_sub = *sf.supersample;
  if (!given("--eye") && !given("--look-at")) opt.camera_path = sf.camera_path;
}

nlohmann::json uts_summary(const host::PreparedScene& sc) {
  const host::EncodeStats& st = sc.stream.stats;
  nlohmann::json u = {{"d_min", sc.uts.d_min},
                      {"gamma_rad", sc.uts.gamma},
                      {"l_max", sc.uts.l_max},
                      {"m", sc.uts.m},
                      {"delta_l", sc.uts.delta_l},
                      {"size", sc.uts.size},
                      {"n_vertex_eq16", sc.uts.n_vertex},
                      {"n_offset_eq18", sc.uts.n_offset},
                      {"area", sc.area},
                      {"n_t_eq19", sc.uts.n_t_estimate},
                      {"input_triangles", sc.input_triangles},
                      {"triangles", st.triangles + sc.stream.dropped.total_triangles()},
                      {"longest_edge", sc.longest_edge},
                      {"longest_edge_over_l_max", sc.longest_edge / sc.uts.l_max},
                      {"quantisation_max_error", sc.quant_max_error},
                      {"quantisation_rms_error", sc.quant_rms_error},
                      {"quantisation_max_error_l_max", sc.quant_max_error / sc.uts.l_max},
                      {"quantisation_rms_error_l_max", sc.quant_rms_error / sc.uts.l_max},
                      {"prep_seconds", sc.prep_seconds}};
  if (sc.from_file) {
    const host::UtsBuildReport& b = sc.build;
    u["build"] = {{"method", b.method},
                  {"grid_n", b.grid_n}, {"grid_n_mean", b.grid_n_mean}, {"grid_choice", b.grid_choice},
                  {"uniform_n_tried", b.uniform_n}, {"uniform_triangles", b.uniform_triangles},
                  {"far_input_vertices", b.far_input_vertices}, {"far_input_vertices_after", b.far_input_vertices_after},
                  {"kept_input_triangles", b.kept_input_triangles},
                  {"coarse_edge_target", b.coarse_target},
                  {"coarse_triangles", b.coarse_triangles},
                  {"coarse_refined_triangles", b.refined_coarse_triangles},
                  {"coarse_levels", b.levels},
                  {"grid_triangles", b.grid_triangles},
                  {"zigzag_faces", b.zigzag_faces},
                  {"flipped_edges", b.flipped_edges},
                  {"split_triangles", b.split_triangles},
                  {"remesh_seconds", b.remesh_seconds},
                  {"grid_seconds", b.grid_seconds},
                  {"split_seconds", b.split_seconds},
                  {"ratio_to_eq19", sc.uts.n_t_estimate > 0 ? double(sc.uts_triangles) / sc.uts.n_t_estimate : 0.0}};
    if (!b.fallback_reason.empty()) u["build"]["fallback_reason"] = b.fallback_reason;
  }
  u["stream"] = {{"coordinate_bits", sc.stream.fmt.n_v},
                 {"offset_bits", sc.stream.fmt.n_off},
                 {"strips", st.strips},
                 {"mean_strip_triangles", st.mean_strip_triangles()},
                 {"long_starts", st.long_starts},
                 {"restarts_offset", st.restarts_offset},
                 {"restarts_length", st.restarts_length},
                 {"payload_bits", st.bits},
                 {"bits_per_triangle", st.bits_per_triangle()},
                 {"residual_widths", std::vector<int>(sc.stream.fmt.res_w, sc.stream.fmt.res_w + dp::RES_CLASSES)},
                 {"reuse_code", sc.stream.fmt.reuse_code},
                 {"class_steps", std::vector<uint64_t>(st.class_steps, st.class_steps + dp::RES_CLASSES)},
                 {"bytes_in_memory", sc.stream.bytes()},
                 // a moving frame: triangles of chunks its camera culled, never encoded (not in the
                 // counts above, which are of the encoded stream)
                 {"triangles_unencoded", sc.stream.dropped.total_triangles()}};
  return u;
}

namespace {
// Progress of ptp prepare on stderr: on a terminal a bar over the stages, redrawn in place as each
// begins; otherwise one plain line for each stage that took 2 s or more; nothing when quiet.
class StageProgress {
 public:
  explicit StageProgress(bool quiet) : quiet_(quiet), tty_(isatty(STDERR_FILENO) != 0) {}
  void begin(const char* stage) {
    end_stage();
    cur_ = stage;
    t_ = std::chrono::steady_clock::now();
    cpu_t_ = cpu_now();
    main_t_ = thread_cpu_seconds();
    if (quiet_ || !tty_) return;
    static const char* order[] = {"load", "remesh", "grid", "split", "refine", "quantise", "encode", "write", "summary"};
    int k = 0;
    while (k < 9 && cur_ != order[k]) ++k;
    const int w = 24, fill = w * k / 9;
    std::fprintf(stderr, "\rprepare [%s%s] %-8s %6.1f s elapsed   ", std::string(std::size_t(fill), '#').c_str(),
                 std::string(std::size_t(w - fill), '.').c_str(), stage, since(t0_));
    std::fflush(stderr);
  }
  void done() {
    end_stage();
    cur_.clear();
    if (!quiet_ && tty_) std::fprintf(stderr, "\rprepare [%s] done     %6.1f s         \n", std::string(24, '#').c_str(), since(t0_));
  }

  static double since(std::chrono::steady_clock::time_point t) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
  }
  // Wall and CPU seconds of each stage that has ended (prepare.seconds, prepare.cpu_seconds).
  const nlohmann::json& seconds() const { return seconds_; }
  const nlohmann::json& cpu_seconds() const { return cpu_seconds_; }
  // CPU seconds of the calling thread alone: a stage whose main_thread_cpu_seconds is near its
  // cpu_seconds ran on one core (on two cores the serial part is about main - (cpu - main)).
  const nlohmann::json& main_thread_cpu_seconds() const { return main_cpu_seconds_; }

 private:
  // CPU seconds of the whole process (all threads): on a shared machine the work a stage did,
  // where its wall time also counts the others' load.
  static double cpu_now() { return process_cpu_seconds(); }
  void end_stage() {
    if (cur_.empty()) return;
    const double s = since(t_);
    seconds_[cur_] = seconds_.value(cur_, 0.0) + s;
    cpu_seconds_[cur_] = cpu_seconds_.value(cur_, 0.0) + (cpu_now() - cpu_t_);
    main_cpu_seconds_[cur_] = main_cpu_seconds_.value(cur_, 0.0) + (thread_cpu_seconds() - main_t_);
    if (quiet_ || tty_) return;
    if (s >= 2.0) std::fprintf(stderr, "prepare: %s %.1f s\n", cur_.c_str(), s);
  }
  bool quiet_, tty_;
  std::string cur_;
  nlohmann::json seconds_ = nlohmann::json::object(), cpu_seconds_ = nlohmann::json::object(),
                 main_cpu_seconds_ = nlohmann::json::object();
  double cpu_t_ = 0.0, main_t_ = 0.0;
  std::chrono::steady_clock::time_point t0_ = std::chrono::steady_clock::now(), t_ = t0_;
};
}  // namespace

nlohmann::json prepare(const PrepareOptions& opt) {
  const auto t0 = std::chrono::steady_clock::now();
  if (opt.out.empty()) throw Error("prepare needs -o FILE.uts");
  host::make_frame(opt.cam, host::ObjectTransform{}, host::FrameOptions{});  // validates
  host::SceneOptions so = opt.scene;
  so.keep_mesh = opt.distance_samples > 0;
  StageProgress progress(opt.quiet);
  so.on_stage = [&](const char* stage) { progress.begin(stage); };
  host::PreparedScene sc = host::prepare_scene(so, opt.cam);
  progress.begin("write");
  host::write_uts(sc, opt.out);
  so.on_stage = nullptr;
  nlohmann::json j;
  if (opt.distance_samples > 0) {  // against today's edge refinement of the same input
    progress.begin("distance");
    so.build.near_equilateral = false;
    const host::PreparedScene ref = host::prepare_scene(so, opt.cam);
    const host::SurfaceDistance d = host::sampled_distance(sc.uts_mesh, ref.uts_mesh, opt.distance_samples);
    const double l = sc.uts.l_max;
    j["distance_to_refined"] = {{"samples_each_way", opt.distance_samples},
                                {"refined_triangles", ref.uts_triangles},
                                {"uts_to_refined_max_l_max", d.a_to_b_max / l},
                                {"uts_to_refined_mean_l_max", d.a_to_b_mean / l},
                                {"refined_to_uts_max_l_max", d.b_to_a_max / l},
                                {"refined_to_uts_mean_l_max", d.b_to_a_mean / l},
                                {"uts_to_refined_p999_l_max", d.a_to_b_p999 / l},
                                {"refined_to_uts_p999_l_max", d.b_to_a_p999 / l},
                                {"two_sided_max_l_max", d.max() / l}};
    sc.uts_mesh = host::Mesh{};
  }
  progress.begin("summary");
  j["scene"] = sc.name;
  j["out"] = opt.out;
  j["uts"] = uts_summary(sc);
  {  // where the bits go, per triangle: the payload's fields, then what the input packets add
    const host::StreamBitCounts n = host::stream_bit_counts(sc.stream.view());
    const double tris = double(std::max<uint64_t>(1, sc.stream.stats.triangles));
    std::vector<uint64_t> ends;  // each chunk's end bit, from the encoder's chunk lengths (no second walk)
    if (sc.stream.bounds.size() == sc.stream.chunks.size())
      for (std::size_t c = 0; c < sc.stream.chunks.size(); ++c) ends.push_back(sc.stream.chunks[c].bit + sc.stream.bounds[c].bits);
    const std::vector<hw::StreamBeat> pk =
        cycle::make_packets(sc.stream.view(), cycle::PACKET_TRIANGLES, ends.empty() ? nullptr : ends.data());
    const uint64_t port_bits = 8 * uint64_t(cycle::BEAT_BYTES) * pk.size();
    uint64_t packets = 1;  // the end packet, and a descriptor beat per packet
    for (std::size_t i = 0; i < pk.size() && (pk[i].w0 & 3u) != hw::PKT_END; i += 1 + std::size_t(pk[i].w1)) ++packets;
    const uint64_t descriptor_bits = 8 * uint64_t(cycle::BEAT_BYTES) * packets;
    nlohmann::json b = {{"strip_header", double(n.strip_header) / tris},
                        {"first_vertex", double(n.first_vertex) / tris},
                        {"start_offsets", double(n.start_rest) / tris},
                        {"attached_starts", double(n.attached) / tris},
                        {"swap", double(n.swap) / tris},
                        {"class_code", double(n.class_code) / tris}};
    double res = 0;
    for (int k = 0; k < dp::RES_CLASSES; ++k) res += double(n.residual[k]);
    b["residuals"] = res / tris;
    b["reuse"] = double(n.reuse) / tris;
    b["payload"] = double(sc.stream.stats.bits) / tris;
    b["packet_descriptors"] = double(descriptor_bits) / tris;
    b["packet_padding"] = (double(port_bits) - double(descriptor_bits) - double(sc.stream.stats.bits)) / tris;
    b["packets"] = double(port_bits) / tris;
    j["uts"]["stream"]["bits_per_triangle_by_field"] = b;
    j["uts"]["stream"]["packet_bits_per_triangle"] = double(port_bits) / tris;
    j["uts"]["stream"]["packets"] = packets - 1;
    j["uts"]["stream"]["attached_starts"] = n.attached_starts;
    j["uts"]["stream"]["reuse_steps"] = n.reuse_steps;
    j["uts"]["stream"]["chunks"] = sc.stream.chunks.size();
  }
  progress.done();
  if (sc.from_file)
    j["mesh_load"] = mesh_load_json(sc.load);
  if (!opt.dump_uts.empty()) {
    host::dump_uts_ply(sc.stream.view(), sc.stream.xf, opt.dump_uts);
    j["dump_uts"] = opt.dump_uts;
  }
  j["prepare"] = {{"seconds", progress.seconds()},
                  {"cpu_seconds", progress.cpu_seconds()},
                  {"main_thread_cpu_seconds", progress.main_thread_cpu_seconds()}};
  j["wall_seconds"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (!opt.json.empty()) write_file_atomic(opt.json, [&](std::ostream& out) { out << j.dump(2) << "\n"; });
  return j;
}

std::string format_summary(const nlohmann::json& j) {
  std::ostringstream out;
  std::function<void(const nlohmann::json&, const std::string&)> walk = [&](const nlohmann::json& v,
                                                                             const std::string& key) {
    if (v.is_object()) {
      for (auto it = v.begin(); it != v.end(); ++it) walk(it.value(), key.empty() ? it.key() : key + "." + it.key());
    } else if (v.is_array() && !v.empty() && v.front().is_object()) {
      for (std::size_t i = 0; i < v.size(); ++i) walk(v[i], key + "[" + std::to_string(i) + "]");
    } else {
      out << key << ": " << (v.is_string() ? v.get<std::string>() : v.dump()) << "\n";
    }
  };
  walk(j, "");
  return out.str();
}

}  // namespace ptp

// ptp_cycle_tb: whole frames through the cycle model against the fast model, the sustained-rate
// stream, per-module testbenches, the toy pipeline and the simulation-speed benchmark.
// Every subcommand prints one JSON object on stdout (and to --json FILE).
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <sstream>
#include <unistd.h>

#include <CLI/CLI.hpp>

#include "host/camera.hpp"
#include "host/encode.hpp"
#include "host/scene.hpp"
#include "models/bus/bus_spec.hpp"
#include "models/bus/frame_timing.hpp"
#include "models/cycle/cycle_model.hpp"
#include "models/fast/fast_model.hpp"
#include "models/ip/processor_ip.hpp"
#include "models/util/atomic_file.hpp"
#include "models/util/error.hpp"
#include "tb/cycle/cycle_tb.hpp"

using namespace ptp;
using nlohmann::json;

namespace {

json counters_json(const dp::Counters& c) {
  return {{"triangles_in", c.triangles_in},         {"culled_near", c.culled_near},
          {"culled_degenerate", c.culled_degenerate}, {"triangles_split", c.triangles_split},
          {"split_limited", c.split_limited},       {"split_children", c.split_children},
          {"off_screen", c.off_screen},             {"hits", c.hits},
          {"exact_rejected", c.exact_rejected},
          {"t_saturations", c.t_saturations},       {"vertices_stage1", c.vertices_stage1},
          {"max_depth", c.max_depth},               {"triangles_processed", c.triangles_processed()}};
}
bool same_counters(const dp::Counters& a, const dp::Counters& b) { return counters_json(a) == counters_json(b); }

json stages_json(const std::vector<cycle::StageStats>& st) {
  json a = json::array();
  for (const cycle::StageStats& s : st)
    a.push_back({{"stage", s.name}, {"in", s.in}, {"out", s.out}, {"stall", s.stall}, {"idle", s.idle}, {"starve", s.starve},
                 {"cycles", s.cycles}, {"utilisation", s.utilisation}});
  return a;
}

json result_json(const cycle::Result& r) {
  json j;
  j["counters"] = counters_json(r.counters);
  j["units"] = r.units;
  j["lanes"] = r.lanes;
  j["clock_mhz"] = r.clock_mhz;
  j["cycles"] = r.cycles;
  j["cycles_clear"] = r.cycles_clear;
  j["cycles_stream"] = r.cycles_stream;
  j["cycles_readback"] = r.cycles_readback;
  j["cycles_per_triangle"] = r.cycles_per_triangle();
  j["triangles_per_cycle"] = r.cycles_per_triangle() > 0 ? 1.0 / r.cycles_per_triangle() : 0.0;
  j["passes"] = r.passes;
  j["tile_samples"] = r.tile_samples;
  j["fb_ram_bits"] = r.fb_ram_bits;
  j["fb_writes"] = r.fb_writes;
  j["fb_replaced"] = r.fb_replaced;
  j["fb_conflict_cycles"] = r.fb_conflict_cycles;
  j["fb_dropped_tile"] = r.fb_dropped_tile;
  j["fb_combined"] = r.fb_combined;
  j["fb_tiles_skipped"] = r.fb_tiles_skipped;
  j["splitter_child_cycles"] = r.splitter_child_cycles;
  j["vertices_in"] = r.vertices_in;
  j["stages"] = stages_json(r.stages);
  json pu = json::array();
  for (const auto& u : r.per_unit) pu.push_back(stages_json(u));
  j["per_unit"] = pu;
  j["sim_seconds"] = r.sim_seconds;
  j["frames_per_second_at_clock"] = r.sim_seconds > 0 ? 1.0 / r.sim_seconds : 0.0;
  j["wall_seconds"] = r.wall_seconds;
  j["elaboration_seconds"] = r.elaboration_seconds;
  j["cpu_seconds"] = r.cpu_seconds;
  j["triangles_per_wall_second"] = r.wall_seconds > 0 ? double(r.counters.triangles_in) * r.passes / r.wall_seconds : 0.0;
  j["triangles_per_cpu_second"] = r.cpu_seconds > 0 ? double(r.counters.triangles_in) * r.passes / r.cpu_seconds : 0.0;
  j["cycles_per_cpu_second"] = r.cpu_seconds > 0 ? double(r.cycles) / r.cpu_seconds : 0.0;
  j["cycles_per_wall_second"] = r.wall_seconds > 0 ? double(r.cycles) / r.wall_seconds : 0.0;
  j["vcd_bytes"] = r.vcd_bytes;
  j["port"] = {{"empty_cycles", r.port_empty_cycles}, {"clocks_skipped", r.clocks_skipped}, {"stall_cycles", r.port_stall_cycles},
               {"dispatch_wait_pass", r.dispatch_wait_pass}, {"bytes", r.port_bytes}};
  return j;
}

std::vector<std::string> split_list(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream in(s);
  std::string item;
  while (std::getline(in, item, ','))
    if (!item.empty()) out.push_back(item);
  return out;
}

struct SceneArgs {
  std::string mesh;
  int width = 160, height = 120, n_sub = 1, k_max = 6;
  std::string coverage = "bbox";  // bbox | exact (FrameRegs::coverage_exact)
};

struct Scene {
  host::PreparedScene sc;
  host::CameraSpec cam;
  host::Frame fr;
};

Scene prepare(const SceneArgs& a) {
  Scene s;
  s.cam.width = a.width;
  s.cam.height = a.height;
  s.cam.n_sub = a.n_sub;
  host::make_frame(s.cam, host::ObjectTransform{}, host::FrameOptions{0.0, a.k_max, 0.0});  // validates
  host::SceneOptions so;
  so.mesh = a.mesh;
  s.sc = host::prepare_scene(so, s.cam);
  host::place_default_camera(s.sc, s.cam);
  host::FrameOptions fo;
  fo.near = s.sc.uts.d_min / 8.0;
  fo.k_max = a.k_max;
  fo.coverage_exact = a.coverage == "exact";
  fo.object_radius = s.sc.stream.radius;
  s.fr = host::make_frame(s.cam, s.sc.stream.xf, fo);
  return s;
}

FrameBuffer make_fb(const host::Frame& fr, int w, int h) {
  FrameBuffer fb;
  fb.reset(w, h, fr.S);
  fb.t_shift = fr.regs.t_shift;
  return fb;
}

// A long stream that never splits: a ribbon of sub-pixel triangles in rows (standard-strip
// connectivity) across a 256 x 192 screen, facing the camera, encoded as the host encodes a mesh.
struct Sustained {
  host::EncodedStream enc;
  host::Frame fr;
  int width = 256, height = 192;
  uint64_t vertices() const { return enc.stats.triangles + 2 * enc.stats.strips; }  // strip vertices
};
Sustained sustained_stream(uint64_t triangles, int n_sub) {
  Sustained s;
  host::CameraSpec cam;
  cam.width = s.width;
  cam.height = s.height;
  cam.n_sub = n_sub;
  cam.eye = {0.0, 0.0, 1000.0};
  cam.view = {0.0, 0.0, -1.0};
  host::ObjectTransform xf;  // grid = world, unit step
  host::FrameOptions fo;
  fo.near = 100.0;
  fo.object_radius = 1000.0;
  s.fr = host::make_frame(cam, xf, fo);
  // at distance 1000 a sub-pixel is 2 tan(22.5 deg) * 1000 / (256 S) = 3.2 / S grid units: steps of
  // one grid unit at N_sub = 1 never split
  const int row_tris = 1600;
  const int rows = int((triangles + row_tris - 1) / row_tris);
  const double span_y = 2.0 * std::tan(22.5 * M_PI / 180.0) * 1000.0 * 192.0 / 256.0;
  host::GridMesh gm;
  gm.xf = xf;
  for (int r = 0; r < rows; ++r) {
    const uint32_t base = uint32_t(gm.v.size());
    const int32_t y = int32_t(-span_y / 2 + (span_y - 2) * (r + 0.5) / rows);
    for (int i = 0; i < row_tris / 2 + 1; ++i)
      for (int e = 0; e < 2; ++e) gm.v.push_back({int32_t(-row_tris / 4 + i), y + e, 0});
    for (uint32_t t = 0; t < uint32_t(row_tris); ++t)  // strip triangle t, odd ones reversed (winding)
      gm.tri.push_back((t & 1) ? std::array<uint32_t, 3>{base + t + 1, base + t, base + t + 2}
                               : std::array<uint32_t, 3>{base + t, base + t + 1, base + t + 2});
  }
  gm.radius = 1000.0;
  s.enc = host::encode(gm, 6);
  return s;
}

void emit(const json& j, const std::string& path) {
  std::cout << j.dump(2) << std::endl;
  if (!path.empty()) write_file_atomic(path, [&](std::ostream& o) { o << j.dump(2) << "\n"; });
}

json compare_block(const cycle::Result& cr, const FrameBuffer& cfb, const fast::Result& fres, const FrameBuffer& ffb) {
  json j;
  const std::string cs = fb_sha256(cfb), fs = fb_sha256(ffb);
  j["cycle_fb_sha256"] = cs;
  j["fast_fb_sha256"] = fs;
  j["fast_counters"] = counters_json(fres.counters);
  j["fb_identical"] = cs == fs && cfb.key == ffb.key;
  j["counters_identical"] = same_counters(cr.counters, fres.counters);
  j["identical"] = j["fb_identical"].get<bool>() && j["counters_identical"].get<bool>();
  j["samples_written"] = cfb.samples_written();
  return j;
}

std::string self_exe() {
  char buf[4096];
  const ssize_t n = readlink("/proc/self/exe", buf, sizeof buf - 1);
  if (n <= 0) throw Error("cannot find this executable (/proc/self/exe)");
  buf[n] = 0;
  return buf;
}
json run_child(const std::string& args) {
  const std::string cmd = "'" + self_exe() + "' " + args;
  std::FILE* p = popen(cmd.c_str(), "r");
  if (!p) throw Error("cannot run " + cmd);
  std::string out;
  char buf[4096];
  std::size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) out.append(buf, n);
  if (pclose(p) != 0) throw Error("child failed: " + cmd + "\n" + out);
  return json::parse(out);
}

}  // namespace

int main(int argc, char** argv) {
  setenv("SYSTEMC_DISABLE_COPYRIGHT_MESSAGE", "1", 0);  // stdout carries the JSON report
  CLI::App app{"ptp_cycle_tb: testbench of the cycle-accurate SystemC model (hw/modules)"};
  app.require_subcommand(1);

  SceneArgs sa;
  cycle::Options co;
  std::string json_path, vcd_modules, bus_name, timing = "at";
  bool no_fast = false;
  int repeat = 1;
  auto add_hw = [&](CLI::App* c) {
    c->add_option("--units", co.units, "K special processors sharing the stream")->capture_default_str();
    c->add_option("--lanes", co.lanes, "splitter lanes (children per clock): 1, 2, 4, 8, 16")->capture_default_str();
    c->add_option("--clock-mhz", co.clock_mhz, "clock (cycles to seconds)")->capture_default_str();
    c->add_option("--tile", co.fb_tile_samples, "frame-buffer samples per pass (0: the whole RAM)")->capture_default_str();
    c->add_flag("--clear-first", co.clear_first, "sweep the frame-buffer RAM before the first pass");
    c->add_flag("--read-all", co.fb_read_all, "read back untouched frame-buffer tiles too (measures the saving)");
    c->add_flag("--keep-clock", co.keep_clock, "co-simulation: clock the idle processor during the bus read-back");
    c->add_option("--vcd", co.vcd, "write a VCD trace");
    c->add_option("--vcd-from", co.vcd_from, "first traced cycle")->capture_default_str();
    c->add_option("--vcd-to", co.vcd_to, "one past the last traced cycle");
    c->add_option("--vcd-modules", vcd_modules, "comma list: trace only scopes containing one of these");
    c->add_option("--json", json_path, "also write the report here");
  };

  CLI::App* run = app.add_subcommand("run", "one frame through the cycle model, compared with the fast model");
  run->add_option("--mesh", sa.mesh, "mesh file (default: the generated scene)");
  run->add_option("--width", sa.width)->capture_default_str();
  run->add_option("--height", sa.height)->capture_default_str();
  run->add_option("--supersample", sa.n_sub, "N_sub")->capture_default_str();
  run->add_option("--max-split", sa.k_max, "k_max")->capture_default_str();
  run->add_option("--coverage", sa.coverage, "bbox | exact")->check(CLI::IsMember({"bbox", "exact"}))->capture_default_str();
  run->add_option("--bus", bus_name, "co-simulate with this bus model (NAME or FILE.json; off: from memory)");
  run->add_option("--timing", timing, "the bus model's timing style (lt | at)")->capture_default_str();
  run->add_flag("--no-fast", no_fast, "skip the fast-model comparison");
  run->add_option("--repeat", repeat, "run the frame this many times in this process (one elaboration), then "
                                      "check that other hardware settings are refused")->capture_default_str();
  add_hw(run);

  uint64_t triangles = 200000;
  CLI::App* sus = app.add_subcommand("sustained", "a long non-splitting stream: triangles per clock");
  sus->add_option("--triangles", triangles)->capture_default_str();
  sus->add_option("--supersample", sa.n_sub, "N_sub")->capture_default_str();
  sus->add_flag("--no-fast", no_fast, "skip the fast-model comparison");
  add_hw(sus);

  std::string module;
  uint64_t seed = 1, items = 20000;
  CLI::App* mod = app.add_subcommand("module", "per-module testbench with random stalls");
  mod->add_option("name", module, "decoder | vertex | index | splitter | tn | fact | fb | processor")->required();
  mod->add_option("--seed", seed)->capture_default_str();
  mod->add_option("--items", items)->capture_default_str();
  mod->add_option("--lanes", co.lanes)->capture_default_str();
  mod->add_option("--json", json_path);

  SceneArgs ia;
  ia.width = 64;
  ia.height = 48;
  CLI::App* ipc = app.add_subcommand("ip", "the processor's register map through its TLM-2.0 socket, and one frame");
  ipc->add_option("--width", ia.width)->capture_default_str();
  ipc->add_option("--height", ia.height)->capture_default_str();
  ipc->add_option("--supersample", ia.n_sub, "N_sub")->capture_default_str();
  ipc->add_option("--json", json_path);

  uint64_t toy_cycles = 2000000;
  CLI::App* toy = app.add_subcommand("toy", "the bare 5-stage SC_CTHREAD pipeline (yardstick)");
  toy->add_option("--cycles", toy_cycles)->capture_default_str();
  toy->add_option("--json", json_path);

  std::string bench_vcd = "ptp_bench_cycle.vcd";
  SceneArgs ba;
  ba.width = 1024;
  ba.height = 768;
  CLI::App* bench = app.add_subcommand("bench", "simulation speed: default scene and sustained stream, "
                                                "without and with VCD, and the toy pipeline");
  bench->add_option("--mesh", ba.mesh, "mesh file (default: the generated scene)");
  bench->add_option("--width", ba.width)->capture_default_str();
  bench->add_option("--height", ba.height)->capture_default_str();
  bench->add_option("--supersample", ba.n_sub, "N_sub")->capture_default_str();
  bench->add_option("--triangles", triangles, "sustained-stream length")->capture_default_str();
  bench->add_option("--toy-cycles", toy_cycles)->capture_default_str();
  bench->add_option("--bench-vcd", bench_vcd, "where the traced runs write (removed afterwards)")->capture_default_str();
  int bench_repeat = 3;
  bench->add_option("--repeat", bench_repeat, "runs per configuration; the fastest counts")->capture_default_str();
  add_hw(bench);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  try {
    co.vcd_modules = split_list(vcd_modules);
    if (*run) {
      bus::BusSpec spec;
      if (!bus_name.empty()) {
        spec = bus::load_bus(bus_name);
        co.bus = &spec;
        co.bus_timing.timing = bus::parse_timing(timing);
        co.bus_timing.clock_mhz = co.clock_mhz;
        co.bus_timing.units = co.units;
      }
      const Scene s = prepare(sa);
      FrameBuffer cfb = make_fb(s.fr, sa.width, sa.height);
      const dp::StreamView sv = s.sc.stream.view();
      const cycle::Result cr = cycle::run(s.fr.regs, sv, cfb, co);
      json j;
      j["scene"] = s.sc.name;
      j["width"] = sa.width;
      j["height"] = sa.height;
      j["supersample"] = sa.n_sub;
      if (cr.cosim) j["bus"] = bus::to_json(cr.bus);
      j["stream_strips"] = s.sc.stream.stats.strips;
      j["stream_mean_strip_triangles"] = s.sc.stream.stats.mean_strip_triangles();
      j["cycle"] = result_json(cr);
      if (repeat > 1) {
        bool same = true;
        for (int k = 1; k < repeat; ++k) {
          FrameBuffer again = make_fb(s.fr, sa.width, sa.height);
          const cycle::Result r2 = cycle::run(s.fr.regs, sv, again, co);
          same = same && again.key == cfb.key && same_counters(r2.counters, cr.counters) && r2.cycles == cr.cycles;
        }
        j["repeats"] = repeat;
        j["repeats_identical"] = same;
        cycle::Options other = co;
        other.lanes = co.lanes == 4 ? 2 : 4;
        bool refused = false;
        try {
          FrameBuffer x = make_fb(s.fr, sa.width, sa.height);
          cycle::run(s.fr.regs, sv, x, other);
        } catch (const Error& e) {
          refused = std::string(e.what()).find("once per process") != std::string::npos;
        }
        j["reelaboration_refused"] = refused;
      }
      if (!no_fast) {
        FrameBuffer ffb = make_fb(s.fr, sa.width, sa.height);
        const fast::Result fr = fast::run(s.fr.regs, sv, ffb, 1);
        j["compare"] = compare_block(cr, cfb, fr, ffb);
      } else {
        j["cycle_fb_sha256"] = fb_sha256(cfb);
      }
      emit(j, json_path);
      return (!no_fast && !j["compare"]["identical"].get<bool>()) ? 3 : 0;
    }
    if (*ipc) {
      const Scene s = prepare(ia);
      cycle_tb::IpFrame f;
      f.regs = s.fr.regs;
      f.fmt = s.sc.stream.fmt;
      f.packets = ip::stream_packets(s.sc.stream.view());
      FrameBuffer ffb = make_fb(s.fr, ia.width, ia.height);
      fast::run(s.fr.regs, s.sc.stream.view(), ffb, 1);
      f.samples = ffb.key.size();
      f.expected = ffb.key;
      json j = cycle_tb::ip_tb(f);
      j["frame"]["fast_hits"] = std::count_if(ffb.key.begin(), ffb.key.end(), [](uint64_t k) { return k != dp::FB_EMPTY; });
      emit(j, json_path);
      return 0;
    }
    if (*sus) {
      const Sustained s = sustained_stream(triangles, sa.n_sub);
      FrameBuffer cfb = make_fb(s.fr, s.width, s.height), ffb = make_fb(s.fr, s.width, s.height);
      const cycle::Result cr = cycle::run(s.fr.regs, s.enc.view(), cfb, co);
      json j;
      j["stream"] = "sustained: rows of sub-pixel triangles, encoded";
      j["strips"] = s.enc.stats.strips;
      j["chunks"] = s.enc.chunks.size();
      j["vertices"] = s.vertices();
      j["cycle"] = result_json(cr);
      if (no_fast) {
        emit(j, json_path);
        return 0;
      }
      const fast::Result fr = fast::run(s.fr.regs, s.enc.view(), ffb, 1);
      j["compare"] = compare_block(cr, cfb, fr, ffb);
      emit(j, json_path);
      return j["compare"]["identical"].get<bool>() ? 0 : 3;
    }
    if (*mod) {
      const json j = cycle_tb::module_tb(module, seed, items, co.lanes);
      emit(j, json_path);
      return j["pass"].get<bool>() ? 0 : 3;
    }
    if (*toy) {
      emit(cycle_tb::toy_pipeline(toy_cycles), json_path);
      return 0;
    }
    if (*bench) {
      json j;
      j["benchmark"] = "bench-cycle";
      for (int k = 0; k < std::max(1, bench_repeat); ++k) {
        const json t = run_child("toy --cycles " + std::to_string(toy_cycles));
        if (!j.contains("toy") || t["wall_seconds"].get<double>() < j["toy"]["wall_seconds"].get<double>()) j["toy"] = t;
      }
      j["repeat"] = bench_repeat;
      const Scene s = prepare(ba);
      const dp::StreamView sv = s.sc.stream.view();
      const Sustained su = sustained_stream(triangles, 1);
      auto one = [&](const std::string& what, bool vcd) {
        cycle::Options o = co;
        if (vcd) o.vcd = bench_vcd;
        json r;
        for (int k = 0; k < std::max(1, bench_repeat); ++k) {
          json x;
          if (what == "scene") {
            FrameBuffer fb = make_fb(s.fr, ba.width, ba.height);
            x = result_json(cycle::run(s.fr.regs, sv, fb, o));
          } else {
            FrameBuffer fb = make_fb(su.fr, su.width, su.height);
            x = result_json(cycle::run(su.fr.regs, su.enc.view(), fb, o));
          }
          if (r.is_null() || x["wall_seconds"].get<double>() < r["wall_seconds"].get<double>()) r = x;
        }
        if (vcd) std::remove(bench_vcd.c_str());
        return json{{"triangles", r["counters"]["triangles_in"]},
                    {"cycles", r["cycles"]},
                    {"cycles_per_triangle", r["cycles_per_triangle"]},
                    {"wall_seconds", r["wall_seconds"]},
                    {"triangles_per_wall_second", r["triangles_per_wall_second"]},
                    {"cycles_per_wall_second", r["cycles_per_wall_second"]},
                    {"cpu_seconds", r["cpu_seconds"]},
                    {"triangles_per_cpu_second", r["triangles_per_cpu_second"]},
                    {"cycles_per_cpu_second", r["cycles_per_cpu_second"]},
                    {"vcd_bytes", r["vcd_bytes"]}};
      };
      j["scene"] = {{"name", s.sc.name}, {"width", ba.width}, {"height", ba.height}, {"supersample", ba.n_sub},
                    {"no_vcd", one("scene", false)}, {"vcd", one("scene", true)}};
      j["sustained"] = {{"no_vcd", one("sustained", false)}, {"vcd", one("sustained", true)}};
      j["units"] = co.units;
      j["lanes"] = co.lanes;
      const double toy_rate = j["toy"]["cycles_per_second"];
      const double toy_cpu = j["toy"]["cycles_per_cpu_second"];
      j["scene_cycle_rate_vs_toy"] = j["scene"]["no_vcd"]["cycles_per_wall_second"].get<double>() / toy_rate;
      j["sustained_cycle_rate_vs_toy"] = j["sustained"]["no_vcd"]["cycles_per_wall_second"].get<double>() / toy_rate;
      j["scene_cycle_rate_vs_toy_cpu"] = j["scene"]["no_vcd"]["cycles_per_cpu_second"].get<double>() / toy_cpu;
      j["sustained_cycle_rate_vs_toy_cpu"] = j["sustained"]["no_vcd"]["cycles_per_cpu_second"].get<double>() / toy_cpu;
      emit(j, json_path);
      return 0;
    }
  } catch (const Error& e) {
    std::cerr << "ptp_cycle_tb: " << e.what() << "\n";
    return 1;
  }
  return 0;
}

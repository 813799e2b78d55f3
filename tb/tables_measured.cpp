#include "tb/tables_measured.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <sstream>

#include "host/mesh.hpp"
#include "host/scene.hpp"
#include "models/bus/bus_spec.hpp"
#include "models/bus/frame_timing.hpp"
#include "models/util/atomic_file.hpp"
#include "models/util/error.hpp"
#include "tb/render.hpp"
#include "tb/tables.hpp"

namespace ptp {
namespace {
constexpr double kPi = 3.14159265358979323846;
constexpr double kThetaDeg = 45.0;
constexpr int kW = 800, kH = 600;

std::string g3(double v) {
  char b[64];
  std::snprintf(b, sizeof b, "%.3g", v);
  return b;
}
std::string f2(double v) {
  char b[64];
  std::snprintf(b, sizeof b, "%.2f", v);
  return b;
}
}  // namespace

nlohmann::json run_tables_measured(const TablesMeasuredOptions& opt) {
  const auto t0 = std::chrono::steady_clock::now();
  const std::vector<Table2Row>& paper = table2_rows();
  for (int r : opt.rows)
    if (r < 1 || r > int(paper.size())) throw Error("--rows: Table 2 has rows 1.." + std::to_string(paper.size()) + " (got " + std::to_string(r) + ")");
  if (!(opt.dmin_scale >= 1.0) || !std::isfinite(opt.dmin_scale) || opt.dmin_scale > 1000)
    throw Error("--dmin-scale must lie in 1..1000");
  if (!(opt.aircraft_area > 0) || !std::isfinite(opt.aircraft_area)) throw Error("--aircraft-area must be positive");
  if (opt.uts_method != "refine" && opt.uts_method != "grid") throw Error("--uts-method must be refine or grid");
  std::vector<int> rows = opt.rows;
  if (rows.empty())
    for (int r = 1; r <= int(paper.size()); ++r) rows.push_back(r);
  const double theta = kThetaDeg * kPi / 180.0, gamma = theta / kW;
  const std::vector<bus::BusSpec>& buses = bus::builtin_buses();
  host::CameraSpec cam;
  cam.width = kW;
  cam.height = kH;
  cam.fov_deg = kThetaDeg;

  nlohmann::json out;
  out["settings"] = {{"width", kW}, {"height", kH}, {"theta_deg", kThetaDeg}, {"gamma_rad", gamma},
                     {"dmin_scale", opt.dmin_scale}, {"uts_method", opt.uts_method}, {"model", "tlm"},
                     {"clock_mhz", 200}, {"timing", "lt"}, {"frame_ms", 33},
                     {"camera", "on the +Z side of the bounding-box centre, its near face at D, looking along -Z"}};
  std::ostringstream md;
  md << "## Table 2, measured (800x600, theta = 45 deg, gamma = theta/800";
  if (opt.dmin_scale != 1.0) md << ", D_min and D x " << opt.dmin_scale << ": not the paper's";
  md << ")\n\n| # | surface | D_min | D | N_sub | N_T paper / eq. 19 | UTS | sent | processed (split) | paper N_T^max | "
        "bits/tri | stream bytes | fb bytes |";
  for (const bus::BusSpec& b : buses) md << " " << b.name << " ms |";
  md << "\n|---|---|---|---|---|---|---|---|---|---|---|---|---|";
  for (std::size_t i = 0; i < buses.size(); ++i) md << "---|";
  md << "\n";
  nlohmann::json table = nlohmann::json::array();
  // One preparation per surface, every row of it rendered over it.
  std::string prepared_for;
  host::MultiScene ms;
  nlohmann::json prep_j;
  for (int row : rows) {
    const Table2Row& p = paper[std::size_t(row - 1)];
    const bool human = std::string(p.surface) == "human";
    const double d_min = p.d_min * opt.dmin_scale, d = p.d * opt.dmin_scale;
    if (prepared_for != p.surface) {
      host::SceneOptions so;
      so.mesh = human ? opt.human : opt.aircraft;
      if (!human) {
        const double a = host::surface_area(host::load_mesh(so.mesh));
        so.place.scale = std::sqrt(opt.aircraft_area / a);
      }
      so.d_min = d_min;
      so.gamma = gamma;
      so.build.near_equilateral = opt.uts_method == "grid";
      ms = host::prepare_objects({so}, cam, 1, d_min);
      const host::PreparedScene& sc = ms.objects[0].levels[0];
      prep_j = {{"mesh", so.mesh},           {"scale", so.place.scale},
                {"area_m2", sc.area},        {"l_max_m", sc.uts.l_max},
                {"eq19", sc.uts.n_t_estimate}, {"uts_triangles", sc.uts_triangles},
                {"ratio_to_eq19", sc.uts_triangles / sc.uts.n_t_estimate},
                {"method", sc.build.method}, {"prep_seconds", sc.prep_seconds}};
      prepared_for = p.surface;
    }
    const host::PreparedScene& sc = ms.objects[0].levels[0];
    RenderOptions o;
    o.cam = cam;
    o.cam.n_sub = p.n_sub;
    o.model = "tlm";
    o.occlusion = false;  // one transfer per frame, re-simulated per bus below (Table 2 as measured)
    o.bus = buses[0].name;
    o.png.clear();
    o.threads = opt.threads;
    o.scene.d_min = d_min;
    const glm::dvec3 c = sc.bounds.centre(), e = sc.bounds.extent();
    o.eye = c + glm::dvec3(0.0, 0.0, d + 0.5 * e.z);
    o.view = glm::dvec3(0.0, 0.0, -1.0);
    const nlohmann::json j = render(o, &ms).summary;
    // The same frame's stream and read-back over every Table 1 bus (what render does for one).
    bus::TimingOptions to;
    to.timing = bus::Timing::lt;
    to.quantum_ns = o.quantum_ns;
    to.frame_budget_ms = o.frame_ms;
    to.clock_mhz = o.clock_mhz;
    to.units = o.units;
    to.bits_per_triangle = j["bits_per_triangle"].get<double>();
    const double cycles = double(j["pipeline_cycles"].get<uint64_t>());
    to.triangles_per_clock = cycles > 0 ? double(j["triangles_in"].get<uint64_t>()) / cycles / o.units : 0.0;
    const uint64_t stream_bytes = j["bus_detail"]["stream_bytes"].get<uint64_t>();
    const uint64_t fb_bytes = j["bus_detail"]["fb_bytes"].get<uint64_t>();
    nlohmann::json per_bus = nlohmann::json::array();
    for (const bus::BusSpec& b : buses) {
      const bus::FrameTiming ft = bus::simulate_frame(b, stream_bytes, fb_bytes, to);
      per_bus.push_back({{"bus", b.name},
                         {"frame_ms", ft.frame_seconds * 1e3},
                         {"bus_ms", ft.bus_seconds * 1e3},
                         {"bus_bytes", ft.bus_bytes},
                         {"bound_by", ft.bound_by},
                         {"meets_frame_budget", ft.meets_frame_budget}});
    }
    const uint64_t stream_tris = j["cull"]["triangles_stream"].get<uint64_t>();
    const uint64_t sent = j["triangles_in"].get<uint64_t>();
    const uint64_t processed = j["triangles_processed"].get<uint64_t>();
    nlohmann::json r = {{"row", row},
                        {"surface", p.surface},
                        {"d_min_m", d_min},
                        {"d_m", d},
                        {"n_sub", p.n_sub},
                        {"paper_n_t", p.n_t},
                        {"paper_n_t_max", p.n_t_max},
                        {"paper_b_data_mib_s", p.b_data},
                        {"preparation", prep_j},
                        {"uts_triangles", stream_tris},
                        {"triangles_sent", sent},
                        {"sent_fraction", stream_tris ? double(sent) / double(stream_tris) : 0.0},
                        {"triangles_culled_frustum", j["triangles_culled"]["frustum"]},
                        {"triangles_culled_backface", j["triangles_culled"]["backface"]},
                        {"triangles_processed", processed},
                        {"triangles_split", j["triangles_split"]},
                        {"split_children", j["split_children"]},
                        {"bits_per_triangle", to.bits_per_triangle},
                        {"stream_bytes", stream_bytes},
                        {"fb_bytes", fb_bytes},
                        {"pipeline_cycles", j["pipeline_cycles"]},
                        {"samples_written", j["samples_written"]},
                        {"samples_total", j["samples_total"]},
                        {"fb_sha256", j["fb_sha256"]},
                        {"model_seconds", j["model_seconds"]},
                        {"buses", per_bus}};
    table.push_back(r);
    md << "| " << row << " | " << p.surface << " | " << g3(d_min) << " | " << g3(d) << " | " << p.n_sub << " | "
       << g3(p.n_t) << " / " << g3(prep_j["eq19"].get<double>()) << " | " << g3(double(stream_tris)) << " | "
       << g3(double(sent)) << " | " << g3(double(processed)) << " | " << g3(p.n_t_max) << " | "
       << f2(to.bits_per_triangle) << " | " << g3(double(stream_bytes)) << " | " << g3(double(fb_bytes)) << " |";
    for (const auto& b : per_bus) md << " " << f2(b["frame_ms"].get<double>()) << " |";
    md << "\n";
  }
  out["table2_measured"] = table;
  out["wall_seconds"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (!opt.quiet) std::cout << md.str();
  if (!opt.json.empty()) write_file_atomic(opt.json, [&](std::ostream& os) { os << out.dump(2) << "\n"; });
  return out;
}

}  // namespace ptp

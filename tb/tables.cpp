#include "tb/tables.hpp"

#include <cmath>
#include <cstdio>
#include <iostream>
#include <map>
#include <sstream>

#include "models/bus/frame_timing.hpp"
#include "models/util/atomic_file.hpp"
#include "models/util/error.hpp"

namespace ptp {

namespace {
constexpr double kPi = 3.14159265358979323846;
// The screen of the reconstruction (PAPER.md §6): theta = 45 deg across 800 pixels, 4:3.
constexpr double kThetaDeg = 45.0;
constexpr int kScreenW = 800, kScreenH = 600;

double dev_pct(double ours, double paper) { return paper != 0 ? (ours - paper) / paper * 100.0 : 0.0; }

std::string sci(double v, int digits = 3) {
  char b[64];
  std::snprintf(b, sizeof b, "%.*g", digits, v);
  return b;
}
std::string fix(double v, int decimals) {
  char b[64];
  std::snprintf(b, sizeof b, "%.*f", decimals, v);
  return b;
}
std::string pct(double v) {
  char b[64];
  std::snprintf(b, sizeof b, "%+.2f %%", v);
  return b;
}

struct PaperRow1 {
  const char* bus;
  double triangles;
};
const PaperRow1 kTable1[] = {{"agp8x", 3.3e7},      {"pcie16", 6.6e7},      {"pcie32", 1.32e8},
                             {"ddr533x2", 1.4e8},   {"ddr2-800x2", 2.11e8}, {"fbdimm667", 3.54e8}};

using PaperRow2 = Table2Row;
const std::vector<Table2Row>& kTable2 = table2_rows();

const std::vector<std::string> kAssumptions = {
    "Table 1: N_T = B * T_frame / V_T (eq. 20 solved for N_T) with V_T = 2 bytes (16 bits, the size of v_N) and "
    "MB = 10^6 B; with MB = 2^20 B every count would be 4.86 % higher.",
    "Table 1 bandwidths are the effective payload bandwidths of the built-in bus models (parameters in docs/bus.md); "
    "the paper's 21504 MB/s for FB-DIMM is 21 x 1024.",
    "Simulated: a synthetic stream of 16 bits/triangle (contents irrelevant to the bus) is sent in bursts from an "
    "idle bus; triangles = payload bytes accepted by the processor within T_frame / 2; infinitely fast consumer.",
    "Table 2: gamma = theta/800 with theta = 45 deg horizontal; L_max = 2 D_min tan(gamma/2) (eq. 1); "
    "N_T = S / (sqrt(3)/4 L_max^2) (eq. 19, equilateral triangles).",
    "Table 2: P_surf = 0.25 S / screen area at distance D, screen 800x600 (4:3) spanning theta horizontally.",
    "Table 2: the paper's B_data is N_T * 4 bytes / 33 ms in MiB/s (2^20 B) with its rounded N_T; we give that "
    "convention and also Table 1's (2 bytes, MB = 10^6 B).",
    "Table 2: N_T^max = N_T * 4^k, k = max(0, ceil(log2(sqrt(N_sub) * D_min / D))) (Sierpinski splitting, eq. 13).",
    "Table 2 simulated: N_T^max triangles at 16 bits over the chosen bus, alone and followed by the frame-buffer "
    "read-back (800x600 x N_sub samples x 8 bytes, docs/formats.md).",
};

}  // namespace

const std::vector<Table2Row>& table2_rows() {
  static const std::vector<Table2Row> rows = {
      {"human", 1.8, 2, 2, 21, 1.1e6, 127.16, 1, 1.1e6},        {"human", 1.8, 2, 2, 21, 1.1e6, 127.16, 4, 4.4e6},
      {"human", 1.8, 2, 5, 4, 1.1e6, 127.16, 4, 1.1e6},         {"aircraft", 700, 20, 20, 83, 4.2e6, 485.51, 1, 4.2e6},
      {"aircraft", 700, 20, 20, 83, 4.2e6, 485.51, 4, 16.4e6},  {"aircraft", 700, 20, 45, 16, 4.2e6, 485.51, 4, 4.2e6},
      {"aircraft", 700, 20, 90, 4, 4.2e6, 485.51, 16, 4.2e6},
  };
  return rows;
}

nlohmann::json run_tables(const TablesOptions& opt) {
  if (!(opt.frame_ms > 0) || opt.frame_ms > 1e5) throw Error("--frame-ms must be in (0, 100000]");
  if (!(opt.fb_bytes_per_sample >= 0) || opt.fb_bytes_per_sample > 1024)
    throw Error("--fb-bytes-per-sample must be in [0, 1024]");
  for (double b : opt.bits_per_triangle)
    if (!(b > 0) || b > 1e6) throw Error("--bits-per-triangle must be positive (and at most 10^6)");
  bus::TimingOptions to;
  to.timing = bus::parse_timing(opt.timing);
  to.quantum_ns = opt.quantum_ns;
  to.frame_budget_ms = opt.frame_ms;
  to.triangles_per_clock = 0;  // infinitely fast consumer: the bus alone
  const double T = opt.frame_ms * 1e-3;

  std::vector<bus::BusSpec> buses = bus::builtin_buses();
  for (const std::string& b : opt.buses) buses.push_back(bus::load_bus(b));
  const bus::BusSpec t2bus = bus::load_bus(opt.table2_bus);

  nlohmann::json out;
  out["assumptions"] = kAssumptions;
  out["options"] = {{"timing", opt.timing},         {"quantum_ns", opt.quantum_ns},
                    {"frame_ms", opt.frame_ms},     {"table2_bus", t2bus.name},
                    {"fb_bytes_per_sample", opt.fb_bytes_per_sample}};
  std::ostringstream md;
  md << "# Tables 1 and 2 of the paper, reproduced\n\nAssumptions:\n";
  for (const std::string& a : kAssumptions) md << "- " << a << "\n";

  // ---- Table 1
  md << "\n## Table 1: triangles per frame a bus can carry (V_T = 2 bytes, T_frame = " << opt.frame_ms
     << " ms)\n\n";
  md << "| bus | paper MB/s | model MB/s | paper N_T | computed N_T | dev | simulated N_T (" << opt.timing
     << ") | dev |";
  for (double b : opt.bits_per_triangle) md << " simulated at " << sci(b, 4) << " bits |";
  md << "\n|---|---|---|---|---|---|---|---|";
  for (std::size_t i = 0; i < opt.bits_per_triangle.size(); ++i) md << "---|";
  md << "\n";
  nlohmann::json t1 = nlohmann::json::array();
  std::map<std::string, double> simulated_by_bus;
  for (const bus::BusSpec& b : buses) {
    double paper = 0;
    for (const PaperRow1& p : kTable1)
      if (b.name == p.bus && b.paper_mb_s > 0) paper = p.triangles;
    const double bw = b.effective_bytes_per_s();
    const double computed = bw * T / 2.0;
    // Stream a little more than fits, count what is accepted by the deadline.
    const uint64_t bytes = uint64_t(std::ceil(bw * T * 1.01 / 64.0)) * 64 + 64;
    const bus::FrameTiming ft = bus::simulate_frame(b, bytes, 0, to);
    const double simulated = double(ft.bytes_by_budget) / 2.0;
    simulated_by_bus[b.name] = simulated;
    nlohmann::json r;
    r["bus"] = b.name;
    r["description"] = b.description;
    r["paper_mb_s"] = b.paper_mb_s > 0 ? nlohmann::json(b.paper_mb_s) : nlohmann::json(nullptr);
    r["model_mb_s"] = bw / 1e6;
    r["v_t_bytes"] = 2;
    r["paper_triangles"] = paper > 0 ? nlohmann::json(paper) : nlohmann::json(nullptr);
    r["computed_triangles"] = computed;
    r["computed_triangles_mib"] = computed * 1.048576;
    r["simulated_triangles"] = simulated;
    r["simulated_bytes"] = ft.bytes_by_budget;
    r["simulated_wall_seconds"] = ft.sim_wall_seconds;
    r["timing"] = opt.timing;
    if (paper > 0) {
      r["computed_deviation_pct"] = dev_pct(computed, paper);
      r["simulated_deviation_pct"] = dev_pct(simulated, paper);
    }
    nlohmann::json extra = nlohmann::json::array();
    for (double bits : opt.bits_per_triangle)
      extra.push_back({{"bits_per_triangle", bits}, {"simulated_triangles", double(ft.bytes_by_budget) * 8.0 / bits}});
    if (!extra.empty()) r["simulated_at_bits"] = extra;
    t1.push_back(r);
    md << "| " << b.name << " | " << (b.paper_mb_s > 0 ? fix(b.paper_mb_s, 0) : "-") << " | " << fix(bw / 1e6, 1)
       << " | " << (paper > 0 ? sci(paper) : "-") << " | " << sci(computed, 4) << " | "
       << (paper > 0 ? pct(dev_pct(computed, paper)) : "-") << " | " << sci(simulated, 4) << " | "
       << (paper > 0 ? pct(dev_pct(simulated, paper)) : "-") << " |";
    for (double bits : opt.bits_per_triangle) md << " " << sci(double(ft.bytes_by_budget) * 8.0 / bits, 4) << " |";
    md << "\n";
  }
  out["table1"] = t1;

  // ---- Table 2
  const double theta = kThetaDeg * kPi / 180.0;
  const double gamma = theta / kScreenW;
  md << "\n## Table 2: bandwidth needed by two surfaces (theta = 45 deg, 800x600, gamma = theta/800)\n\n";
  md << "| # | surface | S m2 | D_min | D | N_sub | P_surf % paper / ours | N_T paper / ours | dev | B_data MiB/s "
        "(4 B) paper / ours | B_data MB/s (2 B) | k | N_T^max paper / ours | dev | "
     << t2bus.name << " stream ms | + read-back ms | fps | objects/frame |\n";
  md << "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  nlohmann::json t2 = nlohmann::json::array();
  const double t2_capacity = simulated_by_bus.count(t2bus.name) ? simulated_by_bus[t2bus.name] : 0;
  int row = 0;
  for (const PaperRow2& p : kTable2) {
    ++row;
    const double l_max = 2 * p.d_min * std::tan(gamma / 2);
    const double s_t = std::sqrt(3.0) / 4.0 * l_max * l_max;
    const double n_t = p.s_m2 / s_t;
    const double screen_w = 2 * p.d * std::tan(theta / 2);
    const double screen_area = screen_w * screen_w * kScreenH / kScreenW;
    const double p_surf = 0.25 * p.s_m2 / screen_area * 100.0;
    const double b_mib = n_t * 4 / T / 1048576.0;
    const double b_mb = n_t * 2 / T / 1e6;
    const double x = std::sqrt(double(p.n_sub)) * p.d_min / p.d;
    const int k = std::max(0, int(std::ceil(std::log2(x) - 1e-9)));
    const double n_t_max = n_t * std::pow(4.0, k);
    // Simulated: N_T^max triangles of 16 bits, then (second run) with the frame-buffer read-back.
    const uint64_t stream = uint64_t(std::llround(n_t_max)) * 2;
    const uint64_t fb = uint64_t(std::llround(double(kScreenW) * kScreenH * p.n_sub * opt.fb_bytes_per_sample));
    bus::TimingOptions o2 = to;
    const bus::FrameTiming fs = bus::simulate_frame(t2bus, stream, 0, o2);
    const bus::FrameTiming ff = fb ? bus::simulate_frame(t2bus, stream, fb, o2) : fs;
    nlohmann::json r;
    r["row"] = row;
    r["surface"] = p.surface;
    r["s_m2"] = p.s_m2;
    r["d_min_m"] = p.d_min;
    r["d_m"] = p.d;
    r["n_sub"] = p.n_sub;
    r["paper_p_surf_pct"] = p.p_surf_pct;
    r["computed_p_surf_pct"] = p_surf;
    r["paper_n_t"] = p.n_t;
    r["computed_n_t"] = n_t;
    r["n_t_deviation_pct"] = dev_pct(n_t, p.n_t);
    r["paper_b_data_mib_s"] = p.b_data;
    r["computed_b_data_mib_s"] = b_mib;
    r["b_data_deviation_pct"] = dev_pct(b_mib, p.b_data);
    r["paper_b_data_from_paper_n_t_mib_s"] = p.n_t * 4 / T / 1048576.0;
    r["computed_b_data_2byte_mb_s"] = b_mb;
    r["l_max_m"] = l_max;
    r["k"] = k;
    r["paper_n_t_max"] = p.n_t_max;
    r["computed_n_t_max"] = n_t_max;
    r["n_t_max_deviation_pct"] = dev_pct(n_t_max, p.n_t_max);
    r["simulated_bus"] = t2bus.name;
    r["simulated_stream_bytes"] = stream;
    r["simulated_stream_ms"] = fs.frame_seconds * 1e3;
    r["simulated_fb_bytes"] = fb;
    r["simulated_frame_ms"] = ff.frame_seconds * 1e3;
    r["simulated_fps"] = ff.fps;
    r["simulated_meets_frame_budget"] = ff.meets_frame_budget;
    r["objects_per_frame"] = t2_capacity > 0 ? t2_capacity / n_t_max : 0.0;
    t2.push_back(r);
    md << "| " << row << " | " << p.surface << " | " << sci(p.s_m2) << " | " << sci(p.d_min) << " | " << sci(p.d)
       << " | " << p.n_sub << " | " << sci(p.p_surf_pct) << " / " << fix(p_surf, 1) << " | " << sci(p.n_t, 2) << " / "
       << sci(n_t, 4) << " | " << pct(dev_pct(n_t, p.n_t)) << " | " << fix(p.b_data, 2) << " / " << fix(b_mib, 2)
       << " | " << fix(b_mb, 2) << " | " << k << " | " << sci(p.n_t_max) << " / " << sci(n_t_max, 4) << " | "
       << pct(dev_pct(n_t_max, p.n_t_max)) << " | " << fix(fs.frame_seconds * 1e3, 3) << " | "
       << fix(ff.frame_seconds * 1e3, 3) << " | " << fix(ff.fps, 1) << " | " << fix(t2_capacity / n_t_max, 1)
       << " |\n";
  }
  out["table2"] = t2;
  md << "\nB_data from the paper's rounded N_T (1.1e6, 4.2e6) in its convention: "
     << fix(1.1e6 * 4 / T / 1048576.0, 2) << " and " << fix(4.2e6 * 4 / T / 1048576.0, 2)
     << " MiB/s (the paper: 127.16 and 485.51).\n";
  if (!opt.quiet) std::cout << md.str();
  if (!opt.json.empty()) write_file_atomic(opt.json, [&](std::ostream& o) { o << out.dump(2) << "\n"; });
  return out;
}

}  // namespace ptp

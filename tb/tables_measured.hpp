#pragma once
// `ptp tables --measured`: the two surfaces of the paper's Table 2 rendered at its settings
// (800x600, theta = 45 deg, gamma = theta/800, the rows' D and N_sub) and measured: triangles
// sent, after culling and after splitting, bits per triangle, bytes per frame and frame time on
// every Table 1 bus, beside the paper's figures (docs/bus.md).
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace ptp {
struct TablesMeasuredOptions {
  std::string human = "../shared/meshes/human_smplx_neutral.obj";  // metres, 1.837 m2
  std::string aircraft = "../shared/meshes/airplane_yahoojapan.obj";
  double aircraft_area = 700.0;   // m2: the aircraft mesh is scaled to it
  std::vector<int> rows;          // Table 2 rows 1..7 (empty: all)
  double dmin_scale = 1.0;        // > 1: every D_min and D times this (a cheap check; not the paper's)
  std::string uts_method = "refine";
  std::string json;
  int threads = 0;
  bool quiet = false;             // no Markdown on stdout
};
nlohmann::json run_tables_measured(const TablesMeasuredOptions& opt);
}  // namespace ptp

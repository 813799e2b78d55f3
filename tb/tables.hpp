#pragma once
// `ptp tables`: the paper's Tables 1 and 2 reproduced from eqs. (15)-(20) and simulated over the
// bus models (docs/bus.md).
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace ptp {
struct TablesOptions {
  std::string json;                    // write the tables as JSON here (empty: none)
  std::string timing = "lt";           // lt | at, for the simulated columns
  double quantum_ns = 1000;            // LT quantum
  double frame_ms = 33;                // T_frame
  std::vector<std::string> buses;      // extra buses (NAME|FILE.json) appended to Table 1
  std::vector<double> bits_per_triangle;  // extra V_T values (bits) for Table 1's simulated count
  std::string table2_bus = "agp8x";    // the bus Table 2's rows are simulated over
  double fb_bytes_per_sample = 8;      // read-back size per frame-buffer sample (docs/formats.md)
  bool quiet = false;                  // no Markdown on stdout
};
// The rows of the paper's Table 2 (PAPER.md's reconstruction): N_T and B_data are the table's
// merged cells, one per surface.
struct Table2Row {
  const char* surface;
  double s_m2, d_min, d;
  double p_surf_pct, n_t, b_data;
  int n_sub;
  double n_t_max;
};
const std::vector<Table2Row>& table2_rows();

// Prints the Markdown tables on stdout (unless quiet) and returns them as JSON.
nlohmann::json run_tables(const TablesOptions& opt);
}  // namespace ptp

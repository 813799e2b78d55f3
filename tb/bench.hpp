#pragma once
// `ptp opcount` (operation counts against a classic ray caster: Table 3, eq. 21, Fig. 2) and
// `ptp bench` (run time against error for every model, precision, M, N_sub and the Embree
// variants). docs/opcount.md.
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace ptp {

struct OpcountOptions {
  std::vector<std::string> scenes{"default"};  // default | mesh file
  int width = 1024, height = 768;
  double fov_deg = 45.0;
  std::vector<int> n_sub{1, 4, 16, 64, 256};   // measured points (S <= 16); 32x32 is formula only
  uint64_t max_rays = 1u << 18;                // classic rays traced per point (sampled beyond)
  int threads = 0;
  int k_max = 6;
  bool classic_uts = true;                     // also trace the UTS with the classic caster
  std::string json, csv, png;                  // png: PATH (all ops); PATH-stem_alu / _mult too
  bool quiet = false;
};
// Validates (ptp::Error naming the problem), measures, writes the files atomically, prints a
// Markdown table unless quiet, and returns everything as JSON.
nlohmann::json run_opcount(const OpcountOptions& opt);

// The ideal case (PAPER.md section 7: T_scene = R triangles, one per ray, every one split to the
// depth S needs): eq. (21a)/(21b) with Table 3's costs, and the same frame with this processor's
// per-call costs and strips (one new vertex per triangle), for S = 1, 2, ..., 32 per axis.
nlohmann::json ideal_opcount(int width, int height, int k_max);

struct BenchOptions {
  std::vector<std::string> scenes{"default"};
  int width = 1024, height = 768;
  double fov_deg = 45.0;
  std::vector<int> n_sub{1, 4, 16, 64};
  std::vector<int> m{8, 16, 32, 64};
  std::vector<std::string> models{"fast", "tlm", "cycle"};
  // coverage modes of the models (issue 13): bbox (eq. 7, the paper) and/or exact (dp::covers_exact)
  std::vector<std::string> coverage{"bbox"};
  bool reference = true;                       // the double-precision reference (models/reference)
  bool embree = true;                          // the Embree variants (a) exact-uts, (b) classic, (c) truth
  // the cycle model simulates ~2 M triangles/s: only at N_sub <= cycle_max_nsub and M = 32
  int cycle_max_nsub = 4;
  int threads = 0;
  double truth_factor = 0.0;                   // 0: exact::truth_geometry's default
  double max_memory_gb = 8.0;                  // refuse frames whose sample buffers need more
  std::string out = "bench";                   // directory: bench.csv, bench.md, bench.json, bench.png
  bool quick = false;                          // tiny frame, default scene, one M, N_sub 1 and 4, both modes
  bool quiet = false;
};
nlohmann::json run_bench(const BenchOptions& opt);
// The CSV columns of bench.csv, in order.
const std::vector<std::string>& bench_columns();

}  // namespace ptp

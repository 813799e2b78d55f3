#pragma once
// `ptp sweep` (docs/sweep.md): the cartesian product buses x scenes x distances x supersampling x
// units x timing style, each point one independent `ptp render` process, run in parallel here or
// written as a job list for GNU parallel; then a CSV and PNG plots from the runs' JSON files.
#include <cstddef>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace ptp::sweep {

struct Options {
  // Comma-separated lists (validated before any run starts).
  std::string buses = "agp8x,pcie16,pcie32,ddr533x2,ddr2-800x2,fbdimm667";
  std::string scenes = "default";   // "default" or mesh / .uts files
  std::string distances = "1";      // multiples of D_min, or metres with an 'm' suffix ("5m")
  std::string supersample = "1";
  std::string units = "1";
  std::string timing = "lt";
  std::string model = "tlm";        // tlm | cycle
  int width = 512, height = 384;
  double frame_ms = 33;
  double dmin = 0;                  // 0: each scene's eq. (15) value
  std::string out = "sweep";        // sweep.csv, plan.json, PNGs, runs/*.json
  int jobs = 0;                     // parallel runs; 0: one per core
  std::string job_list;             // write the commands here instead of running them
  std::string job_dir;              // the runs directory as written in the commands (default OUT/runs)
  std::string ptp_bin;              // the ptp the commands call (default: this executable)
  std::string collect;              // only build CSV and plots from DIR/plan.json and DIR/runs
  bool quiet = false;
};

// A distance: a multiple of D_min or absolute metres.
struct Distance {
  double value = 1;
  bool metres = false;
  std::string text;  // as given
};

// The axes of the product, in the order they nest (buses outermost, timing innermost).
struct Axes {
  std::vector<std::string> buses, scenes;
  std::vector<Distance> distances;
  std::vector<int> supersample, units;
  std::vector<std::string> timing;
};

struct Run {
  std::size_t index = 0;
  std::string id;  // file stem of the run's JSON and log: run0000, run0001, ...
  std::string bus, scene;
  Distance distance;
  int supersample = 1, units = 1;
  std::string timing;
};

// The product in row-major order: the last axis (timing) varies fastest.
std::vector<Run> expand(const Axes& a);

// List parsing (each throws ptp::Error naming the flag: empty list, empty item, duplicate, bad number).
std::vector<std::string> parse_list(const std::string& flag, const std::string& s);
std::vector<int> parse_int_list(const std::string& flag, const std::string& s);
std::vector<Distance> parse_distances(const std::string& flag, const std::string& s);

// Quotes a word for a POSIX shell (unchanged when it needs no quoting; '' for the empty word).
std::string shell_quote(const std::string& s);

// CSV (RFC 4180): fields with a comma, quote or line break are quoted, quotes doubled.
std::string csv_line(const std::vector<std::string>& fields);
std::vector<std::vector<std::string>> parse_csv(const std::string& text);  // throws on a bad quote
std::vector<std::vector<std::string>> read_csv(const std::string& path);

// The CSV columns, in order.
const std::vector<std::string>& csv_columns();

// Validates everything, writes OUT/plan.json, then either writes the job list (and returns 0) or
// runs every point with a progress bar on stderr and collects. Returns 0 when every run
// succeeded, 1 otherwise. Bad options throw ptp::Error before any run starts.
int run(const Options& opt);

// Builds OUT/sweep.csv and the plots from OUT/plan.json and OUT/runs/*.json. exit_codes (by run
// id, optional) refine the status of runs that left no JSON. Returns the number of runs that did
// not succeed.
std::size_t collect(const std::string& dir, const std::map<std::string, int>& exit_codes = {}, bool quiet = false);

}  // namespace ptp::sweep

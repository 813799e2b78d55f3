// `ptp bench --quick` and `ptp opcount` through the real binary: the files, their columns, finite
// values, and the consistency the bench can check itself (docs/opcount.md).
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <string>

#include <unistd.h>

#include <nlohmann/json.hpp>

#include "tb/bench.hpp"
#include "tb/sweep.hpp"

#ifndef PTP_BIN
#define PTP_BIN "ptp"
#endif

namespace fs = std::filesystem;

namespace {
int sh(const std::string& cmd) {
  const int st = std::system(cmd.c_str());
  return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}
fs::path fresh_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("ptp_test_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  return d;
}
double num(const std::string& s) {
  std::size_t pos = 0;
  const double v = std::stod(s, &pos);
  REQUIRE(pos == s.size());
  return v;
}
}  // namespace

TEST_CASE("ptp bench --quick: a CSV with the expected columns and finite values", "[bench]") {
  const fs::path d = fresh_dir("bench");
  REQUIRE(sh(std::string(PTP_BIN) + " bench --quick --quiet --threads 2 --out " + d.string()) == 0);
  for (const char* f : {"bench.csv", "bench.md", "bench.json", "bench_default_normal.png", "bench_default_coverage.png"})
    CHECK(fs::exists(d / f));
  CHECK_FALSE(fs::exists(d / "work"));
  const auto rows = ptp::sweep::read_csv((d / "bench.csv").string());
  REQUIRE(rows.size() > 1);
  REQUIRE(rows[0] == ptp::bench_columns());
  std::map<std::string, std::size_t> col;
  for (std::size_t i = 0; i < rows[0].size(); ++i) col[rows[0][i]] = i;
  std::set<std::string> models;
  std::map<std::string, std::string> fast_sha;  // by N_sub and coverage mode
  for (std::size_t r = 1; r < rows.size(); ++r) {
    const auto& x = rows[r];
    REQUIRE(x.size() == rows[0].size());
    INFO("row " << r << ": " << x[col["model"]] << " N_sub " << x[col["n_sub"]] << " note " << x[col["note"]]);
    models.insert(x[col["model"]]);
    CHECK(x[col["scene"]] == "default");
    CHECK(num(x[col["width"]]) == 64);
    const double secs = num(x[col["seconds"]]);
    CHECK(std::isfinite(secs));
    CHECK(secs >= 0);
    CHECK(num(x[col["triangles"]]) > 0);
    CHECK(num(x[col["samples"]]) == 64 * 48 * num(x[col["n_sub"]]));
    for (const char* m : {"coverage_mismatch", "depth_rel_mean", "depth_rel_p99", "normal_deg_mean", "normal_deg_p99",
                          "silhouette_px_mean", "silhouette_px_p99"}) {
      const double v = num(x[col[m]]);
      CHECK(std::isfinite(v));
      CHECK(v >= 0);
    }
    CHECK(num(x[col["coverage_mismatch"]]) <= 1.0);
    CHECK(num(x[col["normal_deg_mean"]]) <= 90.0);
    if (x[col["model"]] == "embree-truth") {
      // the ground truth against itself
      CHECK(num(x[col["coverage_mismatch"]]) == 0);
      CHECK(num(x[col["normal_deg_mean"]]) == 0);
    } else {
      // every other renderer differs from the finer surface somewhere
      CHECK(num(x[col["normal_deg_mean"]]) > 0);
    }
    if (x[col["model"]] == "fast") fast_sha[x[col["n_sub"]] + x[col["coverage"]]] = x[col["fb_sha256"]];
  }
  for (const char* m : {"fast", "tlm", "cycle", "reference", "embree-exact-uts", "embree-classic", "embree-truth"})
    CHECK(models.count(m) == 1);
  // the three fidelities give one frame buffer, in each coverage mode
  REQUIRE(fast_sha.size() == 4);
  for (std::size_t r = 1; r < rows.size(); ++r) {
    const auto& x = rows[r];
    if (x[col["model"]] == "tlm" || x[col["model"]] == "cycle")
      CHECK(x[col["fb_sha256"]] == fast_sha[x[col["n_sub"]] + x[col["coverage"]]]);
  }

  // The coverage dimension (issue 13): --quick runs the processor's models in both modes. The
  // exact mode writes a subset of the bounding-box mode's samples (it claims a ray only when eq. 7
  // holds and the ray passes through the triangle), so against the same truth it adds no more
  // coverage; on this scene the box test's rim is visible and the exact test removes it, at more
  // operations (the remainders and the edge test) and the same cycles per triangle.
  std::map<std::string, const std::vector<std::string>*> by;  // model / n_sub / coverage
  for (std::size_t r = 1; r < rows.size(); ++r) {
    const auto& x = rows[r];
    const std::string& m = x[col["model"]];
    const bool processor = m == "fast" || m == "tlm" || m == "cycle";
    if (!processor) CHECK(x[col["coverage"]] == (m == "reference" ? "bbox" : ""));  // Embree: no mode
    if (processor) {
      CHECK((x[col["coverage"]] == "bbox" || x[col["coverage"]] == "exact"));
      CHECK(num(x[col["ops"]]) > 0);
      CHECK(num(x[col["ops_per_ray"]]) == Approx(num(x[col["ops"]]) / num(x[col["samples"]])));
      CHECK(num(x[col["holes_inside"]]) == 0);
      by[m + "/" + x[col["n_sub"]] + "/" + x[col["coverage"]]] = &x;
    }
    if (m == "cycle") CHECK(num(x[col["cycles_per_triangle"]]) >= 1.0);
  }
  for (const char* n : {"1", "4"}) {
    INFO("N_sub " << n);
    const auto* b = by.at(std::string("fast/") + n + "/bbox");
    const auto* e = by.at(std::string("fast/") + n + "/exact");
    const double extra_b = num((*b)[col["extra_coverage"]]), extra_e = num((*e)[col["extra_coverage"]]);
    CHECK(extra_e <= extra_b);
    CHECK(extra_b > 0.01);   // the rim: a few % of a 64x48 frame's samples
    CHECK(extra_e < 0.002);  // exact: only where the UTS and its finer truth part
    CHECK(num((*e)[col["depth_beyond_lmax"]]) <= num((*b)[col["depth_beyond_lmax"]]));
    CHECK(num((*e)[col["ops"]]) > num((*b)[col["ops"]]));
    CHECK((*e)[col["fb_sha256"]] != (*b)[col["fb_sha256"]]);
    CHECK(num(by.at(std::string("cycle/") + n + "/exact")->at(col["cycles_per_triangle"])) ==
          Approx(num(by.at(std::string("cycle/") + n + "/bbox")->at(col["cycles_per_triangle"]))).epsilon(0.01));
  }
  fs::remove_all(d);
}

TEST_CASE("ptp opcount: CSV and JSON of a small frame", "[bench][opcount]") {
  const fs::path d = fresh_dir("opcount");
  fs::create_directories(d);
  const std::string cmd = std::string(PTP_BIN) + " opcount --quiet --width 64 --height 48 --supersample 1,4 --csv " +
                          (d / "o.csv").string() + " --json " + (d / "o.json").string() + " --png " +
                          (d / "o.png").string();
  REQUIRE(sh(cmd) == 0);
  for (const char* f : {"o.csv", "o.json", "o.png", "o_alu.png", "o_mult.png"}) CHECK(fs::exists(d / f));
  std::ifstream in(d / "o.json");
  const nlohmann::json j = nlohmann::json::parse(in);
  REQUIRE(j["ideal"].size() == 6);  // 1x1 ... 32x32
  CHECK(j["ideal"][0]["paper"]["k_op"]["all"].get<double>() == Approx(84.0 / 81.0));
  REQUIRE(j["scenes"].size() == 1);
  const auto& pts = j["scenes"][0]["points"];
  REQUIRE(pts.size() == 2);
  for (const auto& p : pts) {
    // the stages add up to the total, and the classic caster traced every ray of this small frame
    double sum = 0;
    for (const auto& st : p["proposed"]["stages"]) sum += st["total"].get<double>();
    CHECK(sum == Approx(p["proposed"]["total"]["total"].get<double>()));
    CHECK_FALSE(p["classic_coarse"]["sampled"].get<bool>());
    CHECK(p["classic_coarse"]["traced_rays"].get<uint64_t>() == p["rays"].get<uint64_t>());
    CHECK(p["k_op_coarse"]["all"].get<double>() > 0);
  }
  // supersampling 2x2 splits, 1x1 of a UTS at D_min hardly does
  CHECK(pts[1]["events"]["split_vertices"].get<uint64_t>() > pts[0]["events"]["split_vertices"].get<uint64_t>());
  const auto rows = ptp::sweep::read_csv((d / "o.csv").string());
  CHECK(rows.size() == 1 + 12 + 2 + 1);  // header, ideal (paper, ours) x 6, two measured, 32x32 formula
  fs::remove_all(d);
}

TEST_CASE("ptp bench and opcount refuse bad input before any work", "[bench]") {
  const fs::path d = fresh_dir("bench_bad");
  CHECK(sh(std::string(PTP_BIN) + " bench --quiet --models fast,warp --out " + d.string() + " 2> /dev/null") == 2);
  CHECK(sh(std::string(PTP_BIN) + " bench --quiet --supersample 8 --out " + d.string() + " 2> /dev/null") == 2);
  CHECK(sh(std::string(PTP_BIN) + " bench --quiet --m 1 --out " + d.string() + " 2> /dev/null") == 2);
  CHECK(sh(std::string(PTP_BIN) + " bench --quiet --coverage bbox,edge --out " + d.string() + " 2> /dev/null") == 2);
  // 1024x768 at N_sub 64: three 50-M-sample buffers would not fit the default 8 GB
  CHECK(sh(std::string(PTP_BIN) + " bench --quiet --supersample 1,64 --out " + d.string() + " 2> /dev/null") == 2);
  CHECK(sh(std::string(PTP_BIN) + " opcount --quiet --scenes /nonexistent.obj 2> /dev/null") == 2);
  CHECK(sh(std::string(PTP_BIN) + " opcount --quiet --max-rays 0 2> /dev/null") == 2);
  CHECK_FALSE(fs::exists(d));
}

// `ptp sweep` (docs/sweep.md): the product, the lists, CSV, the plots, and small real sweeps through
// the actual binary (local runner, job list + collect, failures).
#include <catch2/catch.hpp>

#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <iterator>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <string>

#include <nlohmann/json.hpp>

#include "models/util/error.hpp"
#include "tb/image.hpp"
#include "tb/plot.hpp"
#include "tb/sweep.hpp"
#include "test_util.hpp"

#ifndef PTP_BIN
#define PTP_BIN "ptp"
#endif

using namespace ptp;
namespace fs = std::filesystem;

namespace {
int sh(const std::string& cmd) {
  const int st = std::system(cmd.c_str());
  return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

fs::path fresh_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("ptp_test_sweep_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  return d;
}

std::vector<std::string> lines_of(const fs::path& p) {
  std::ifstream in(p);
  std::vector<std::string> v;
  for (std::string l; std::getline(in, l);)
    if (!l.empty()) v.push_back(l);
  return v;
}

std::size_t column(const std::vector<std::string>& header, const std::string& name) {
  for (std::size_t i = 0; i < header.size(); ++i)
    if (header[i] == name) return i;
  FAIL("no column " << name);
  return 0;
}
}  // namespace

TEST_CASE("sweep: the product's size and order (timing fastest, buses slowest)", "[sweep]") {
  sweep::Axes a;
  a.buses = {"agp8x", "pcie16"};
  a.scenes = {"default", "bunny.obj"};
  a.distances = sweep::parse_distances("--distances", "1,2,5m");
  a.supersample = {1, 4};
  a.units = {1};
  a.timing = {"lt", "at"};
  const auto runs = sweep::expand(a);
  REQUIRE(runs.size() == 2 * 2 * 3 * 2 * 1 * 2);
  for (std::size_t i = 0; i < runs.size(); ++i) {
    const auto& r = runs[i];
    CHECK(r.index == i);
    std::size_t k = i;
    CHECK(r.timing == a.timing[k % 2]);
    k /= 2;
    CHECK(r.units == a.units[0]);
    CHECK(r.supersample == a.supersample[k % 2]);
    k /= 2;
    CHECK(r.distance.text == a.distances[k % 3].text);
    k /= 3;
    CHECK(r.scene == a.scenes[k % 2]);
    k /= 2;
    CHECK(r.bus == a.buses[k]);
  }
  CHECK(runs.front().id == "run0000");
  CHECK(runs.back().id == "run0047");
  std::set<std::string> ids;
  for (const auto& r : runs) ids.insert(r.id);
  CHECK(ids.size() == runs.size());
  // An empty axis empties the product.
  a.timing.clear();
  CHECK(sweep::expand(a).empty());
}

TEST_CASE("sweep: list parsing", "[sweep]") {
  CHECK(sweep::parse_list("--buses", "a, b ,c") == std::vector<std::string>{"a", "b", "c"});
  CHECK_THROWS_WITH(sweep::parse_list("--buses", ""), Catch::Contains("at least one value"));
  CHECK_THROWS_WITH(sweep::parse_list("--buses", ","), Catch::Contains("at least one value"));
  CHECK_THROWS_WITH(sweep::parse_list("--buses", "a,,b"), Catch::Contains("empty item"));
  CHECK_THROWS_WITH(sweep::parse_list("--buses", "a,b,"), Catch::Contains("empty item"));
  CHECK_THROWS_WITH(sweep::parse_list("--buses", "a,a"), Catch::Contains("listed twice"));
  CHECK(sweep::parse_int_list("--units", "1,2,16") == std::vector<int>{1, 2, 16});
  CHECK_THROWS_WITH(sweep::parse_int_list("--units", "1,x"), Catch::Contains("not an integer"));
  CHECK_THROWS_WITH(sweep::parse_int_list("--units", "2.5"), Catch::Contains("not an integer"));
  const auto d = sweep::parse_distances("--distances", "1,2.5,5m");
  REQUIRE(d.size() == 3);
  CHECK(!d[0].metres);
  CHECK(d[1].value == 2.5);
  CHECK(d[2].metres);
  CHECK(d[2].value == 5);
  CHECK(d[2].text == "5m");
  CHECK_THROWS_WITH(sweep::parse_distances("--distances", "near"), Catch::Contains("not a number"));
  CHECK_THROWS_WITH(sweep::parse_distances("--distances", "1,m"), Catch::Contains("not a number"));
  CHECK_THROWS_WITH(sweep::parse_distances("--distances", "0"), Catch::Contains("must be positive"));
  CHECK_THROWS_WITH(sweep::parse_distances("--distances", "-1"), Catch::Contains("must be positive"));
  CHECK_THROWS_WITH(sweep::parse_distances("--distances", "inf"), Catch::Contains("not a number"));
}

TEST_CASE("sweep: shell quoting and CSV round trip", "[sweep]") {
  CHECK(sweep::shell_quote("") == "''");
  CHECK(sweep::shell_quote("/a/b-c.obj") == "/a/b-c.obj");
  CHECK(sweep::shell_quote("a b") == "'a b'");
  CHECK(sweep::shell_quote("it's") == "'it'\\''s'");
  CHECK(sh("test " + sweep::shell_quote("it's $HOME") + " = 'it'\"'\"'s $HOME'") == 0);

  const std::vector<std::vector<std::string>> rows = {
      {"run", "scene", "error"}, {"run0000", "a,b.obj", "said \"no\""}, {"run0001", "", "two\nlines"}};
  std::string text;
  for (const auto& r : rows) text += sweep::csv_line(r) + "\n";
  CHECK(sweep::parse_csv(text) == rows);
  CHECK(sweep::parse_csv("a,b\r\nc,d") == std::vector<std::vector<std::string>>{{"a", "b"}, {"c", "d"}});
  CHECK_THROWS_AS(sweep::parse_csv("\"open"), Error);
  // The header names each column once.
  const auto& cols = sweep::csv_columns();
  CHECK(std::set<std::string>(cols.begin(), cols.end()).size() == cols.size());
  for (const char* c : {"run", "status", "bus", "scene", "distance", "supersample", "units", "timing", "fps",
                        "frame_seconds", "triangles_in", "bus_seconds", "bound_by", "meets_frame_budget"})
    CHECK(std::find(cols.begin(), cols.end(), c) != cols.end());
}

TEST_CASE("plot: labels, the gnuplot program, and a chart drawn as PNG and SVG", "[sweep][plot]") {
  CHECK(plot::tick_label(0) == "0");
  CHECK(plot::tick_label(150) == "150");
  CHECK(plot::tick_label(1000) == "1000");
  CHECK(plot::tick_label(0.25) == "0.25");
  CHECK(plot::tick_label(2.5e6) == "2.5M");
  CHECK(plot::tick_label(20000) == "20k");

  plot::Chart c;
  c.title = "test: it's a_b^c";
  c.categories = {"agp8x", "pcie16", "pcie32"};
  c.series.push_back({"one", {200, 0, 0}, 0, {10, 20, NAN}, {}, {}});
  c.lines.push_back({15, "budget", {0, 0, 200}});
  const std::string g = plot::script(c, "x.png", "x.svg");
  CHECK(g.find("set title 'test: it''s a_b^c'") != std::string::npos);  // quoted, shown as written
  CHECK(g.find("noenhanced") != std::string::npos);
  CHECK(g.find("set xtics ('agp8x' 0, 'pcie16' 1, 'pcie32' 2)") != std::string::npos);
  CHECK(g.find("$S0 << EOD\n0 10\n1 20\n2 NaN\nEOD") != std::string::npos);  // the missing point
  CHECK(g.find("lc rgb '#c80000' title 'one'") != std::string::npos);
  CHECK(g.find("15 with lines dt 2 lw 2 lc rgb '#0000c8' title 'budget'") != std::string::npos);
  CHECK(g.find("set output 'x.png'") != std::string::npos);
  CHECK(g.find("set terminal svg") != std::string::npos);
  CHECK(g.find("logscale") == std::string::npos);
  c.log_y = true;
  c.series[0].y = {10, -1, 0};  // not on a log axis
  const std::string gl = plot::script(c, "x.png", "x.svg");
  CHECK(gl.find("set logscale y") != std::string::npos);
  CHECK(gl.find("0 10\n1 NaN\n2 NaN") != std::string::npos);
  c.categories.clear();
  CHECK_THROWS_AS(plot::script(c, "x.png", "x.svg"), Error);

  // drawn by gnuplot: a PNG of the chart's size, an SVG, the program beside them
  const fs::path d = fresh_dir("plot");
  fs::create_directories(d);
  plot::Chart real;
  real.title = "real";
  real.categories = {"a", "b", "c", "d"};
  real.series.push_back({"s", plot::palette(0), 1, {1, 4, 2, 8}, {}, {}});
  real.series.push_back({"all failed", plot::palette(1), 2, {NAN, NAN, NAN, NAN}, {}, {}});
  real.lines.push_back({3, "ref", {200, 30, 30}});
  real.width = 640;
  real.height = 400;
  plot::write(real, (d / "chart.png").string());
  const Image img = read_png((d / "chart.png").string());
  CHECK(img.width == 640);
  CHECK(img.height == 400);
  std::ifstream svg(d / "chart.svg");
  std::string text((std::istreambuf_iterator<char>(svg)), std::istreambuf_iterator<char>());
  CHECK(text.find("<svg") != std::string::npos);
  CHECK(text.find("all failed (no data)") != std::string::npos);
  CHECK(fs::exists(d / "chart.gp"));
  CHECK_FALSE(fs::exists(d / "chart.png.tmp"));
  // every series without data: axes, legend and "no data", still a picture
  for (auto& x : real.series) x.y = {NAN, NAN, NAN, NAN};
  real.lines.clear();
  CHECK_NOTHROW(plot::write(real, (d / "empty.png").string()));
  CHECK(read_png((d / "empty.png").string()).width == 640);
  fs::remove_all(d);
}

TEST_CASE("plot: without gnuplot the sweep stops before any run and says how to install it", "[sweep][plot]") {
  const fs::path d = fresh_dir("nognuplot");
  fs::remove_all(d);
  const std::string cmd = "PTP_GNUPLOT=/nonexistent/gnuplot " + std::string(PTP_BIN) +
                          " sweep --buses pcie16 --width 64 --height 48 --quiet --out " + d.string() + " 2>&1";
  std::FILE* p = popen(cmd.c_str(), "r");
  REQUIRE(p);
  std::string out;
  char buf[512];
  std::size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) out.append(buf, n);
  const int st = pclose(p);
  INFO(out);
  CHECK(WEXITSTATUS(st) != 0);
  CHECK(out.find("gnuplot") != std::string::npos);
  CHECK(out.find("apt-get install gnuplot-nox") != std::string::npos);
  CHECK_FALSE(fs::exists(d / "sweep.csv"));
}

TEST_CASE("sweep: a tiny real sweep through the binary (CSV, plots, plan)", "[sweep][slow]") {
  const fs::path d = fresh_dir("local");
  const std::string cmd = std::string(PTP_BIN) + " sweep --buses pcie16,agp8x --scenes default --distances 2 " +
                          "--width 64 --height 48 --jobs 2 --quiet --out " + d.string();
  REQUIRE(sh(cmd) == 0);
  const auto rows = sweep::read_csv((d / "sweep.csv").string());
  REQUIRE(rows.size() == 1 + 2);
  CHECK(rows[0] == sweep::csv_columns());
  const auto& h = rows[0];
  CHECK(rows[1][column(h, "bus")] == "pcie16");
  CHECK(rows[2][column(h, "bus")] == "agp8x");
  for (std::size_t i = 1; i < rows.size(); ++i) {
    REQUIRE(rows[i].size() == h.size());
    CHECK(rows[i][column(h, "status")] == "ok");
    CHECK(rows[i][column(h, "width")] == "64");
    CHECK(std::stod(rows[i][column(h, "fps")]) > 0);
    CHECK(std::stod(rows[i][column(h, "triangles_in")]) > 0);
    CHECK(std::abs(std::stod(rows[i][column(h, "distance_over_dmin")]) - 2.0) < 1e-6);
  }
  // The same frame at both buses, a faster bus never slower.
  CHECK(rows[1][column(h, "fb_sha256")] == rows[2][column(h, "fb_sha256")]);
  CHECK(std::stod(rows[1][column(h, "fps")]) >= std::stod(rows[2][column(h, "fps")]));
  for (const char* name : {"fps", "frame_ms", "triangles"}) {
    const Image img = read_png((d / (std::string(name) + ".png")).string());
    CHECK(img.width == 960);
    CHECK(img.height == 600);
    CHECK(fs::exists(d / (std::string(name) + ".svg")));
    // drawn by gnuplot from sweep.csv itself
    std::ifstream gp(d / (std::string(name) + ".gp"));
    const std::string prog((std::istreambuf_iterator<char>(gp)), std::istreambuf_iterator<char>());
    CHECK(prog.find("sweep.csv' skip 1 using (bus_x(strcol(4)))") != std::string::npos);
  }
  const auto plan = nlohmann::json::parse(std::ifstream(d / "plan.json"));
  CHECK(plan["runs"].size() == 2);
  fs::remove_all(d);
}

TEST_CASE("sweep: job list (one command per run) and --collect; a missing run fails the collect", "[sweep][slow]") {
  const fs::path d = fresh_dir("jobs");
  const fs::path list = d.string() + ".jobs";
  const std::string cmd = std::string(PTP_BIN) + " sweep --buses pcie32,ddr533x2 --supersample 1,4 " +
                          "--width 64 --height 48 --quiet --out " + d.string() + " --job-list " + list.string();
  REQUIRE(sh(cmd) == 0);
  const auto jobs = lines_of(list);
  REQUIRE(jobs.size() == 2 * 2);
  for (const auto& j : jobs) {
    CHECK(j.find(" render ") != std::string::npos);
    CHECK(j.find("--json") != std::string::npos);
    CHECK(j.find("--png ''") != std::string::npos);
  }
  CHECK(!fs::exists(d / "sweep.csv"));  // nothing ran
  // Run all but the last, as GNU parallel would, then collect.
  for (std::size_t i = 0; i + 1 < jobs.size(); ++i) REQUIRE(sh(jobs[i]) == 0);
  CHECK(sh(std::string(PTP_BIN) + " sweep --quiet --collect " + d.string()) == 1);
  auto rows = sweep::read_csv((d / "sweep.csv").string());
  REQUIRE(rows.size() == 1 + 4);
  const auto& h = rows[0];
  CHECK(rows[1][column(h, "status")] == "ok");
  CHECK(rows[2][column(h, "supersample")] == "4");
  CHECK(rows[4][column(h, "status")] == "failed");
  CHECK(rows[4][column(h, "error")].find("missing") != std::string::npos);
  REQUIRE(sh(jobs.back()) == 0);
  CHECK(sh(std::string(PTP_BIN) + " sweep --quiet --collect " + d.string()) == 0);
  rows = sweep::read_csv((d / "sweep.csv").string());
  for (std::size_t i = 1; i < rows.size(); ++i) CHECK(rows[i][column(rows[0], "status")] == "ok");
  fs::remove_all(d);
  fs::remove(list);
}

TEST_CASE("sweep: failed runs are reported, the rest completes; bad values stop before any run", "[sweep][slow]") {
  const fs::path d = fresh_dir("fail");
  // Every child "fails" (/bin/false as the ptp binary): all rows failed, exit 1, CSV and plots written.
  const std::string cmd = std::string(PTP_BIN) + " sweep --buses agp8x,pcie16 --width 64 --height 48 --quiet " +
                          "--ptp-bin /bin/false --out " + d.string();
  CHECK(sh(cmd) == 1);
  const auto rows = sweep::read_csv((d / "sweep.csv").string());
  REQUIRE(rows.size() == 3);
  for (std::size_t i = 1; i < rows.size(); ++i) {
    CHECK(rows[i][column(rows[0], "status")] == "failed");
    CHECK(rows[i][column(rows[0], "error")].find("exit 1") != std::string::npos);
  }
  CHECK(fs::exists(d / "fps.png"));
  fs::remove_all(d);
  // A bad value: exit 2, the output directory never created.
  CHECK(sh(std::string(PTP_BIN) + " sweep --buses pcie16,warp9 --out " + d.string() + " 2>/dev/null") == 2);
  CHECK(!fs::exists(d));
}

TEST_CASE("sweep: distances move the eye along +Z from render's default camera", "[sweep][slow]") {
  const fs::path d = fresh_dir("dist");
  REQUIRE(sh(std::string(PTP_BIN) + " sweep --buses pcie16 --distances 1,2,3m --width 64 --height 48 --quiet --out " +
             d.string()) == 0);
  auto eye = [&](const char* id) {
    const auto j = nlohmann::json::parse(std::ifstream(d / "runs" / (std::string(id) + ".json")));
    return std::make_pair(j["camera"]["world"]["eye"].get<std::vector<double>>(), j["uts"]["d_min"].get<double>());
  };
  const auto [e1, dmin] = eye("run0000");  // 1 x D_min: render's own default (no --eye)
  const auto e2 = eye("run0001").first, e3 = eye("run0002").first;
  CHECK(e2[0] == Approx(e1[0]).margin(1e-12));
  CHECK(e2[1] == Approx(e1[1]).margin(1e-12));
  CHECK(e2[2] - e1[2] == Approx(dmin).epsilon(1e-12));    // near face at 2 D_min instead of D_min
  CHECK(e3[2] - e1[2] == Approx(3.0 - dmin).epsilon(1e-12));  // near face at 3 metres
  const auto rows = sweep::read_csv((d / "sweep.csv").string());
  REQUIRE(rows.size() == 4);
  CHECK(std::stod(rows[3][column(rows[0], "distance_m")]) == Approx(3.0));
  fs::remove_all(d);
}

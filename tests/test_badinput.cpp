// Bad input everywhere a user can feed it (issue 7 item 3), through the real `ptp` binary: every
// case must exit non-zero with a message naming the problem, and leave no output file (whole or
// partial, nor a temporary) behind. Inputs are generated here; shared meshes are only read.
#include <catch2/catch.hpp>

#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "test_util.hpp"

#ifndef PTP_BIN
#define PTP_BIN "ptp"
#endif

namespace fs = std::filesystem;

namespace {
struct Dir {
  fs::path p;
  explicit Dir(const std::string& name) {
    p = fs::temp_directory_path() / ("ptp_test_badinput_" + name + "_" + std::to_string(::getpid()));
    fs::remove_all(p);
    fs::create_directories(p / "out");
  }
  ~Dir() { fs::remove_all(p); }
  std::string file(const std::string& name, const std::string& bytes) const {
    std::ofstream(p / name, std::ios::binary) << bytes;
    return (p / name).string();
  }
};

std::string slurp(const fs::path& f) {
  std::ifstream in(f, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

struct Outcome {
  int code;
  std::string err;
  std::vector<std::string> left;  // files in out/ after the run
};

// Runs `ptp ARGS` asking for every output (--png, --json, --fb, or -o for prepare) in d/out.
Outcome run_ptp(const Dir& d, const std::string& args, bool prepare = false) {
  const std::string out = (d.p / "out").string();
  const std::string outputs = prepare ? " -o " + out + "/x.uts --json " + out + "/x.json"
                                      : " --png " + out + "/x.png --json " + out + "/x.json --fb " + out + "/x.fb";
  const std::string cmd = std::string(PTP_BIN) + " " + args + outputs + " > " + (d.p / "stdout").string() + " 2> " +
                          (d.p / "stderr").string();
  const int st = std::system(cmd.c_str());
  Outcome o;
  o.code = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  o.err = slurp(d.p / "stderr");
  for (const auto& e : fs::directory_iterator(d.p / "out")) o.left.push_back(e.path().filename().string());
  return o;
}

void expect_refused(const Dir& d, const std::string& args, const std::string& message, bool prepare = false) {
  const Outcome o = run_ptp(d, args, prepare);
  INFO("ptp " << args << "\nexit " << o.code << "\nstderr: " << o.err.substr(0, 2000));
  CHECK(o.code != 0);
  CHECK(o.code != -1);  // an exit, not a signal
  CHECK(o.err.find("ptp: error:") != std::string::npos);
  CHECK(o.err.find(message) != std::string::npos);
  CHECK(o.err.find("AddressSanitizer") == std::string::npos);
  CHECK(o.err.find("runtime error") == std::string::npos);
  std::string left;
  for (const auto& f : o.left) left += f + " ";
  INFO("left behind in out/: " << left);
  CHECK(o.left.empty());
  for (const auto& f : o.left) fs::remove(d.p / "out" / f);
}

const char* kSmall = "--width 64 --height 48";
std::string le32(uint32_t v) {
  std::string s(4, '\0');
  for (int i = 0; i < 4; ++i) s[i] = char((v >> (8 * i)) & 0xFF);
  return s;
}
}  // namespace

TEST_CASE("bad input: mesh files are refused by name, nothing written", "[badinput][mesh]") {
  Dir d("mesh");
  const std::string tri = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 3\nf 2 4 3\n";
  auto render = [&](const std::string& mesh) { return std::string("render ") + kSmall + " --mesh " + mesh; };
  expect_refused(d, render(d.file("cut.obj", tri.substr(0, tri.size() - 4))), "truncated");
  expect_refused(d, render(d.file("empty.obj", "")), "empty");
  expect_refused(d, render(d.file("nan.obj", "v nan 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")), "NaN");
  expect_refused(d, render(d.file("inf.off", "OFF\n3 1 0\n0 0 0\ninf 0 0\n0 1 0\n3 0 1 2\n")), "NaN/Inf");
  std::string junk(4096, '\0');
  uint32_t x = 12345;
  for (char& c : junk) c = char((x = x * 1103515245u + 12345u) >> 24);
  expect_refused(d, render(d.file("junk.ply", junk)), "junk.ply");
  expect_refused(d, render(d.file("junk.stl", junk)), "junk.stl");
  // indices out of range, faces with two vertices: dropped, and with nothing left the mesh is refused
  expect_refused(d, render(d.file("range.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n")), "no valid triangles");
  expect_refused(d, render(d.file("range.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 -9\n")), "no valid triangles");
  expect_refused(d, render(d.file("two.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2\n")), "no valid triangles");
  expect_refused(d, render(d.file("two.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n2 0 1\n")), "two.off");
  // billion-face headers on a file of a few bytes: an error at once, not a billion-entry allocation
  expect_refused(d,
                 render(d.file("billion.ply",
                               "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                               "property float z\nelement face 1000000000\nproperty list uchar int vertex_indices\n"
                               "end_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n")),
                 "billion.ply");
  expect_refused(d, render(d.file("billion.off", "OFF\n3 1000000000 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n")), "billion.off");
  std::string stl(80, ' ');
  stl += le32(1000000000u);
  stl += std::string(50, '\0');  // one facet of the billion
  expect_refused(d, render(d.file("billion.stl", stl)), "billion.stl");
  expect_refused(d, render((d.p / "missing.obj").string()), "missing.obj");
  expect_refused(d, render(d.p.string()), "not a regular file");
  expect_refused(d, std::string("prepare ") + kSmall + " --mesh " + d.file("nan2.obj", "v 0 nan 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"), "NaN",
                 true);
}

TEST_CASE("bad input: a 300-vertex face is fan-triangulated, not refused", "[badinput][mesh]") {
  // A convex 300-gon: the documented behaviour is a fan of 298 triangles (docs/robustness.md).
  Dir d("polygon");
  std::string obj;
  for (int i = 0; i < 300; ++i)
    obj += "v " + std::to_string(std::cos(2 * M_PI * i / 300)) + " " + std::to_string(std::sin(2 * M_PI * i / 300)) + " 0\n";
  obj += "f";
  for (int i = 1; i <= 300; ++i) obj += " " + std::to_string(i);
  obj += "\n";
  const std::string mesh = d.file("poly.obj", obj);
  const Outcome o = run_ptp(d, std::string("render ") + kSmall + " --mesh " + mesh + " --dmin 3");
  INFO(o.err);
  REQUIRE(o.code == 0);
  const std::string json = slurp(d.p / "out" / "x.json");
  CHECK(json.find("\"triangles\": 298") != std::string::npos);
}

TEST_CASE("bad input: .uts files (bit flips, truncation, wrong version, random bytes) are refused", "[badinput][uts]") {
  Dir d("uts");
  const std::string good = (d.p / "good.uts").string();
  {
    const Outcome o = run_ptp(d, std::string("prepare ") + kSmall + " --dmin 4", true);
    REQUIRE(o.code == 0);
    fs::rename(d.p / "out" / "x.uts", good);
    fs::remove(d.p / "out" / "x.json");
  }
  const std::string bytes = slurp(good);
  REQUIRE(bytes.size() > 1000);
  auto render = [&](const std::string& uts) { return std::string("render ") + kSmall + " --uts " + uts; };
  for (std::size_t at : {std::size_t(20), std::size_t(600), bytes.size() / 2, bytes.size() - 1}) {
    std::string b = bytes;
    b[at] = char(b[at] ^ 0x04);
    const std::string f = d.file("flip" + std::to_string(at) + ".uts", b);
    expect_refused(d, render(f), "flip" + std::to_string(at) + ".uts");
  }
  expect_refused(d, render(d.file("cut.uts", bytes.substr(0, bytes.size() - 100))), "truncated");
  expect_refused(d, render(d.file("head.uts", bytes.substr(0, 100))), "truncated");
  std::string v = bytes;
  v[8] = 9;
  expect_refused(d, render(d.file("v9.uts", v)), "version 9 is not supported");
  expect_refused(d, render(d.file("zero.uts", "")), "not a .uts file");
  expect_refused(d, render(d.file("junk.uts", std::string(5000, '\x5a'))), "not a .uts file");
}

TEST_CASE("bad input: bus JSON with wrong types, missing fields, zero, negative, huge values", "[badinput][bus]") {
  Dir d("bus");
  auto bus = [&](const std::string& name, const std::string& body) {
    return std::string("render ") + kSmall + " --model tlm --bus " + d.file(name, body);
  };
  const std::string base = "\"name\": \"b\", \"width_bits\": 64, \"transfer_rate_mts\": 800";
  expect_refused(d, bus("type.json", "{\"name\": \"b\", \"width_bits\": \"wide\", \"transfer_rate_mts\": 800}"),
                 "'width_bits' must be a number");
  expect_refused(d, bus("missing.json", "{\"name\": \"b\", \"width_bits\": 64}"), "'transfer_rate_mts' is missing");
  expect_refused(d, bus("zero.json", "{" + base + ", \"lanes\": 0}"), "'lanes' must be a positive");
  expect_refused(d, bus("negative.json", "{" + base + ", \"latency_ns\": -3}"), "'latency_ns' must be zero or positive");
  expect_refused(d, bus("huge.json", "{" + base + ", \"payload_bytes\": 1e30}"), "'payload_bytes' is too large");
  expect_refused(d, bus("eff.json", "{" + base + ", \"efficiency\": 0}"), "'efficiency' must be in (0, 1]");
  expect_refused(d, bus("unknown.json", "{" + base + ", \"speed\": 3}"), "'speed' is not a bus field");
  expect_refused(d, bus("array.json", "[1, 2]"), "expected a JSON object");
  expect_refused(d, bus("broken.json", "{\"name\": "), "is not valid JSON");
  expect_refused(d, bus("empty.json", ""), "is not valid JSON");
  expect_refused(d, std::string("render ") + kSmall + " --model tlm --bus " + (d.p / "none.json").string(),
                 "cannot open bus file");
  expect_refused(d, std::string("render ") + kSmall + " --model tlm --bus isa8", "unknown bus 'isa8'");
}

TEST_CASE("bad input: command-line values are refused before anything is written", "[badinput][cli]") {
  Dir d("cli");
  const std::string r = std::string("render ") + kSmall + " ";
  expect_refused(d, "render --width 63 --height 48", "must be even");
  expect_refused(d, "render --width 0 --height 48", "must be positive");
  expect_refused(d, "render --width 64 --height -2", "image size must be positive");
  expect_refused(d, r + "--supersample 2", "N_sub must be");
  expect_refused(d, r + "--supersample 0", "N_sub must be");
  expect_refused(d, r + "--fov 0", "field of view");
  expect_refused(d, r + "--fov -10", "field of view");
  expect_refused(d, r + "--fov 180", "field of view");
  expect_refused(d, r + "--fov 200", "field of view");
  expect_refused(d, r + "--fov nan", "field of view");
  expect_refused(d, r + "--model warp", "unknown --model");
  expect_refused(d, r + "--model tlm --timing soon", "unknown timing style 'soon'");
  expect_refused(d, r + "--eye 0,0,nan", "--eye expects three finite numbers");
  expect_refused(d, r + "--eye 0,0,0 --look-at 0,0,0", "view direction must be a non-zero vector");
  expect_refused(d, r + "--dmin nan", "D_min must be positive");
  expect_refused(d, r + "--dmin -0.5", "D_min must be positive");  // (0 means eq. 15)
  expect_refused(d, r + "--gamma -1", "gamma must lie in (0, pi)");  // (0 means one pixel)
  expect_refused(d, r + "--m 0", "M must lie");
  expect_refused(d, r + "--near nan", "--near must be");
  expect_refused(d, r + "--max-split -1", "max-split");
  expect_refused(d, "render --width 40000 --height 48", "does not fit its");  // W*S beyond the formats
}

TEST_CASE("bad input: an unwritable output fails before any other output is written", "[badinput][cli]") {
  Dir d("unwritable");
  const std::string out = (d.p / "out").string();
  const std::string cmd = std::string(PTP_BIN) + " render " + kSmall + " --png " + out + "/a.png --json " + out +
                          "/a.json --fb /nonexistent/dir/a.fb > /dev/null 2> " + (d.p / "stderr").string();
  const int st = std::system(cmd.c_str());
  const std::string err = slurp(d.p / "stderr");
  INFO(err);
  CHECK(WIFEXITED(st));
  CHECK(WEXITSTATUS(st) != 0);
  CHECK(err.find("/nonexistent/dir/a.fb") != std::string::npos);
  std::vector<std::string> left;
  for (const auto& e : fs::directory_iterator(d.p / "out")) left.push_back(e.path().filename().string());
  CHECK(left.empty());
}

// Tests for host/mesh.{hpp,cpp}: loading (real dirty meshes from ../shared/meshes and hand-made
// good and bad files), measures, refinement and stripification.
#include <catch2/catch.hpp>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <string>
#include <tuple>
#include <vector>

#include <glm/geometric.hpp>

#include "host/mesh.hpp"
#include "host/mesh_load.hpp"
#include "host/uts_refine.hpp"
#include "models/util/error.hpp"

#ifndef PTP_SOURCE_DIR
#define PTP_SOURCE_DIR "."
#endif

namespace fs = std::filesystem;
using ptp::host::LoadReport;
using ptp::host::Mesh;
using Tri = std::array<uint32_t, 3>;

namespace {

// ---------------------------------------------------------------------------------------------
// Helpers
// ---------------------------------------------------------------------------------------------

fs::path shared_meshes() { return fs::path(PTP_SOURCE_DIR) / ".." / "shared" / "meshes"; }

struct TempDir {
  fs::path dir;
  TempDir() {
    static int counter = 0;
    std::random_device rd;
    dir = fs::temp_directory_path() /
          ("ptp_test_mesh_" + std::to_string(rd()) + "_" + std::to_string(++counter));
    fs::create_directories(dir);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(dir, ec);
  }
  std::string file(const std::string& name, const std::string& content) const {
    const fs::path p = dir / name;
    std::ofstream out(p, std::ios::binary);
    out.write(content.data(), static_cast<std::streamsize>(content.size()));
    return p.string();
  }
  std::string path(const std::string& name) const { return (dir / name).string(); }
};

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

// Loads and expects a ptp::Error whose message names the file and contains `what`.
void expect_load_error(const std::string& path, const std::string& what) {
  INFO("file: " << path << ", expected error containing '" << what << "'");
  bool threw = false;
  try {
    ptp::host::load_mesh(path);
  } catch (const ptp::Error& e) {
    threw = true;
    const std::string msg = e.what();
    INFO("message: " << msg);
    CHECK(msg.find(fs::path(path).filename().string()) != std::string::npos);
    CHECK(msg.find(what) != std::string::npos);
  }
  CHECK(threw);
}

glm::dvec3 normal_of(const Mesh& m, const Tri& t) {
  return glm::cross(m.positions[t[1]] - m.positions[t[0]], m.positions[t[2]] - m.positions[t[0]]);
}

double edge_len(const Mesh& m, uint32_t a, uint32_t b) { return glm::length(m.positions[a] - m.positions[b]); }

bool indices_valid(const Mesh& m) {
  for (const auto& t : m.triangles)
    for (uint32_t v : t)
      if (v >= m.positions.size()) return false;
  return true;
}

// Edge usage: undirected edge -> number of triangles; directed edge -> number of triangles.
struct EdgeStats {
  std::size_t edges = 0, boundary = 0, interior = 0, nonmanifold = 0, directed_repeats = 0, inconsistent = 0;
  double boundary_length = 0.0;
};
EdgeStats edge_stats(const Mesh& m) {
  std::vector<std::pair<uint64_t, uint32_t>> dir;  // (directed key, 1)
  dir.reserve(3 * m.triangles.size());
  for (const auto& t : m.triangles)
    for (int k = 0; k < 3; ++k) dir.push_back({(uint64_t(t[k]) << 32) | t[(k + 1) % 3], 0});
  std::sort(dir.begin(), dir.end());
  EdgeStats s;
  for (std::size_t i = 1; i < dir.size(); ++i)
    if (dir[i].first == dir[i - 1].first) ++s.directed_repeats;
  std::vector<uint64_t> und(dir.size());
  for (std::size_t i = 0; i < dir.size(); ++i) {
    const uint32_t a = uint32_t(dir[i].first >> 32), b = uint32_t(dir[i].first);
    und[i] = a < b ? (uint64_t(a) << 32) | b : (uint64_t(b) << 32) | a;
  }
  std::sort(und.begin(), und.end());
  for (std::size_t i = 0; i < und.size();) {
    std::size_t j = i;
    while (j < und.size() && und[j] == und[i]) ++j;
    const std::size_t n = j - i;
    ++s.edges;
    if (n == 1) {
      ++s.boundary;
      s.boundary_length += edge_len(m, uint32_t(und[i] >> 32), uint32_t(und[i]));
    } else if (n == 2) {
      ++s.interior;
    } else {
      ++s.nonmanifold;
    }
    i = j;
  }
  return s;
}

// A closed, consistently oriented 2-manifold: every edge in exactly two triangles, once per direction.
void require_closed_manifold(const Mesh& m) {
  const EdgeStats s = edge_stats(m);
  CHECK(s.boundary == 0);
  CHECK(s.nonmanifold == 0);
  CHECK(s.directed_repeats == 0);
}

// Octahedron with outward winding; vertices 0:+X 1:-X 2:+Y 3:-Y 4:+Z 5:-Z.
Mesh octahedron(double r = 1.0) {
  Mesh m;
  m.positions = {{r, 0, 0}, {-r, 0, 0}, {0, r, 0}, {0, -r, 0}, {0, 0, r}, {0, 0, -r}};
  for (int sx = 0; sx < 2; ++sx)
    for (int sy = 0; sy < 2; ++sy)
      for (int sz = 0; sz < 2; ++sz) {
        const uint32_t x = uint32_t(sx), y = uint32_t(2 + sy), z = uint32_t(4 + sz);
        if ((sx + sy + sz) % 2 == 0) m.triangles.push_back({x, y, z});
        else m.triangles.push_back({x, z, y});
      }
  return m;
}

Mesh tetrahedron() {
  Mesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  m.triangles = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
  return m;
}

std::string octahedron_obj() {
  const Mesh m = octahedron();
  std::string s = "# octahedron\n";
  for (const auto& p : m.positions) s += "v " + std::to_string(p.x) + " " + std::to_string(p.y) + " " + std::to_string(p.z) + "\n";
  for (const auto& t : m.triangles)
    s += "f " + std::to_string(t[0] + 1) + " " + std::to_string(t[1] + 1) + " " + std::to_string(t[2] + 1) + "\n";
  return s;
}

template <class T>
void put(std::string& s, T v, bool big_endian = false) {
  char b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));
  if (big_endian) std::reverse(b, b + sizeof(T));
  s.append(b, sizeof(T));
}

std::string octahedron_ply_binary(bool big_endian = false, float nan_at_vertex = -1) {
  const Mesh m = octahedron();
  std::string s = std::string("ply\nformat ") + (big_endian ? "binary_big_endian" : "binary_little_endian") +
                  " 1.0\nelement vertex 6\nproperty float x\nproperty float y\nproperty float z\n"
                  "element face 8\nproperty list uchar int vertex_indices\nend_header\n";
  for (std::size_t i = 0; i < m.positions.size(); ++i) {
    const auto& p = m.positions[i];
    put(s, float(i == std::size_t(nan_at_vertex) ? std::nanf("") : p.x), big_endian);
    put(s, float(p.y), big_endian);
    put(s, float(p.z), big_endian);
  }
  for (const auto& t : m.triangles) {
    put(s, uint8_t(3));
    for (uint32_t v : t) put(s, int32_t(v), big_endian);
  }
  return s;
}

std::string octahedron_ply_ascii(const std::string& x0 = "1") {
  const Mesh m = octahedron();
  std::string s =
      "ply\nformat ascii 1.0\ncomment hand made\nelement vertex 6\nproperty float x\nproperty float y\n"
      "property float z\nelement face 8\nproperty list uchar int vertex_indices\nend_header\n";
  for (std::size_t i = 0; i < m.positions.size(); ++i) {
    const auto& p = m.positions[i];
    s += (i == 0 ? x0 : std::to_string(p.x)) + " " + std::to_string(p.y) + " " + std::to_string(p.z) + "\n";
  }
  for (const auto& t : m.triangles)
    s += "3 " + std::to_string(t[0]) + " " + std::to_string(t[1]) + " " + std::to_string(t[2]) + "\n";
  return s;
}

std::string octahedron_off(const std::string& x0 = "1") {
  const Mesh m = octahedron();
  std::string s = "OFF\n6 8 12\n";
  for (std::size_t i = 0; i < m.positions.size(); ++i) {
    const auto& p = m.positions[i];
    s += (i == 0 ? x0 : std::to_string(p.x)) + " " + std::to_string(p.y) + " " + std::to_string(p.z) + "\n";
  }
  for (const auto& t : m.triangles)
    s += "3 " + std::to_string(t[0]) + " " + std::to_string(t[1]) + " " + std::to_string(t[2]) + "\n";
  return s;
}

std::string tetra_stl_ascii(const std::string& first = "0") {
  const Mesh m = tetrahedron();
  std::string s = "solid tet\n";
  bool firstv = true;
  for (const auto& t : m.triangles) {
    s += "  facet normal 0 0 0\n    outer loop\n";
    for (uint32_t v : t) {
      const auto& p = m.positions[v];
      s += "      vertex " + (firstv ? first : std::to_string(p.x)) + " " + std::to_string(p.y) + " " +
           std::to_string(p.z) + "\n";
      firstv = false;
    }
    s += "    endloop\n  endfacet\n";
  }
  s += "endsolid tet\n";
  return s;
}

std::string tetra_stl_binary() {
  const Mesh m = tetrahedron();
  std::string s(80, ' ');
  put(s, uint32_t(m.triangles.size()));
  for (const auto& t : m.triangles) {
    for (int k = 0; k < 3; ++k) put(s, 0.0f);
    for (uint32_t v : t)
      for (int k = 0; k < 3; ++k) put(s, float(m.positions[v][k]));
    put(s, uint16_t(0));
  }
  return s;
}

// Refinement invariants that hold for any input.
void check_refined(const Mesh& before, const Mesh& after, double l_max) {
  REQUIRE(indices_valid(after));
  double longest = 0;
  for (const auto& t : after.triangles)
    for (int k = 0; k < 3; ++k) longest = std::max(longest, edge_len(after, t[k], t[(k + 1) % 3]));
  CHECK(longest <= l_max * (1 + 1e-12));
  CHECK(ptp::host::longest_edge(after) <= l_max * (1 + 1e-12));
  const double a0 = ptp::host::surface_area(before), a1 = ptp::host::surface_area(after);
  CHECK(std::fabs(a1 - a0) <= 1e-9 * a0);
  // Original vertices are kept in place (refinement only appends).
  REQUIRE(after.positions.size() >= before.positions.size());
  for (std::size_t i = 0; i < before.positions.size(); ++i) REQUIRE(after.positions[i] == before.positions[i]);
  // Conformity: boundary length and edge usage are preserved (a T-junction adds boundary edges).
  const EdgeStats e0 = edge_stats(before), e1 = edge_stats(after);
  CHECK(e1.nonmanifold == 0);
  CHECK(e1.directed_repeats == e0.directed_repeats);
  CHECK(std::fabs(e1.boundary_length - e0.boundary_length) <= 1e-9 * std::max(1e-300, e0.boundary_length));
  if (e0.boundary == 0) CHECK(e1.boundary == 0);
}

// For every refined triangle, finds the parent face (centroid inside it, in its plane) and checks
// that the child's normal points the same way. Only for small inputs (O(parents * children)).
void check_child_orientation(const Mesh& parent, const Mesh& child) {
  std::size_t matched = 0;
  for (const auto& c : child.triangles) {
    const glm::dvec3 g = (child.positions[c[0]] + child.positions[c[1]] + child.positions[c[2]]) / 3.0;
    const glm::dvec3 nc = normal_of(child, c);
    bool found = false;
    for (const auto& p : parent.triangles) {
      const glm::dvec3 a = parent.positions[p[0]], b = parent.positions[p[1]], d = parent.positions[p[2]];
      const glm::dvec3 n = glm::cross(b - a, d - a);
      const double nn = glm::length(n);
      if (std::fabs(glm::dot(g - a, n)) > 1e-9 * nn) continue;  // not in this plane
      // Inside test via sub-triangle normals.
      const bool inside = glm::dot(glm::cross(b - a, g - a), n) >= 0 && glm::dot(glm::cross(d - b, g - b), n) >= 0 &&
                          glm::dot(glm::cross(a - d, g - d), n) >= 0;
      if (!inside) continue;
      found = true;
      CHECK(glm::dot(nc, n) > 0);
      break;
    }
    matched += found;
  }
  CHECK(matched == child.triangles.size());
}

}  // namespace

// =============================================================================================
// Loading real meshes (../shared/meshes, see MANIFEST.md)
// =============================================================================================

namespace {
struct Expect {
  const char* file;
  std::size_t vertices, faces;   // MANIFEST.md "Counts"
  std::size_t duplicates;        // MANIFEST.md where stated (dragon 1254, buddha 24, xyzrgb 1), else see note
  std::size_t degenerate;
  std::size_t unreferenced;      // MANIFEST.md "unreferenced vertices"
  std::size_t out_vertices;      // distinct positions used by the kept triangles (independent recount)
  double area;                   // area of the kept triangles
  glm::dvec3 lo, hi;             // MANIFEST.md bounding box
  long boundary_edges;           // MANIFEST.md boundary edges when welding/cleanup cannot change it, else -1
  bool watertight;               // MANIFEST.md
};
// Values not in MANIFEST.md (sibenik duplicates/degenerates, output vertex counts, areas of meshes
// that lose duplicate faces) were recounted with an independent Python script reading the files
// directly (float32 coordinates, exact-position welding, fan triangulation, exact zero-area test).
const Expect kExpect[] = {
    {"stanford_bunny.obj", 35947, 69451, 0, 0, 1113, 34834, 0.0571288, {-0.09469, 0.032987, -0.061874},
     {0.061009, 0.187321, 0.0588}, 223, false},
    {"stanford_dragon_res3.obj", 22998, 47794, 1254, 0, 16, 22982, 0.0718877, {-0.107673, 0.052774, -0.050051},
     {0.095982, 0.196644, 0.040826}, -1, false},
    {"stanford_xyzrgb_dragon_100k.ply", 50002, 100000, 1, 0, 0, 50002, 39867.5, {-98.6693, -41.3035, -57.2507},
     {103.146, 49.2598, 76.8579}, -1, false},
    {"stanford_happy_buddha_100k.obj", 49950, 100000, 24, 0, 0, 49950, 5.58869, {-0.460955, -1.00222, -0.323877},
     {0.35222, 0.9775, 0.490175}, -1, false},
    {"human_smplx_neutral.obj", 10475, 20908, 0, 0, 0, 10475, 1.837, {-0.818962, 0, -0.151764},
     {0.818983, 1.72109, 0.142237}, 32, false},
    {"human_smpl_male.obj", 6890, 13776, 0, 0, 0, 6890, 1.96045, {-0.917859, 0, -0.127932},
     {0.91954, 1.79112, 0.180523}, 0, true},
    {"airplane_yahoojapan.obj", 8730, 17456, 0, 0, 0, 8730, 125.391, {-7.71045, -6.63918, 0.00200569},
     {6.97638, 6.64685, 4.36923}, 0, true},
    {"sibenik.ply", 40981, 75284, 218, 9, 2, 40122, 7218.59, {-20.1411, -15.3123, -8.4968},
     {20.1411, 15.3, 8.4968}, -1, false},
    {"spot_23k.obj", 11533, 23062, 0, 0, 0, 11533, 5.57697, {-0.463426, -0.730229, -0.699571},
     {0.464191, 1.01738, 1.0776}, 0, true},
    {"utah_teapot.obj", 3644, 6320, 0, 0, 0, 3241, 52.6608, {-3, 0, -2}, {3.434, 3.15, 2}, -1, false},
};
}  // namespace

TEST_CASE("shared mesh directory is present", "[mesh][load]") {
  INFO("looking for " << shared_meshes());
  REQUIRE(fs::is_directory(shared_meshes()));
  REQUIRE(fs::exists(shared_meshes() / "MANIFEST.md"));
}

TEST_CASE("load the uncompressed shared meshes with MANIFEST.md counts", "[mesh][load]") {
  REQUIRE(fs::is_directory(shared_meshes()));
  for (const Expect& x : kExpect) {
    SECTION(x.file) {
      const fs::path p = shared_meshes() / x.file;
      REQUIRE(fs::exists(p));
      LoadReport r;
      const Mesh m = ptp::host::load_mesh(p.string(), &r);
      CHECK(r.vertices_read == x.vertices);
      CHECK(r.faces_read == x.faces);
      CHECK(r.dropped_duplicate == x.duplicates);
      CHECK(r.dropped_degenerate == x.degenerate);
      CHECK(r.dropped_invalid == 0);
      CHECK(r.unreferenced_vertices == x.unreferenced);
      // All these files are pure triangle meshes: every face is kept or dropped for a reason.
      CHECK(r.triangles + r.dropped_duplicate + r.dropped_degenerate + r.dropped_invalid == x.faces);
      CHECK(r.triangles == m.triangles.size());
      CHECK(m.positions.size() == x.out_vertices);
      REQUIRE(indices_valid(m));
      CHECK(ptp::host::surface_area(m) == Approx(x.area).epsilon(2e-5));
      const auto b = ptp::host::bounds(m);
      const double tol = 1e-5 * glm::length(x.hi - x.lo);
      for (int k = 0; k < 3; ++k) {
        CHECK(b.lo[k] == Approx(x.lo[k]).margin(tol));
        CHECK(b.hi[k] == Approx(x.hi[k]).margin(tol));
      }
      // No degenerate triangle survives.
      std::size_t degenerate = 0;
      for (const auto& t : m.triangles)
        if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2] || glm::length(normal_of(m, t)) == 0.0) ++degenerate;
      CHECK(degenerate == 0);
      const EdgeStats e = edge_stats(m);
      if (x.boundary_edges >= 0) CHECK(e.boundary == std::size_t(x.boundary_edges));
      if (x.watertight) require_closed_manifold(m);
      CHECK(ptp::host::longest_edge(m) > 0.0);
      CHECK(ptp::host::longest_edge(m) < glm::length(x.hi - x.lo));
    }
  }
}

TEST_CASE("dragon_res3 reports its 1,254 duplicated faces", "[mesh][load]") {
  REQUIRE(fs::is_directory(shared_meshes()));
  LoadReport r;
  const Mesh m = ptp::host::load_mesh((shared_meshes() / "stanford_dragon_res3.obj").string(), &r);
  CHECK(r.dropped_duplicate == 1254);
  CHECK(r.triangles == 47794 - 1254);
  // No two kept triangles share their vertex set.
  std::vector<Tri> keys;
  for (auto t : m.triangles) {
    std::sort(t.begin(), t.end());
    keys.push_back(t);
  }
  std::sort(keys.begin(), keys.end());
  CHECK(std::adjacent_find(keys.begin(), keys.end()) == keys.end());
}

// =============================================================================================
// Loading hand-made files
// =============================================================================================

TEST_CASE("a quad OBJ fan-triangulates into 2 triangles keeping the winding", "[mesh][load]") {
  TempDir td;
  const std::string p = td.file("quad.obj", "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n");
  LoadReport r;
  const Mesh m = ptp::host::load_mesh(p, &r);
  CHECK(r.faces_read == 1);
  CHECK(r.vertices_read == 4);
  CHECK(r.triangles == 2);
  REQUIRE(m.triangles.size() == 2);
  CHECK(m.positions.size() == 4);
  for (const auto& t : m.triangles) {
    const glm::dvec3 n = normal_of(m, t);
    CHECK(n.z > 0);
    CHECK(n.x == 0);
    CHECK(n.y == 0);
  }
  CHECK(ptp::host::surface_area(m) == Approx(1.0));
  CHECK(ptp::host::longest_edge(m) == Approx(std::sqrt(2.0)));
  const auto b = ptp::host::bounds(m);
  CHECK(b.lo == glm::dvec3(0, 0, 0));
  CHECK(b.hi == glm::dvec3(1, 1, 0));
  CHECK(b.centre() == glm::dvec3(0.5, 0.5, 0));
}

TEST_CASE("OBJ variants: pentagon, v/vt/vn references, negative indices, CRLF", "[mesh][load]") {
  TempDir td;
  LoadReport r;
  Mesh m = ptp::host::load_mesh(
      td.file("pent.obj", "v 0 0 0\nv 2 0 0\nv 3 1 0\nv 1 2 0\nv -1 1 0\nvt 0 0\nvn 0 0 1\n"
                          "f 1/1/1 2/1/1 3/1/1 4/1/1 5/1/1\n"),
      &r);
  CHECK(r.faces_read == 1);
  CHECK(r.triangles == 3);
  for (const auto& t : m.triangles) CHECK(normal_of(m, t).z > 0);
  m = ptp::host::load_mesh(td.file("neg.obj", "v 0 0 0\r\nv 1 0 0\r\nv 0 1 0\r\nf -3 -2 -1\r\n"), &r);
  CHECK(r.triangles == 1);
  CHECK(normal_of(m, m.triangles[0]).z > 0);
}

TEST_CASE("OBJ cleanup: duplicates by position, degenerates, bad indices, unreferenced", "[mesh][load]") {
  TempDir td;
  const std::string obj =
      "v 0 0 0\n"   // 1
      "v 1 0 0\n"   // 2
      "v 0 1 0\n"   // 3
      "v 1 1 0\n"   // 4
      "v 0 0 0\n"   // 5  same position as 1
      "v 2 0 0\n"   // 6  collinear with 1, 2
      "v 9 9 9\n"   // 7  unreferenced
      "f 1 2 3\n"   // kept
      "f 2 4 3\n"   // kept
      "f 5 2 3\n"   // duplicate of the first by position (vertex 5 welds to 1)
      "f 3 2 1\n"   // same set, reversed winding: duplicate
      "f 1 2 6\n"   // zero area: degenerate
      "f 1 5 2\n"   // 1 and 5 weld: repeated vertex, degenerate
      "f 1 2 99\n"  // index out of range: invalid
      "f 1 2\n";    // fewer than 3 vertices: invalid
  LoadReport r;
  const Mesh m = ptp::host::load_mesh(td.file("dirty.obj", obj), &r);
  CHECK(r.vertices_read == 7);
  CHECK(r.faces_read == 8);
  CHECK(r.triangles == 2);
  CHECK(r.dropped_duplicate == 2);
  CHECK(r.dropped_degenerate == 2);
  CHECK(r.dropped_invalid == 2);
  CHECK(r.unreferenced_vertices == 1);
  CHECK(m.positions.size() == 4);
  REQUIRE(m.triangles.size() == 2);
  for (const auto& t : m.triangles) CHECK(normal_of(m, t).z > 0);
}

TEST_CASE("PLY (ascii, binary LE/BE), OFF and STL (ascii/binary) load", "[mesh][load]") {
  TempDir td;
  auto check_oct = [](const Mesh& m, const LoadReport& r) {
    CHECK(r.vertices_read == 6);
    CHECK(r.faces_read == 8);
    CHECK(r.triangles == 8);
    CHECK(m.positions.size() == 6);
    require_closed_manifold(m);
    for (const auto& t : m.triangles) {  // outward winding survived
      const glm::dvec3 g = (m.positions[t[0]] + m.positions[t[1]] + m.positions[t[2]]) / 3.0;
      CHECK(glm::dot(normal_of(m, t), g) > 0);
    }
    CHECK(ptp::host::surface_area(m) == Approx(4.0 * std::sqrt(3.0)));
  };
  LoadReport r;
  SECTION("ply ascii") { check_oct(ptp::host::load_mesh(td.file("o.ply", octahedron_ply_ascii()), &r), r); }
  SECTION("ply binary little endian") { check_oct(ptp::host::load_mesh(td.file("o.ply", octahedron_ply_binary()), &r), r); }
  SECTION("ply binary big endian") { check_oct(ptp::host::load_mesh(td.file("o.ply", octahedron_ply_binary(true)), &r), r); }
  SECTION("off") { check_oct(ptp::host::load_mesh(td.file("o.off", octahedron_off()), &r), r); }
  SECTION("obj upper-case extension") { check_oct(ptp::host::load_mesh(td.file("o.OBJ", octahedron_obj()), &r), r); }
  SECTION("ply quad face") {
    const std::string ply =
        "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\n"
        "element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n4 0 1 2 3\n";
    const Mesh m = ptp::host::load_mesh(td.file("q.ply", ply), &r);
    CHECK(r.faces_read == 1);
    CHECK(r.triangles == 2);
    for (const auto& t : m.triangles) CHECK(normal_of(m, t).z > 0);
  }
  SECTION("stl ascii and binary") {
    for (const std::string& content : {tetra_stl_ascii(), tetra_stl_binary()}) {
      const Mesh m = ptp::host::load_mesh(td.file("t.stl", content), &r);
      CHECK(r.faces_read == 4);
      CHECK(r.triangles == 4);
      CHECK(m.positions.size() == 4);  // the STL reader welds corners
      require_closed_manifold(m);
      const Mesh ref = tetrahedron();
      CHECK(ptp::host::surface_area(m) == Approx(ptp::host::surface_area(ref)));
      // Outward winding (signed volume positive, as in the reference).
      double vol = 0;
      for (const auto& t : m.triangles)
        vol += glm::dot(m.positions[t[0]], glm::cross(m.positions[t[1]], m.positions[t[2]])) / 6.0;
      CHECK(vol == Approx(1.0 / 6.0));
    }
  }
}

TEST_CASE("bad mesh files raise ptp::Error naming the file and the problem", "[mesh][load][errors]") {
  TempDir td;
  SECTION("missing") { expect_load_error(td.path("nope.obj"), "not found"); }
  SECTION("directory") {
    fs::create_directories(td.dir / "sub.obj");
    expect_load_error(td.path("sub.obj"), "not a regular file");
  }
  SECTION("empty") {
    expect_load_error(td.file("empty.obj", ""), "empty");
    expect_load_error(td.file("empty.ply", ""), "empty");
    expect_load_error(td.file("blank.off", "  \n\n"), "empty");
  }
  SECTION("unknown extension") {
    expect_load_error(td.file("mesh.xyz", octahedron_obj()), "unknown");
    expect_load_error(td.file("mesh", octahedron_obj()), "unknown");
  }
  SECTION("compressed") { expect_load_error(td.file("mesh.obj.gz", "\x1f\x8b"), "compressed"); }
  SECTION("NaN / Inf coordinates") {
    expect_load_error(td.file("nan.obj", "v nan 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"), "NaN");
    expect_load_error(td.file("inf.obj", "v 0 0 0\nv inf 0 0\nv 0 1 0\nf 1 2 3\n"), "NaN/Inf");
    expect_load_error(td.file("huge.obj", "v 0 0 0\nv 1e300 0 0\nv 0 1 0\nf 1 2 3\n"), "NaN/Inf");
    expect_load_error(td.file("nan.ply", octahedron_ply_ascii("nan")), "NaN");
    expect_load_error(td.file("nanb.ply", octahedron_ply_binary(false, 2)), "NaN");
    expect_load_error(td.file("nan.off", octahedron_off("-nan")), "NaN");
    expect_load_error(td.file("nan.stl", tetra_stl_ascii("nan")), "NaN");
  }
  SECTION("truncated binary PLY") {
    const std::string full = octahedron_ply_binary();
    expect_load_error(td.file("cut_faces.ply", full.substr(0, full.size() - 7)), "truncated");
    const std::size_t header = full.find("end_header\n") + 11;
    expect_load_error(td.file("cut_vertices.ply", full.substr(0, header + 30)), "truncated");
    expect_load_error(td.file("cut_header.ply", full.substr(0, header - 5)), "truncated");
    // A real file cut in half.
    const std::string sib = slurp(shared_meshes() / "sibenik.ply");
    REQUIRE(sib.size() > 1000);
    expect_load_error(td.file("sibenik_half.ply", sib.substr(0, sib.size() / 2)), "truncated");
  }
  SECTION("truncated ascii PLY") {
    const std::string full = octahedron_ply_ascii();
    expect_load_error(td.file("cut.ply", full.substr(0, full.size() - 8)), "truncated");
  }
  SECTION("truncated OBJ") {
    const std::string obj = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 3\nf 2 4 3\n";
    expect_load_error(td.file("cut_face.obj", obj.substr(0, obj.size() - 4)), "truncated");  // "f 2"
    expect_load_error(td.file("cut_vertex.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nv 1 1"), "truncated");
    expect_load_error(td.file("cut_number.obj", "v 0 0 0\nv 1 0 0\nf 1 2 3\nv 0 1 2."), "truncated");
    // A real MeshLab file cut at a line boundary in the face section: the header counts catch it.
    const std::string bunny = slurp(shared_meshes() / "stanford_bunny.obj");
    REQUIRE(bunny.size() > 1000);
    const std::size_t cut = bunny.find('\n', bunny.size() * 3 / 4) + 1;
    expect_load_error(td.file("bunny_cut.obj", bunny.substr(0, cut)), "truncated");
  }
  SECTION("truncated OFF and STL") {
    const std::string off = octahedron_off();
    expect_load_error(td.file("cut.off", off.substr(0, off.size() - 10)), "truncated");
    const std::string stlb = tetra_stl_binary();
    expect_load_error(td.file("cutb.stl", stlb.substr(0, stlb.size() - 20)), "truncated");
    const std::string stla = tetra_stl_ascii();
    expect_load_error(td.file("cuta.stl", stla.substr(0, stla.size() / 2)), "truncated");
  }
  SECTION("no faces left") {
    expect_load_error(td.file("points.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\n"), "no valid triangles");
    expect_load_error(td.file("flat.obj", "v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\nf 1 3 2\n"), "no valid triangles");
    expect_load_error(td.file("comments.obj", "# nothing here\n"), "no valid triangles");
  }
  SECTION("malformed") {
    expect_load_error(td.file("bad.ply", "ply\nformat ascii 1.0\nelement vertex 3\nproperty floaty x\nend_header\n"),
                      "PLY");
    expect_load_error(td.file("bad2.ply", "not a ply\n"), "not a PLY");
    expect_load_error(td.file("bad.off", "HELLO\n1 2 3\n"), "not an OFF");
    expect_load_error(td.file("bad.obj", "v 0 0 zero\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"), "malformed");
  }
}

TEST_CASE("load_mesh never crashes on garbage or arbitrarily truncated input", "[mesh][load][errors]") {
  TempDir td;
  std::mt19937 rng(1234);
  for (const char* ext : {".obj", ".ply", ".off", ".stl"}) {
    for (int trial = 0; trial < 8; ++trial) {
      std::string junk(std::size_t(50 + rng() % 3000), '\0');
      for (char& c : junk) c = char(rng());
      const std::string p = td.file(std::string("junk") + ext, junk);
      CHECK_THROWS_AS(ptp::host::load_mesh(p), ptp::Error);
    }
  }
  // Every prefix of small valid files: either a ptp::Error or a valid mesh, never anything else.
  const std::vector<std::pair<std::string, std::string>> files = {
      {".ply", octahedron_ply_binary()}, {".ply", octahedron_ply_ascii()}, {".obj", octahedron_obj()},
      {".off", octahedron_off()},        {".stl", tetra_stl_binary()},     {".stl", tetra_stl_ascii()}};
  std::size_t loaded = 0, rejected = 0;
  for (const auto& f : files) {
    for (std::size_t n = 0; n < f.second.size(); ++n) {
      const std::string p = td.file("prefix" + f.first, f.second.substr(0, n));
      try {
        const Mesh m = ptp::host::load_mesh(p);
        REQUIRE(indices_valid(m));
        REQUIRE(!m.triangles.empty());
        ++loaded;
      } catch (const ptp::Error&) {
        ++rejected;
      }
    }
    // For binary formats every strict prefix is an error.
    if (f.first == ".ply" && f.second.compare(0, 20, "ply\nformat binary_li") == 0) CHECK(loaded == 0);
  }
  CHECK(rejected > 0);
}

// =============================================================================================
// Measures
// =============================================================================================

TEST_CASE("bounds, surface_area, longest_edge on simple shapes", "[mesh]") {
  const Mesh o = octahedron(2.0);
  const auto b = ptp::host::bounds(o);
  CHECK(b.lo == glm::dvec3(-2, -2, -2));
  CHECK(b.hi == glm::dvec3(2, 2, 2));
  CHECK(b.extent() == glm::dvec3(4, 4, 4));
  CHECK(ptp::host::surface_area(o) == Approx(8 * std::sqrt(3.0) / 4 * 8.0));  // 8 faces, edge 2*sqrt2
  CHECK(ptp::host::longest_edge(o) == Approx(2 * std::sqrt(2.0)));
  const Mesh empty;
  CHECK(ptp::host::surface_area(empty) == 0.0);
  CHECK(ptp::host::longest_edge(empty) == 0.0);
  CHECK(ptp::host::bounds(empty).extent() == glm::dvec3(0.0));
}

// =============================================================================================
// Refinement
// =============================================================================================

TEST_CASE("refine a single triangle", "[mesh][refine]") {
  Mesh m;
  m.positions = {{0, 0, 0}, {3, 0, 0}, {0, 4, 0.5}};
  m.triangles = {{0, 1, 2}};
  const Mesh before = m;
  const double l_max = 0.37;
  ptp::host::refine_to_edge_length(m, l_max);
  CHECK(m.triangles.size() > 100);
  check_refined(before, m, l_max);
  check_child_orientation(before, m);
  // The boundary is the original perimeter, split without gaps.
  const EdgeStats e = edge_stats(m);
  CHECK(e.boundary_length == Approx(3.0 + std::sqrt(9.0 + 16.25) + std::sqrt(16.25)).epsilon(1e-12));
  CHECK(e.directed_repeats == 0);
  // Euler characteristic of a disc.
  CHECK(long(m.positions.size()) - long(e.edges) + long(m.triangles.size()) == 1);
}

TEST_CASE("refine closed meshes: still closed, oriented, conforming", "[mesh][refine]") {
  for (const Mesh& input : {octahedron(1.0), tetrahedron()}) {
    for (double l_max : {0.9, 0.3, 0.05}) {
      Mesh m = input;
      ptp::host::refine_to_edge_length(m, l_max);
      INFO("l_max " << l_max << ", triangles " << m.triangles.size());
      check_refined(input, m, l_max);
      require_closed_manifold(m);
      const EdgeStats e = edge_stats(m);
      CHECK(long(m.positions.size()) - long(e.edges) + long(m.triangles.size()) == 2);  // sphere
      if (m.triangles.size() < 20000) check_child_orientation(input, m);
    }
  }
}

TEST_CASE("refine: no-op, limits and bad arguments", "[mesh][refine][errors]") {
  const Mesh o = octahedron();
  Mesh m = o;
  ptp::host::refine_to_edge_length(m, 10.0);  // already short enough
  CHECK(m.positions == o.positions);
  CHECK(m.triangles == o.triangles);
  ptp::host::refine_to_edge_length(m, ptp::host::longest_edge(o));  // exactly the longest edge
  CHECK(m.triangles == o.triangles);

  for (double bad : {0.0, -1.0, std::nan(""), HUGE_VAL}) {
    m = o;
    CHECK_THROWS_AS(ptp::host::refine_to_edge_length(m, bad), ptp::Error);
    CHECK(m.triangles == o.triangles);
  }
  // Limit from the area estimate and from the exact per-pass count; the mesh is left untouched.
  m = o;
  CHECK_THROWS_AS(ptp::host::refine_to_edge_length(m, 1e-4, 1000000), ptp::Error);
  CHECK(m.triangles == o.triangles);
  Mesh full = o;
  ptp::host::refine_to_edge_length(full, 0.1);
  const std::size_t n = full.triangles.size();
  m = o;
  CHECK_THROWS_AS(ptp::host::refine_to_edge_length(m, 0.1, n - 1), ptp::Error);
  CHECK(m.triangles == o.triangles);
  CHECK(m.positions == o.positions);
  m = o;
  CHECK_NOTHROW(ptp::host::refine_to_edge_length(m, 0.1, n));
  CHECK(m.triangles.size() == n);
  // Bad index.
  Mesh bad = o;
  bad.triangles.push_back({0, 1, 99});
  CHECK_THROWS_AS(ptp::host::refine_to_edge_length(bad, 0.5), ptp::Error);
}

TEST_CASE("refine: the adjacency carried through the refinement is triangle_neighbours of the result",
          "[mesh][refine][adjacency]") {
  // Independent expectation: triangle_neighbours rebuilt from the refined triangles' vertex fans.
  auto check = [](Mesh m, double l_max, ptp::host::RefineOptions opt, bool carried) {
    ptp::host::Adjacency nbr = {7};
    ptp::host::refine_to_edge_length(m, l_max, 200000000, opt, nullptr, &nbr);
    INFO("triangles " << m.triangles.size());
    if (!carried) {
      CHECK(nbr.empty());
      return;
    }
    REQUIRE(nbr.size() == 3 * m.triangles.size());
    const std::vector<uint32_t> want = ptp::host::triangle_neighbours(m);
    std::size_t differ = 0;
    for (std::size_t i = 0; i < want.size(); ++i) differ += nbr[i] != want[i];
    CHECK(differ == 0);
  };
  const ptp::host::RefineOptions pn{true, 60.0}, flat{false, 60.0};
  check(octahedron(1.0), 0.05, pn, true);   // closed
  check(tetrahedron(), 0.07, flat, true);   // closed, creases everywhere
  check(octahedron(1.0), 10.0, pn, true);   // nothing to split: the input's own
  Mesh disc;  // boundaries, and a triangle split on one edge only beside long ones
  disc.positions = {{0, 0, 0}, {3, 0, 0}, {0, 4, 0.5}, {3, 4, 0}, {1.5, -0.2, 0}};
  disc.triangles = {{0, 1, 2}, {1, 3, 2}, {0, 4, 1}};
  check(disc, 0.37, pn, true);
  Mesh fin = disc;  // a non-manifold edge (three triangles on 1-2) and an inconsistently wound one
  fin.positions.push_back({1.5, 2, 2});
  fin.positions.push_back({-1, -1, 0.3});
  fin.triangles.push_back({1, 2, 5});
  fin.triangles.push_back({0, 4, 6});
  check(fin, 0.3, pn, true);
  Mesh twice = disc;  // the same three vertices twice (a double-sided triangle): rebuilt instead
  twice.triangles.push_back({0, 2, 1});
  check(twice, 0.5, pn, false);
  Mesh degenerate = disc;  // a triangle repeating a vertex: rebuilt instead
  degenerate.triangles.push_back({3, 3, 1});
  check(degenerate, 0.5, pn, false);
}

TEST_CASE("refine: edges split through the carried adjacency as through the edge tables", "[mesh][refine][adjacency]") {
  // With `neighbours` an edge with a neighbour is numbered by the first of its two triangles, the
  // rest through the slices' edge tables; without it every edge goes through the tables.
  // Independent expectation: the tables-only refinement, the same vertices (bit for bit, in the
  // same order), triangles and trace. The meshes are fine enough that a level has several slices.
  auto check = [](const Mesh& in, double l_max, ptp::host::RefineOptions opt) {
    Mesh a = in, b = in;
    ptp::host::RefineTrace ta, tb;
    ptp::host::Adjacency nbr;
    ptp::host::refine_to_edge_length(a, l_max, 200000000, opt, &ta, &nbr);
    ptp::host::refine_to_edge_length(b, l_max, 200000000, opt, &tb, nullptr);
    INFO("triangles " << a.triangles.size());
    CHECK(a.triangles.size() > 20000);
    REQUIRE(nbr.size() == 3 * a.triangles.size());  // carried, so the carried numbering ran
    REQUIRE(a.triangles.size() == b.triangles.size());
    REQUIRE(a.positions.size() == b.positions.size());
    REQUIRE(ta.parents.size() == tb.parents.size());
    std::size_t tris_differ = 0, positions_differ = 0, parents_differ = 0;  // counted, not printed
    for (std::size_t i = 0; i < a.triangles.size(); ++i) tris_differ += a.triangles[i] != b.triangles[i];
    for (std::size_t i = 0; i < a.positions.size(); ++i)
      positions_differ += std::memcmp(&a.positions[i], &b.positions[i], sizeof(a.positions[i])) != 0;
    for (std::size_t i = 0; i < ta.parents.size(); ++i) parents_differ += ta.parents[i] != tb.parents[i];
    CHECK(tris_differ == 0);
    CHECK(positions_differ == 0);
    CHECK(parents_differ == 0);
    CHECK((ta.flat == tb.flat));
    CHECK(ta.pass_begin == tb.pass_begin);
  };
  const ptp::host::RefineOptions pn{true, 60.0}, flat{false, 60.0};
  check(octahedron(1.0), 0.02, pn);  // closed
  check(octahedron(1.0), 0.02, flat);
  Mesh fin;  // boundaries, a non-manifold edge (three triangles on 1-2), an inconsistently wound one
  fin.positions = {{0, 0, 0}, {3, 0, 0}, {0, 4, 0.5}, {3, 4, 0}, {1.5, -0.2, 0}, {1.5, 2, 2}, {-1, -1, 0.3}};
  fin.triangles = {{0, 1, 2}, {1, 3, 2}, {0, 4, 1}, {1, 2, 5}, {0, 4, 6}};
  check(fin, 0.06, pn);
}

TEST_CASE("refine the Stanford bunny (boundary and orientation preserved)", "[mesh][refine]") {
  REQUIRE(fs::is_directory(shared_meshes()));
  const Mesh bunny = ptp::host::load_mesh((shared_meshes() / "stanford_bunny.obj").string());
  Mesh m = bunny;
  const double l_max = 1.2e-3;
  ptp::host::refine_to_edge_length(m, l_max);
  INFO("refined to " << m.triangles.size() << " triangles");
  CHECK(m.triangles.size() > 2 * bunny.triangles.size());
  check_refined(bunny, m, l_max);
  const EdgeStats e0 = edge_stats(bunny), e1 = edge_stats(m);
  CHECK(e0.boundary == 223);  // MANIFEST.md
  CHECK(e1.directed_repeats == 0);
  // Euler characteristic is a topological invariant of conforming refinement.
  CHECK(long(m.positions.size()) - long(e1.edges) + long(m.triangles.size()) ==
        long(bunny.positions.size()) - long(e0.edges) + long(bunny.triangles.size()));
}

// crease_vertices against its definition, written out with a map from each undirected edge to its
// faces in triangle order: an edge of three or more faces, or of two whose unit normals meet at more
// than the crease angle, puts both its ends on a crease (a triangle repeating a vertex counts once
// per edge slot, as the refinement sees it).
namespace {
std::vector<char> crease_vertices_by_map(const Mesh& m, double crease_deg) {
  std::map<std::pair<uint32_t, uint32_t>, std::vector<uint32_t>> faces;
  for (std::size_t i = 0; i < m.triangles.size(); ++i)
    for (int k = 0; k < 3; ++k) {
      const uint32_t a = m.triangles[i][k], b = m.triangles[i][(k + 1) % 3];
      faces[{std::min(a, b), std::max(a, b)}].push_back(uint32_t(i));
    }
  auto unit = [&](uint32_t i) {
    const glm::dvec3 n = normal_of(m, m.triangles[i]);
    const double l = glm::length(n);
    return l > 0 ? n / l : glm::dvec3(0.0);
  };
  std::vector<char> on(m.positions.size(), 0);
  for (const auto& [e, f] : faces)
    if (f.size() > 2 || (f.size() == 2 && glm::dot(unit(f[0]), unit(f[1])) < std::cos(crease_deg * M_PI / 180.0)))
      on[e.first] = on[e.second] = 1;
  return on;
}
}  // namespace

TEST_CASE("crease_vertices: non-manifold edges, sharp and degenerate faces, as the definition says", "[mesh][refine]") {
  Mesh fin;  // boundaries, a non-manifold edge (three triangles on 1-2), a fold, a degenerate face
  fin.positions = {{0, 0, 0}, {3, 0, 0}, {0, 4, 0.5}, {3, 4, 0}, {1.5, -0.2, 0}, {1.5, 2, 2}, {-1, -1, 0.3}, {9, 9, 9}};
  fin.triangles = {{0, 1, 2}, {1, 3, 2}, {0, 4, 1}, {1, 2, 5}, {0, 4, 6}, {3, 3, 2}};
  const std::vector<char> on = ptp::host::crease_vertices(fin, 60.0);
  CHECK(on == crease_vertices_by_map(fin, 60.0));
  CHECK(on[1] == 1);  // the non-manifold edge 1-2
  CHECK(on[2] == 1);
  CHECK(on[7] == 0);  // unreferenced
  // A flat grid folded along one line: only the fold's vertices (and none at 30 deg, all at 60 deg).
  for (const double fold_deg : {30.0, 60.0, 90.0}) {
    Mesh g;
    const int n = 6;
    for (int y = 0; y <= n; ++y)
      for (int x = 0; x <= n; ++x) {
        const double u = x <= n / 2 ? x : n / 2 + (x - n / 2) * std::cos(fold_deg * M_PI / 180.0);
        const double h = x <= n / 2 ? 0.0 : (x - n / 2) * std::sin(fold_deg * M_PI / 180.0);
        g.positions.push_back({u, double(y), h});
      }
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x) {
        const uint32_t a = uint32_t(y * (n + 1) + x), b = a + 1, c = a + uint32_t(n + 1), d = c + 1;
        g.triangles.push_back({a, b, d});
        g.triangles.push_back({a, d, c});
      }
    const std::vector<char> c = ptp::host::crease_vertices(g, 45.0);
    CHECK(c == crease_vertices_by_map(g, 45.0));
    std::size_t count = 0;
    for (std::size_t v = 0; v < c.size(); ++v) {
      count += c[v];
      if (c[v]) CHECK(int(v % (n + 1)) == n / 2);
    }
    CHECK(count == (fold_deg > 45.0 ? std::size_t(n + 1) : 0));
  }
  // The bunny at two crease angles, and a random soup (repeated edges, degenerate triangles).
  const Mesh bunny = ptp::host::load_mesh((shared_meshes() / "stanford_bunny.obj").string());
  for (const double deg : {20.0, 60.0}) CHECK(ptp::host::crease_vertices(bunny, deg) == crease_vertices_by_map(bunny, deg));
  std::mt19937 rng(12);
  Mesh soup;
  for (int v = 0; v < 40; ++v)
    soup.positions.push_back({double(rng() % 100) / 10, double(rng() % 100) / 10, double(rng() % 100) / 10});
  for (int t = 0; t < 300; ++t) soup.triangles.push_back({uint32_t(rng() % 40), uint32_t(rng() % 40), uint32_t(rng() % 40)});
  CHECK(ptp::host::crease_vertices(soup, 60.0) == crease_vertices_by_map(soup, 60.0));
}

// Hidden benchmark (run with the tag "[perf]"): bunny refined to ~3 M triangles.
TEST_CASE("benchmark: bunny to ~3M triangles, refine", "[.][perf]") {
  REQUIRE(fs::is_directory(shared_meshes()));
  using clock = std::chrono::steady_clock;
  auto t0 = clock::now();
  LoadReport r;
  const Mesh bunny = ptp::host::load_mesh((shared_meshes() / "stanford_bunny.obj").string(), &r);
  auto t1 = clock::now();
  Mesh m = bunny;
  const double l_max = 3.2e-4;
  ptp::host::refine_to_edge_length(m, l_max);
  auto t2 = clock::now();
  auto ms = [](clock::duration d) { return std::chrono::duration<double, std::milli>(d).count(); };
  std::printf("load bunny: %.1f ms (%zu triangles)\n", ms(t1 - t0), bunny.triangles.size());
  std::printf("refine l_max=%g: %.1f ms -> %zu triangles, %zu vertices\n", l_max, ms(t2 - t1), m.triangles.size(),
              m.positions.size());
  check_refined(bunny, m, l_max);
}

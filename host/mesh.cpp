// Mesh loading (through OpenMesh's readers), cleanup, refinement and stripification.
//
// Loading strategy
// ----------------
// 1. The whole file is read into memory and pre-scanned by a small format-specific walker
//    (OBJ lines, PLY header + body, OFF, STL). The walker finds truncation, NaN/Inf coordinates
//    and malformed data *before* OpenMesh sees the file (OpenMesh's readers silently accept
//    several of these, and on some truncated inputs read uninitialised values), and it yields
//    the counts the file declares.
// 2. OpenMesh's IOManager parses the file into a recording importer (an
//    OpenMesh::IO::BaseImporter that stores the raw vertex list and the raw face index lists
//    exactly as the reader delivers them). No half-edge structure is built, so OpenMesh never
//    rejects or duplicates non-manifold input; all cleanup is ours and fully counted.
// 3. The counts OpenMesh delivered are cross-checked against the pre-scan.
// 4. Cleanup: vertices with bit-identical positions are welded; faces with bad indices are
//    dropped (invalid); polygons are fan-triangulated; triangles with a repeated welded vertex
//    or exactly zero area are dropped (degenerate); triangles whose set of welded vertices equals
//    that of an earlier triangle are dropped (duplicate; either winding). Vertices that no kept
//    triangle uses are not emitted.
//
// Counting conventions (LoadReport): dropped_invalid counts faces; dropped_degenerate and
// dropped_duplicate count triangles (after fan triangulation; for triangle meshes the same thing).
// Faces that OpenMesh's reader itself skips (OBJ faces with < 3 distinct vertices, STL facets
// whose corners coincide) are counted as degenerate (or invalid for OBJ faces with < 3 vertex
// references). unreferenced_vertices counts file vertices that no face of the file references
// (the usual meaning, as in MANIFEST.md); vertices that merely lose all their faces to the
// cleanup, and welded duplicates, are also not emitted but not counted there.
//
// Truncation: PLY, OFF and binary STL are walked completely against their declared counts, and
// an ASCII STL must end with 'endsolid'. OBJ has no counts, so a truncated OBJ is recognised by
// an incomplete last line (vertex with fewer than 3 numbers or a number ending in '.', 'e' or a
// sign; face with fewer than 3 references or a dangling '/') or by fewer vertices/faces than a
// MeshLab-style header comment ("# Vertices: N", "# Faces: M") declares. An OBJ without such a
// header, cut so that its last line still parses, cannot be told apart from a complete file.
//
// Coordinates: OpenMesh's readers deliver float precision (they parse into Vec3f).
// load_mesh serialises itself with a mutex (OpenMesh's readers are stateful singletons and the
// omerr() switch is global).

#include "host/mesh.hpp"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <mutex>
#include <sstream>
#include <unordered_map>
#include <unordered_set>
#include <utility>

#include <glm/geometric.hpp>

#include <OpenMesh/Core/IO/IOManager.hh>
#include <OpenMesh/Core/IO/MeshIO.hh>
#include <OpenMesh/Core/IO/importer/BaseImporter.hh>
#include <OpenMesh/Core/System/omstream.hh>

#include "models/util/error.hpp"

namespace ptp::host {
namespace {

// ------------------------------------------------------------------------------------------
// Small utilities
// ------------------------------------------------------------------------------------------

[[noreturn]] void fail(const std::string& path, const std::string& what) {
  throw ptp::Error("mesh '" + path + "': " + what);
}

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

bool is_space(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\f' || c == '\v'; }

// A value OpenMesh can represent (it stores coordinates as float).
bool finite_float(double v) {
  return std::isfinite(v) && std::fabs(v) <= static_cast<double>(std::numeric_limits<float>::max());
}

// Parses a whole token as a double (strtod syntax, so "nan"/"inf" are recognised and reported).
bool parse_double(const char* b, const char* e, double& out) {
  char buf[128];
  const std::size_t n = static_cast<std::size_t>(e - b);
  if (n == 0 || n >= sizeof buf) return false;
  std::memcpy(buf, b, n);
  buf[n] = '\0';
  char* end = nullptr;
  out = std::strtod(buf, &end);
  return end == buf + n;
}

bool parse_long(const char* b, const char* e, long long& out) {
  char buf[64];
  const std::size_t n = static_cast<std::size_t>(e - b);
  if (n == 0 || n >= sizeof buf) return false;
  std::memcpy(buf, b, n);
  buf[n] = '\0';
  char* end = nullptr;
  errno = 0;
  out = std::strtoll(buf, &end, 10);
  return end == buf + n && errno == 0;
}

// Whitespace tokenizer over [p, end) that can also report line boundaries.
struct Tokens {
  const char* p;
  const char* end;
  std::size_t line = 1;
  void skip_ws() {
    while (p < end && is_space(*p)) {
      if (*p == '\n') ++line;
      ++p;
    }
  }
  bool next(const char*& b, const char*& e) {
    skip_ws();
    if (p >= end) return false;
    b = p;
    while (p < end && !is_space(*p)) ++p;
    e = p;
    return true;
  }
  void skip_line() {
    while (p < end && *p != '\n') ++p;
    if (p < end) {
      ++p;
      ++line;
    }
  }
};

std::string token_str(const char* b, const char* e) {
  std::string s(b, static_cast<std::size_t>(std::min<std::ptrdiff_t>(e - b, 40)));
  return s;
}

// RAII: silence OpenMesh's own diagnostics (omerr/omlog/omout) while one of its readers runs;
// our ptp::Error messages carry the diagnosis instead.
class OmQuiet {
 public:
  OmQuiet() : err_(omerr().is_enabled()), log_(omlog().is_enabled()), out_(omout().is_enabled()) {
    omerr().disable();
    omlog().disable();
    omout().disable();
  }
  ~OmQuiet() {
    if (err_) omerr().enable();
    if (log_) omlog().enable();
    if (out_) omout().enable();
  }
  OmQuiet(const OmQuiet&) = delete;
  OmQuiet& operator=(const OmQuiet&) = delete;

 private:
  bool err_, log_, out_;
};

// ------------------------------------------------------------------------------------------
// Recording importer: stores what OpenMesh's reader delivers, nothing else.
// ------------------------------------------------------------------------------------------

class RecordingImporter final : public OpenMesh::IO::BaseImporter {
 public:
  std::vector<glm::dvec3> points;
  std::vector<int> face_index;          // concatenated vertex indices of all faces
  std::vector<std::size_t> face_begin{0};  // face f = face_index[face_begin[f] .. face_begin[f+1])
  std::size_t reserve_cap = 0;          // upper bound for reserve() (file size based)

  OpenMesh::VertexHandle add_vertex(const OpenMesh::Vec3f& p) override {
    points.emplace_back(p[0], p[1], p[2]);
    return OpenMesh::VertexHandle(static_cast<int>(points.size() - 1));
  }
  OpenMesh::VertexHandle add_vertex(const OpenMesh::Vec3d& p) override {
    points.emplace_back(p[0], p[1], p[2]);
    return OpenMesh::VertexHandle(static_cast<int>(points.size() - 1));
  }
  OpenMesh::VertexHandle add_vertex() override {
    points.emplace_back(0.0);
    return OpenMesh::VertexHandle(static_cast<int>(points.size() - 1));
  }
  void set_point(OpenMesh::VertexHandle vh, const OpenMesh::Vec3f& p) override {
    if (vh.idx() >= 0 && static_cast<std::size_t>(vh.idx()) < points.size())
      points[static_cast<std::size_t>(vh.idx())] = glm::dvec3(p[0], p[1], p[2]);
  }
  OpenMesh::FaceHandle add_face(const VHandles& idx) override {
    for (const auto& vh : idx) face_index.push_back(vh.idx());
    face_begin.push_back(face_index.size());
    return OpenMesh::FaceHandle(static_cast<int>(face_begin.size() - 2));
  }
  std::size_t n_vertices() const override { return points.size(); }
  std::size_t n_faces() const override { return face_begin.size() - 1; }
  std::size_t n_edges() const override { return 0; }
  void reserve(unsigned int nv, unsigned int /*ne*/, unsigned int nf) override {
    points.reserve(std::min<std::size_t>(nv, reserve_cap));
    face_begin.reserve(std::min<std::size_t>(nf, reserve_cap) + 1);
    face_index.reserve(std::min<std::size_t>(3 * static_cast<std::size_t>(nf), reserve_cap));
  }

  // Everything else: attributes we do not use.
  OpenMesh::HalfedgeHandle add_edge(OpenMesh::VertexHandle, OpenMesh::VertexHandle) override {
    return OpenMesh::HalfedgeHandle();
  }
  OpenMesh::FaceHandle add_face(OpenMesh::HalfedgeHandle) override { return OpenMesh::FaceHandle(); }
  void add_face_texcoords(OpenMesh::FaceHandle, OpenMesh::VertexHandle,
                          const std::vector<OpenMesh::Vec2f>&) override {}
  void add_face_texcoords(OpenMesh::FaceHandle, OpenMesh::VertexHandle,
                          const std::vector<OpenMesh::Vec3f>&) override {}
  void set_face_texindex(OpenMesh::FaceHandle, int) override {}
  void set_halfedge(OpenMesh::VertexHandle, OpenMesh::HalfedgeHandle) override {}
  void set_normal(OpenMesh::VertexHandle, const OpenMesh::Vec3f&) override {}
  void set_normal(OpenMesh::VertexHandle, const OpenMesh::Vec3d&) override {}
  void set_color(OpenMesh::VertexHandle, const OpenMesh::Vec3uc&) override {}
  void set_color(OpenMesh::VertexHandle, const OpenMesh::Vec4uc&) override {}
  void set_color(OpenMesh::VertexHandle, const OpenMesh::Vec3f&) override {}
  void set_color(OpenMesh::VertexHandle, const OpenMesh::Vec4f&) override {}
  void set_texcoord(OpenMesh::VertexHandle, const OpenMesh::Vec2f&) override {}
  void set_status(OpenMesh::VertexHandle, const OpenMesh::Attributes::StatusInfo&) override {}
  void set_next(OpenMesh::HalfedgeHandle, OpenMesh::HalfedgeHandle) override {}
  void set_face(OpenMesh::HalfedgeHandle, OpenMesh::FaceHandle) override {}
  void request_face_texcoords2D() override {}
  void set_texcoord(OpenMesh::HalfedgeHandle, const OpenMesh::Vec2f&) override {}
  void set_texcoord(OpenMesh::VertexHandle, const OpenMesh::Vec3f&) override {}
  void set_texcoord(OpenMesh::HalfedgeHandle, const OpenMesh::Vec3f&) override {}
  void set_status(OpenMesh::HalfedgeHandle, const OpenMesh::Attributes::StatusInfo&) override {}
  void set_color(OpenMesh::EdgeHandle, const OpenMesh::Vec3uc&) override {}
  void set_color(OpenMesh::EdgeHandle, const OpenMesh::Vec4uc&) override {}
  void set_color(OpenMesh::EdgeHandle, const OpenMesh::Vec3f&) override {}
  void set_color(OpenMesh::EdgeHandle, const OpenMesh::Vec4f&) override {}
  void set_status(OpenMesh::EdgeHandle, const OpenMesh::Attributes::StatusInfo&) override {}
  void set_normal(OpenMesh::FaceHandle, const OpenMesh::Vec3f&) override {}
  void set_normal(OpenMesh::FaceHandle, const OpenMesh::Vec3d&) override {}
  void set_color(OpenMesh::FaceHandle, const OpenMesh::Vec3uc&) override {}
  void set_color(OpenMesh::FaceHandle, const OpenMesh::Vec4uc&) override {}
  void set_color(OpenMesh::FaceHandle, const OpenMesh::Vec3f&) override {}
  void set_color(OpenMesh::FaceHandle, const OpenMesh::Vec4f&) override {}
  void set_status(OpenMesh::FaceHandle, const OpenMesh::Attributes::StatusInfo&) override {}
  void add_texture_information(int, std::string) override {}
};

// What the pre-scan learned about the file.
struct Prescan {
  std::size_t vertices = 0;       // vertices the file declares / contains
  std::size_t faces = 0;          // faces the file declares / contains
  bool vertices_known = false;    // `vertices` must equal what OpenMesh delivers
  std::size_t short_faces = 0;    // OBJ faces with fewer than 3 vertex references
};

// ------------------------------------------------------------------------------------------
// OBJ pre-scan
// ------------------------------------------------------------------------------------------

Prescan prescan_obj(const std::string& path, const std::string& buf) {
  Prescan ps;
  const char* p = buf.data();
  const char* end = p + buf.size();
  const bool unterminated = !buf.empty() && buf.back() != '\n';
  long long declared_v = -1, declared_f = -1;
  bool in_header = true;
  std::size_t line_no = 0;
  while (p < end) {
    ++line_no;
    const char* lb = p;
    const char* le = static_cast<const char*>(std::memchr(p, '\n', static_cast<std::size_t>(end - p)));
    if (!le) le = end;
    p = (le < end) ? le + 1 : end;
    const bool last = (p >= end);
    while (lb < le && is_space(*lb)) ++lb;
    const char* te = le;
    while (te > lb && is_space(te[-1])) --te;
    if (lb == te) continue;
    if (*lb == '#') {
      if (in_header) {  // MeshLab-style header counts: "# Vertices: N" / "# Faces: M"
        std::string c(lb, te);
        unsigned long long n = 0;
        if (std::sscanf(c.c_str(), "# Vertices: %llu", &n) == 1) declared_v = static_cast<long long>(n);
        if (std::sscanf(c.c_str(), "# Faces: %llu", &n) == 1) declared_f = static_cast<long long>(n);
      }
      continue;
    }
    in_header = false;
    Tokens tk{lb, te};
    const char *kb = lb, *ke = lb;
    tk.next(kb, ke);
    const std::size_t klen = static_cast<std::size_t>(ke - kb);
    const bool cut_here = last && unterminated;
    if (klen == 1 && *kb == 'v') {
      double c[3];
      int n = 0;
      const char *b, *e;
      while (n < 3 && tk.next(b, e)) {
        if (!parse_double(b, e, c[n])) {
          if (cut_here) fail(path, "truncated OBJ file (last line " + std::to_string(line_no) + " is incomplete)");
          fail(path, "line " + std::to_string(line_no) + ": malformed vertex coordinate '" + token_str(b, e) + "'");
        }
        if (!finite_float(c[n]))
          fail(path, "line " + std::to_string(line_no) + ": NaN/Inf (or float-overflowing) vertex coordinate '" +
                         token_str(b, e) + "'");
        ++n;
      }
      if (n < 3) {
        if (cut_here) fail(path, "truncated OBJ file (last line " + std::to_string(line_no) + " is incomplete)");
        fail(path, "line " + std::to_string(line_no) + ": vertex with fewer than 3 coordinates");
      }
      if (cut_here) {  // number cut inside its mantissa/exponent ("1.", "1e", "-")
        const char last_c = te[-1];
        if (last_c == '.' || last_c == 'e' || last_c == 'E' || last_c == '-' || last_c == '+')
          fail(path, "truncated OBJ file (last line " + std::to_string(line_no) + " is incomplete)");
      }
      ++ps.vertices;
    } else if (klen == 1 && *kb == 'f') {
      std::size_t refs = 0;
      const char *b, *e;
      bool dangling = false;
      while (tk.next(b, e)) {
        ++refs;
        dangling = (e[-1] == '/' || e[-1] == '-');
        // A reference is v, v/vt, v//vn or v/vt/vn with (possibly negative) integers: anything
        // else would reach OpenMesh's reader, which asserts on some of it (found by fuzzing).
        int field = 0, digits = 0;
        bool ok = true;
        for (const char* q = b; q < e && ok; ++q) {
          if (*q >= '0' && *q <= '9') ++digits;
          else if (*q == '-' && (q == b || q[-1] == '/') && q + 1 < e && q[1] >= '0' && q[1] <= '9') {}
          else if (*q == '/' && field < 2) { if (field == 0 && digits == 0) ok = false; ++field; digits = 0; }
          else ok = false;
        }
        if (!ok || (field == 0 && digits == 0)) {
          if (cut_here) fail(path, "truncated OBJ file (last line " + std::to_string(line_no) + " is incomplete)");
          fail(path, "line " + std::to_string(line_no) + ": malformed face reference '" + token_str(b, e) + "'");
        }
      }
      if (cut_here && (refs < 3 || dangling))
        fail(path, "truncated OBJ file (last line " + std::to_string(line_no) + " is incomplete)");
      if (refs < 3) ++ps.short_faces;
      ++ps.faces;
    }
  }
  if ((declared_v >= 0 && ps.vertices < static_cast<std::size_t>(declared_v)) ||
      (declared_f >= 0 && ps.faces < static_cast<std::size_t>(declared_f))) {
    fail(path, "truncated OBJ file: header comment declares " + std::to_string(declared_v) + " vertices and " +
                   std::to_string(declared_f) + " faces, file contains " + std::to_string(ps.vertices) +
                   " and " + std::to_string(ps.faces));
  }
  ps.vertices_known = true;
  return ps;
}

// ------------------------------------------------------------------------------------------
// PLY pre-scan (header + full walk of the body)
// ------------------------------------------------------------------------------------------

enum class PlyT { i8, u8, i16, u16, i32, u32, f32, f64 };

bool ply_type(const std::string& s, PlyT& t) {
  static const std::pair<const char*, PlyT> names[] = {
      {"char", PlyT::i8},    {"int8", PlyT::i8},     {"uchar", PlyT::u8},   {"uint8", PlyT::u8},
      {"short", PlyT::i16},  {"int16", PlyT::i16},   {"ushort", PlyT::u16}, {"uint16", PlyT::u16},
      {"int", PlyT::i32},    {"int32", PlyT::i32},   {"uint", PlyT::u32},   {"uint32", PlyT::u32},
      {"float", PlyT::f32},  {"float32", PlyT::f32}, {"double", PlyT::f64}, {"float64", PlyT::f64}};
  for (const auto& n : names)
    if (s == n.first) {
      t = n.second;
      return true;
    }
  return false;
}

std::size_t ply_size(PlyT t) {
  switch (t) {
    case PlyT::i8: case PlyT::u8: return 1;
    case PlyT::i16: case PlyT::u16: return 2;
    case PlyT::i32: case PlyT::u32: case PlyT::f32: return 4;
    case PlyT::f64: return 8;
  }
  return 1;
}

double ply_read(const unsigned char* q, PlyT t, bool swap) {
  unsigned char b[8];
  const std::size_t n = ply_size(t);
  for (std::size_t i = 0; i < n; ++i) b[i] = swap ? q[n - 1 - i] : q[i];
  switch (t) {
    case PlyT::i8: { int8_t v; std::memcpy(&v, b, 1); return v; }
    case PlyT::u8: { uint8_t v; std::memcpy(&v, b, 1); return v; }
    case PlyT::i16: { int16_t v; std::memcpy(&v, b, 2); return v; }
    case PlyT::u16: { uint16_t v; std::memcpy(&v, b, 2); return v; }
    case PlyT::i32: { int32_t v; std::memcpy(&v, b, 4); return v; }
    case PlyT::u32: { uint32_t v; std::memcpy(&v, b, 4); return v; }
    case PlyT::f32: { float v; std::memcpy(&v, b, 4); return v; }
    case PlyT::f64: { double v; std::memcpy(&v, b, 8); return v; }
  }
  return 0.0;
}

struct PlyProp {
  std::string name;
  bool list = false;
  PlyT count_t = PlyT::u8, t = PlyT::f32;
};
struct PlyElem {
  std::string name;
  std::size_t count = 0;
  std::vector<PlyProp> props;
};

Prescan prescan_ply(const std::string& path, const std::string& buf) {
  // --- header
  std::size_t pos = 0;
  bool at_eof = false;  // the line just read was cut off by the end of the file
  auto next_line = [&](std::string& line) -> bool {
    if (pos >= buf.size()) return false;
    std::size_t nl = buf.find('\n', pos);
    if (nl == std::string::npos) {
      line = buf.substr(pos);
      pos = buf.size();
      at_eof = true;
    } else {
      line = buf.substr(pos, nl - pos);
      pos = nl + 1;
    }
    while (!line.empty() && (line.back() == '\r' || line.back() == ' ' || line.back() == '\t')) line.pop_back();
    return true;
  };
  std::string line;
  if (!next_line(line) || line != "ply") fail(path, "not a PLY file (first line is not 'ply')");
  enum { ASCII, BLE, BBE, NONE } fmt = NONE;
  std::vector<PlyElem> elems;
  bool ended = false;
  while (next_line(line)) {
    std::istringstream ls(line);
    std::string kw;
    ls >> kw;
    if (kw.empty() || kw == "comment" || kw == "obj_info") continue;
    if (at_eof && kw != "end_header") fail(path, "truncated PLY file (header ends without end_header)");
    if (kw == "end_header") {
      ended = true;
      break;
    }
    // Every header line must be exactly what the PLY grammar allows: OpenMesh's own header
    // reader loops forever on some malformed ones (found by fuzzing).
    auto only_that = [&](std::istringstream& in) {
      std::string extra;
      if (in >> extra) fail(path, "malformed PLY header line '" + line + "'");
    };
    if (kw == "format") {
      std::string f, version;
      ls >> f >> version;
      if (version != "1.0") fail(path, "unsupported PLY format line '" + line + "' (version must be 1.0)");
      only_that(ls);
      if (f == "ascii") fmt = ASCII;
      else if (f == "binary_little_endian") fmt = BLE;
      else if (f == "binary_big_endian") fmt = BBE;
      else fail(path, "unknown PLY format '" + f + "'");
    } else if (kw == "element") {
      PlyElem e;
      long long n = -1;
      ls >> e.name >> n;
      if (!ls || n < 0 || n > static_cast<long long>(std::numeric_limits<int32_t>::max()))
        fail(path, "malformed PLY header line '" + line + "'");
      if (!ls.eof() && !std::isspace(static_cast<unsigned char>(ls.peek())))
        fail(path, "malformed PLY header line '" + line + "'");
      only_that(ls);
      e.count = static_cast<std::size_t>(n);
      elems.push_back(std::move(e));
    } else if (kw == "property") {
      if (elems.empty()) fail(path, "malformed PLY header: property before any element");
      PlyProp p;
      std::string t1;
      ls >> t1;
      if (t1 == "list") {
        std::string ct, it;
        ls >> ct >> it >> p.name;
        p.list = true;
        if (!ls || !ply_type(ct, p.count_t) || !ply_type(it, p.t) || p.count_t == PlyT::f32 || p.count_t == PlyT::f64)
          fail(path, "malformed PLY header line '" + line + "'");
        only_that(ls);
      } else {
        ls >> p.name;
        if (!ls || !ply_type(t1, p.t)) fail(path, "malformed or unsupported PLY header line '" + line + "'");
        only_that(ls);
      }
      elems.back().props.push_back(std::move(p));
    } else {
      fail(path, "malformed PLY header line '" + line + "'");
    }
  }
  if (!ended) fail(path, "truncated PLY file (no end_header)");
  if (fmt == NONE) fail(path, "malformed PLY header (no format line)");

  Prescan ps;
  bool have_v = false, have_f = false;
  for (const auto& e : elems) {
    if (e.name == "vertex") {
      ps.vertices = e.count;
      have_v = true;
      int xyz = 0;
      for (const auto& p : e.props)
        if (!p.list && (p.name == "x" || p.name == "y" || p.name == "z")) ++xyz;
      if (xyz != 3) fail(path, "PLY vertex element lacks x/y/z properties");
    } else if (e.name == "face") {
      ps.faces = e.count;
      have_f = true;
    }
  }
  if (!have_v) fail(path, "PLY file has no vertex element");
  if (!have_f || ps.faces == 0) fail(path, "PLY file declares no faces");
  ps.vertices_known = true;

  auto truncated = [&](const PlyElem& e, std::size_t i) {
    fail(path, "truncated PLY file: data ends inside element '" + e.name + "' (item " + std::to_string(i + 1) +
                   " of " + std::to_string(e.count) + ")");
  };
  auto bad_coord = [&](std::size_t i, const std::string& what) {
    fail(path, "vertex " + std::to_string(i) + " has a " + what + " coordinate");
  };

  // --- body
  if (fmt == ASCII) {
    Tokens tk{buf.data() + pos, buf.data() + buf.size()};
    const char *b, *e;
    for (const auto& el : elems) {
      const bool is_v = el.name == "vertex";
      for (std::size_t i = 0; i < el.count; ++i) {
        for (const auto& pr : el.props) {
          if (!tk.next(b, e)) truncated(el, i);
          if (pr.list) {
            long long n = 0;
            if (!parse_long(b, e, n) || n < 0)
              fail(path, "malformed PLY list count '" + token_str(b, e) + "' in element '" + el.name + "' item " +
                             std::to_string(i + 1));
            for (long long k = 0; k < n; ++k)
              if (!tk.next(b, e)) truncated(el, i);
          } else if (is_v && (pr.name == "x" || pr.name == "y" || pr.name == "z")) {
            double v = 0;
            if (!parse_double(b, e, v)) bad_coord(i, "malformed ('" + token_str(b, e) + "')");
            if (!finite_float(v)) bad_coord(i, "NaN/Inf (or float-overflowing)");
          }
        }
      }
    }
  } else {
    const bool big_host = [] {
      const uint16_t one = 1;
      unsigned char c;
      std::memcpy(&c, &one, 1);
      return c == 0;
    }();
    const bool swap = (fmt == BBE) != big_host;
    const unsigned char* q = reinterpret_cast<const unsigned char*>(buf.data());
    std::size_t off = pos;
    const std::size_t size = buf.size();
    for (const auto& el : elems) {
      const bool is_v = el.name == "vertex";
      // Fast path: fixed-size element with no lists.
      bool fixed = true;
      std::size_t stride = 0;
      for (const auto& pr : el.props) {
        if (pr.list) fixed = false;
        stride += ply_size(pr.t);
      }
      for (std::size_t i = 0; i < el.count; ++i) {
        if (fixed && !is_v) {
          if (size - off < stride) truncated(el, i);
          off += stride;
          continue;
        }
        for (const auto& pr : el.props) {
          if (pr.list) {
            const std::size_t cs = ply_size(pr.count_t);
            if (size - off < cs) truncated(el, i);
            const double n = ply_read(q + off, pr.count_t, swap);
            off += cs;
            if (n < 0) fail(path, "negative PLY list count in element '" + el.name + "' item " + std::to_string(i + 1));
            const std::size_t bytes = static_cast<std::size_t>(n) * ply_size(pr.t);
            if (size - off < bytes) truncated(el, i);
            off += bytes;
          } else {
            const std::size_t s = ply_size(pr.t);
            if (size - off < s) truncated(el, i);
            if (is_v && (pr.name == "x" || pr.name == "y" || pr.name == "z")) {
              const double v = ply_read(q + off, pr.t, swap);
              if (!finite_float(v)) bad_coord(i, "NaN/Inf (or float-overflowing)");
            }
            off += s;
          }
        }
      }
    }
  }
  return ps;
}

// ------------------------------------------------------------------------------------------
// OFF pre-scan (mirrors OpenMesh's OFF reader: header line, counts, one vertex per line
// (3 coordinates then the rest of the line is attributes), faces as "n i0 .. in-1").
// ------------------------------------------------------------------------------------------

Prescan prescan_off(const std::string& path, const std::string& buf) {
  Prescan ps;
  std::size_t nl = buf.find('\n');
  std::string header = buf.substr(0, nl == std::string::npos ? buf.size() : nl);
  while (!header.empty() && is_space(header.back())) header.pop_back();
  const std::size_t off_at = header.find("OFF");
  if (off_at == std::string::npos) fail(path, "not an OFF file (header '" + header.substr(0, 40) + "')");
  const std::string prefix = header.substr(0, off_at);
  const bool binary = header.find("BINARY", off_at) != std::string::npos;
  const bool has_st = prefix.find("ST") != std::string::npos;
  const bool has_c = prefix.find('C') != std::string::npos;
  const bool has_n = prefix.find('N') != std::string::npos;
  if (prefix.find('4') != std::string::npos || prefix.find('n') != std::string::npos)
    fail(path, "OFF variant '" + header + "' (vertex dimension other than 3) is not supported");
  if (nl == std::string::npos) fail(path, "truncated OFF file (header only)");
  const std::size_t body = nl + 1;

  if (!binary) {
    Tokens tk{buf.data() + body, buf.data() + buf.size()};
    const char *b, *e;
    long long cnt[3];
    for (int i = 0; i < 3; ++i) {
      if (!tk.next(b, e)) fail(path, "truncated OFF file (missing vertex/face/edge counts)");
      if (!parse_long(b, e, cnt[i]) || cnt[i] < 0 || cnt[i] > std::numeric_limits<int32_t>::max())
        fail(path, "malformed OFF counts ('" + token_str(b, e) + "')");
    }
    ps.vertices = static_cast<std::size_t>(cnt[0]);
    ps.faces = static_cast<std::size_t>(cnt[1]);
    for (std::size_t i = 0; i < ps.vertices; ++i) {
      for (int k = 0; k < 3; ++k) {
        if (!tk.next(b, e))
          fail(path, "truncated OFF file: data ends in vertex " + std::to_string(i + 1) + " of " +
                         std::to_string(ps.vertices));
        double v = 0;
        if (!parse_double(b, e, v))
          fail(path, "vertex " + std::to_string(i) + " has a malformed coordinate ('" + token_str(b, e) + "')");
        if (!finite_float(v)) fail(path, "vertex " + std::to_string(i) + " has a NaN/Inf (or float-overflowing) coordinate");
      }
      if (has_n)
        for (int k = 0; k < 3; ++k)
          if (!tk.next(b, e)) fail(path, "truncated OFF file: data ends in vertex " + std::to_string(i + 1));
      tk.skip_line();  // colours / texcoords: OpenMesh reads the rest of the line
    }
    for (std::size_t i = 0; i < ps.faces; ++i) {
      long long n = 0;
      if (!tk.next(b, e))
        fail(path, "truncated OFF file: data ends in face " + std::to_string(i + 1) + " of " + std::to_string(ps.faces));
      if (!parse_long(b, e, n) || n < 0)
        fail(path, "face " + std::to_string(i + 1) + " has a malformed vertex count ('" + token_str(b, e) + "')");
      for (long long k = 0; k < n; ++k) {
        long long idx = 0;
        if (!tk.next(b, e))
          fail(path, "truncated OFF file: data ends in face " + std::to_string(i + 1) + " of " + std::to_string(ps.faces));
        if (!parse_long(b, e, idx))
          fail(path, "face " + std::to_string(i + 1) + " has a malformed vertex index ('" + token_str(b, e) + "')");
      }
      if (has_c) tk.skip_line();
    }
  } else {
    const unsigned char* q = reinterpret_cast<const unsigned char*>(buf.data());
    std::size_t off = body;
    const std::size_t size = buf.size();
    auto rd32 = [&](const char* what) -> uint32_t {
      if (size - off < 4) fail(path, std::string("truncated binary OFF file (") + what + ")");
      uint32_t v;
      std::memcpy(&v, q + off, 4);  // OpenMesh assumes little endian for binary OFF
      off += 4;
      return v;
    };
    const uint32_t nv = rd32("counts"), nf = rd32("counts");
    rd32("counts");
    ps.vertices = nv;
    ps.faces = nf;
    const std::size_t vsize = 12 + (has_n ? 12 : 0) + (has_c ? 12 : 0) + (has_st ? 8 : 0);
    for (std::size_t i = 0; i < nv; ++i) {
      if (size - off < vsize)
        fail(path, "truncated binary OFF file: data ends in vertex " + std::to_string(i + 1) + " of " + std::to_string(nv));
      for (int k = 0; k < 3; ++k) {
        float f;
        std::memcpy(&f, q + off + 4 * k, 4);
        if (!std::isfinite(f)) fail(path, "vertex " + std::to_string(i) + " has a NaN/Inf coordinate");
      }
      off += vsize;
    }
    for (std::size_t i = 0; i < nf; ++i) {
      const uint32_t n = rd32("faces");
      if (n > (1u << 20) || (size - off) / 4 < n)
        fail(path, "truncated or corrupt binary OFF file: face " + std::to_string(i + 1) + " of " + std::to_string(nf));
      off += 4 * static_cast<std::size_t>(n);
    }
  }
  ps.vertices_known = true;
  return ps;
}

// ------------------------------------------------------------------------------------------
// STL pre-scan. OpenMesh treats a .stl file as binary iff its size is 84 + 50 * n.
// ------------------------------------------------------------------------------------------

bool stl_is_binary(const std::string& buf, uint32_t& n) {
  if (buf.size() < 84) return false;
  std::memcpy(&n, buf.data() + 80, 4);
  return buf.size() == 84 + 50 * static_cast<uint64_t>(n);
}

Prescan prescan_stl(const std::string& path, const std::string& buf) {
  Prescan ps;
  uint32_t n = 0;
  if (stl_is_binary(buf, n)) {
    for (uint32_t i = 0; i < n; ++i)
      for (int k = 0; k < 9; ++k) {
        float f;
        std::memcpy(&f, buf.data() + 84 + 50 * static_cast<std::size_t>(i) + 12 + 4 * k, 4);
        if (!std::isfinite(f)) fail(path, "facet " + std::to_string(i) + " has a NaN/Inf vertex coordinate");
      }
    ps.faces = n;
    return ps;
  }
  std::size_t s = 0;
  while (s < buf.size() && is_space(buf[s])) ++s;
  if (buf.compare(s, 5, "solid") != 0) {
    std::string msg = "neither an ASCII STL (no 'solid' keyword) nor a complete binary STL";
    if (buf.size() >= 84)
      msg += " (binary header declares " + std::to_string(n) + " facets = " +
             std::to_string(84 + 50 * static_cast<uint64_t>(n)) + " bytes, file has " + std::to_string(buf.size()) +
             "): truncated or corrupt";
    fail(path, msg);
  }
  // ASCII: walk lines like OpenMesh does ("outer" starts a facet, the next 3 lines are vertices).
  std::istringstream in(buf);
  std::string line;
  std::size_t line_no = 0;
  bool end_seen = false;
  while (std::getline(in, line)) {
    ++line_no;
    if (line.find("endsolid") != std::string::npos) end_seen = true;
    if (line.find("outer") == std::string::npos && line.find("OUTER") == std::string::npos) continue;
    for (int k = 0; k < 3; ++k) {
      if (!std::getline(in, line)) fail(path, "truncated ASCII STL file (facet " + std::to_string(ps.faces + 1) + ")");
      ++line_no;
      Tokens tk{line.data(), line.data() + line.size()};
      const char *b, *e;
      if (!tk.next(b, e)) fail(path, "line " + std::to_string(line_no) + ": expected 'vertex x y z'");
      for (int c = 0; c < 3; ++c) {
        double v = 0;
        if (!tk.next(b, e) || !parse_double(b, e, v))
          fail(path, "line " + std::to_string(line_no) + ": malformed or truncated vertex");
        if (!finite_float(v)) fail(path, "line " + std::to_string(line_no) + ": NaN/Inf vertex coordinate");
      }
    }
    ++ps.faces;
    end_seen = false;
  }
  if (!end_seen) fail(path, "truncated ASCII STL file (no 'endsolid' after the last facet)");
  return ps;
}

// ------------------------------------------------------------------------------------------
// Position welding key
// ------------------------------------------------------------------------------------------

struct PosKey {
  uint64_t x, y, z;
  bool operator==(const PosKey& o) const { return x == o.x && y == o.y && z == o.z; }
};
struct PosKeyHash {
  static uint64_t mix(uint64_t h) {
    h ^= h >> 33;
    h *= 0xff51afd7ed558ccdULL;
    h ^= h >> 33;
    h *= 0xc4ceb9fe1a85ec53ULL;
    h ^= h >> 33;
    return h;
  }
  std::size_t operator()(const PosKey& k) const {
    return static_cast<std::size_t>(mix(k.x ^ mix(k.y ^ mix(k.z))));
  }
};
uint64_t bits(double d) {
  if (d == 0.0) d = 0.0;  // -0 and +0 weld
  uint64_t u;
  std::memcpy(&u, &d, 8);
  return u;
}

std::mutex& load_mutex() {
  static std::mutex m;
  return m;
}

// ------------------------------------------------------------------------------------------
// Open-addressing hash map uint64 -> uint32 (no per-entry allocation).
// ------------------------------------------------------------------------------------------

class EdgeMap {
 public:
  static constexpr uint64_t kEmpty = ~uint64_t{0};
  void reset(std::size_t expected) {
    std::size_t cap = 16;
    while (cap < 2 * expected + 16) cap <<= 1;
    keys_.assign(cap, kEmpty);
    vals_.resize(cap);
    mask_ = cap - 1;
  }
  // Returns a reference to the value slot for key, inserting `fresh` if absent; sets inserted.
  uint32_t& find_or_insert(uint64_t key, uint32_t fresh, bool& inserted) {
    std::size_t i = static_cast<std::size_t>(PosKeyHash::mix(key)) & mask_;
    while (true) {
      if (keys_[i] == key) {
        inserted = false;
        return vals_[i];
      }
      if (keys_[i] == kEmpty) {
        keys_[i] = key;
        vals_[i] = fresh;
        inserted = true;
        return vals_[i];
      }
      i = (i + 1) & mask_;
    }
  }

 private:
  std::vector<uint64_t> keys_;
  std::vector<uint32_t> vals_;
  std::size_t mask_ = 0;
};

inline uint64_t edge_key(uint32_t a, uint32_t b) {
  return a < b ? (static_cast<uint64_t>(a) << 32) | b : (static_cast<uint64_t>(b) << 32) | a;
}

inline double len2(const glm::dvec3& a, const glm::dvec3& b) {
  const glm::dvec3 d = a - b;
  return d.x * d.x + d.y * d.y + d.z * d.z;
}

void check_indices(const Mesh& m, const char* who) {
  const std::size_t n = m.positions.size();
  for (const auto& t : m.triangles)
    if (t[0] >= n || t[1] >= n || t[2] >= n)
      throw ptp::Error(std::string(who) + ": triangle references vertex beyond the " + std::to_string(n) +
                       " positions of the mesh");
}

}  // namespace

// ==========================================================================================
// load_mesh
// ==========================================================================================

Mesh load_mesh(const std::string& path, LoadReport* report) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::path fp(path);
  const fs::file_status st = fs::status(fp, ec);
  if (st.type() == fs::file_type::not_found) fail(path, "file not found");
  if (ec) fail(path, "cannot access file (" + ec.message() + ")");
  if (st.type() != fs::file_type::regular) fail(path, "not a regular file");
  std::string ext = lower(fp.extension().string());
  if (ext == ".gz" || ext == ".zip" || ext == ".bz2" || ext == ".xz")
    fail(path, "compressed mesh files are not supported; decompress it first");
  if (ext != ".obj" && ext != ".ply" && ext != ".off" && ext != ".stl")
    fail(path, "unknown mesh file extension '" + fp.extension().string() + "' (supported: .obj .ply .off .stl)");

  std::string buf;
  {
    std::ifstream in(path, std::ios::binary);
    if (!in) fail(path, "cannot open file for reading (" + std::string(std::strerror(errno)) + ")");
    buf.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
    if (in.bad()) fail(path, "read error");
  }
  if (buf.empty()) fail(path, "empty file");
  if (std::all_of(buf.begin(), buf.end(), is_space)) fail(path, "empty file (whitespace only)");

  Prescan ps;
  if (ext == ".obj") ps = prescan_obj(path, buf);
  else if (ext == ".ply") ps = prescan_ply(path, buf);
  else if (ext == ".off") ps = prescan_off(path, buf);
  else ps = prescan_stl(path, buf);

  RecordingImporter imp;
  imp.reserve_cap = buf.size() / 2 + 16;
  {
    std::lock_guard<std::mutex> lock(load_mutex());  // OpenMesh readers are stateful singletons
    OmQuiet quiet;
    OpenMesh::IO::Options opt;  // positions only
    bool ok = false;
    try {
      ok = OpenMesh::IO::IOManager().read(path, imp, opt);
    } catch (const std::bad_alloc&) {
      fail(path, "out of memory while reading");
    } catch (const std::exception& e) {
      fail(path, std::string("OpenMesh reader failed: ") + e.what());
    }
    if (!ok) fail(path, "OpenMesh could not read the file (corrupt or unsupported " + ext.substr(1) + " variant)");
  }

  const std::size_t nv = imp.points.size();
  const std::size_t nf = imp.n_faces();
  if (ps.vertices_known && nv != ps.vertices)
    fail(path, "OpenMesh delivered " + std::to_string(nv) + " vertices but the file has " +
                   std::to_string(ps.vertices) + " (corrupt file?)");
  if (nf > ps.faces)
    fail(path, "OpenMesh delivered " + std::to_string(nf) + " faces but the file has " + std::to_string(ps.faces));
  if ((ext == ".ply" || ext == ".off") && nf != ps.faces)
    fail(path, "truncated or corrupt file: header declares " + std::to_string(ps.faces) + " faces, OpenMesh read " +
                   std::to_string(nf));

  LoadReport rep;
  rep.vertices_read = nv;
  rep.faces_read = ps.faces;
  // Faces the reader skipped itself (see the header comment of this file).
  const std::size_t skipped = ps.faces - nf;
  const std::size_t skipped_invalid = std::min(skipped, ps.short_faces);
  rep.dropped_invalid += skipped_invalid;
  rep.dropped_degenerate += skipped - skipped_invalid;

  for (std::size_t i = 0; i < nv; ++i) {
    const glm::dvec3& p = imp.points[i];
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
      fail(path, "vertex " + std::to_string(i) + " has a NaN/Inf coordinate");
  }

  // Weld bit-identical positions.
  std::vector<uint32_t> weld(nv);
  std::vector<uint32_t> rep_of;  // welded id -> first raw vertex with that position
  {
    std::unordered_map<PosKey, uint32_t, PosKeyHash> map;
    map.reserve(nv * 2);
    for (std::size_t i = 0; i < nv; ++i) {
      const glm::dvec3& p = imp.points[i];
      auto it = map.emplace(PosKey{bits(p.x), bits(p.y), bits(p.z)}, static_cast<uint32_t>(rep_of.size()));
      if (it.second) rep_of.push_back(static_cast<uint32_t>(i));
      weld[i] = it.first->second;
    }
  }

  // Fan triangulation, validity and degeneracy.
  std::vector<char> referenced(nv, 0);
  std::vector<std::array<uint32_t, 3>> tris;  // welded ids
  tris.reserve(nf);
  for (std::size_t f = 0; f < nf; ++f) {
    const std::size_t b = imp.face_begin[f], e = imp.face_begin[f + 1];
    bool valid = e - b >= 3;
    for (std::size_t k = b; k < e && valid; ++k)
      valid = imp.face_index[k] >= 0 && static_cast<std::size_t>(imp.face_index[k]) < nv;
    if (!valid) {
      ++rep.dropped_invalid;
      continue;
    }
    for (std::size_t k = b; k < e; ++k) referenced[static_cast<std::size_t>(imp.face_index[k])] = 1;
    const uint32_t r0 = static_cast<uint32_t>(imp.face_index[b]);
    for (std::size_t k = b + 1; k + 1 < e; ++k) {
      const uint32_t r1 = static_cast<uint32_t>(imp.face_index[k]), r2 = static_cast<uint32_t>(imp.face_index[k + 1]);
      const uint32_t w0 = weld[r0], w1 = weld[r1], w2 = weld[r2];
      if (w0 == w1 || w1 == w2 || w0 == w2) {
        ++rep.dropped_degenerate;
        continue;
      }
      const glm::dvec3 c = glm::cross(imp.points[r1] - imp.points[r0], imp.points[r2] - imp.points[r0]);
      if (c.x == 0.0 && c.y == 0.0 && c.z == 0.0) {
        ++rep.dropped_degenerate;
        continue;
      }
      tris.push_back({w0, w1, w2});
    }
  }
  for (std::size_t i = 0; i < nv; ++i)
    if (!referenced[i]) ++rep.unreferenced_vertices;

  // Duplicates: same set of welded vertices as an earlier triangle (first one kept).
  std::vector<char> keep(tris.size(), 1);
  {
    struct Entry {
      std::array<uint32_t, 3> key;
      uint32_t idx;
    };
    std::vector<Entry> ent(tris.size());
    for (std::size_t i = 0; i < tris.size(); ++i) {
      auto k = tris[i];
      std::sort(k.begin(), k.end());
      ent[i] = {k, static_cast<uint32_t>(i)};
    }
    std::sort(ent.begin(), ent.end(), [](const Entry& a, const Entry& b) {
      return a.key != b.key ? a.key < b.key : a.idx < b.idx;
    });
    for (std::size_t i = 1; i < ent.size(); ++i)
      if (ent[i].key == ent[i - 1].key) {
        keep[ent[i].idx] = 0;
        ++rep.dropped_duplicate;
      }
  }

  // Emit used welded vertices in order of their first raw vertex.
  Mesh m;
  std::vector<uint32_t> remap(rep_of.size(), UINT32_MAX);
  std::vector<char> used(rep_of.size(), 0);
  for (std::size_t i = 0; i < tris.size(); ++i)
    if (keep[i])
      for (uint32_t w : tris[i]) used[w] = 1;
  for (std::size_t w = 0; w < rep_of.size(); ++w)
    if (used[w]) {
      remap[w] = static_cast<uint32_t>(m.positions.size());
      m.positions.push_back(imp.points[rep_of[w]]);
    }
  m.triangles.reserve(tris.size() - rep.dropped_duplicate);
  for (std::size_t i = 0; i < tris.size(); ++i)
    if (keep[i]) m.triangles.push_back({remap[tris[i][0]], remap[tris[i][1]], remap[tris[i][2]]});
  rep.triangles = m.triangles.size();

  if (m.triangles.empty()) {
    fail(path, "no valid triangles (faces read " + std::to_string(rep.faces_read) + ", invalid " +
                   std::to_string(rep.dropped_invalid) + ", degenerate " + std::to_string(rep.dropped_degenerate) +
                   ", duplicate " + std::to_string(rep.dropped_duplicate) + ")");
  }
  if (report) *report = rep;
  return m;
}

// ==========================================================================================
// Measures
// ==========================================================================================

Bounds bounds(const Mesh& m) {
  Bounds b;
  if (m.positions.empty()) return b;
  b.lo = b.hi = m.positions.front();
  for (const auto& p : m.positions) {
    b.lo = glm::min(b.lo, p);
    b.hi = glm::max(b.hi, p);
  }
  return b;
}

double surface_area(const Mesh& m) {
  check_indices(m, "surface_area");
  double a = 0.0;
  for (const auto& t : m.triangles) {
    const glm::dvec3& p0 = m.positions[t[0]];
    a += 0.5 * glm::length(glm::cross(m.positions[t[1]] - p0, m.positions[t[2]] - p0));
  }
  return a;
}

double longest_edge(const Mesh& m) {
  check_indices(m, "longest_edge");
  double l = 0.0;
  for (const auto& t : m.triangles)
    for (int k = 0; k < 3; ++k) l = std::max(l, len2(m.positions[t[k]], m.positions[t[(k + 1) % 3]]));
  return std::sqrt(l);
}

// ==========================================================================================
// Refinement: passes of longest-edge-first bisection patterns.
//
// Every pass marks the edges longer than l_max (a property of the edge, so both neighbours
// agree and the result is conforming) and splits each triangle by its marked edges: first
// through the midpoint of its longest edge (which is marked whenever any edge is), then the
// two halves through the midpoints of the other marked edges (Rivara's 2T/3T/4T-LE patterns).
// Children keep the parent's winding. The longest edge in the mesh shrinks by at least
// sqrt(3)/2 per pass, so the loop terminates after O(log(longest / l_max)) passes.
// ==========================================================================================

std::vector<glm::dvec3> vertex_normals(const Mesh& m) {
  std::vector<glm::dvec3> n(m.positions.size(), glm::dvec3(0.0));
  for (const auto& t : m.triangles) {
    const glm::dvec3 c = glm::cross(m.positions[t[1]] - m.positions[t[0]], m.positions[t[2]] - m.positions[t[0]]);
    for (uint32_t v : t) n[v] += c;  // |c| = 2 area: area weighting
  }
  for (auto& x : n) {
    const double l = glm::length(x);
    x = l > 0 ? x / l : glm::dvec3(0.0);
  }
  return n;
}

// PN-triangle edge curve (Vlachos et al. 2001): the cubic Bezier from a to b whose inner control
// points are the end points' tangent-plane projections; its midpoint and the quadratic normal
// there.
void pn_edge_midpoint(const glm::dvec3& a, const glm::dvec3& b, const glm::dvec3& na, const glm::dvec3& nb,
                      glm::dvec3& p, glm::dvec3& n) {
  const glm::dvec3 d = b - a;
  const glm::dvec3 b1 = (2.0 * a + b - glm::dot(d, na) * na) / 3.0;
  const glm::dvec3 b2 = (2.0 * b + a + glm::dot(d, nb) * nb) / 3.0;
  p = (a + 3.0 * b1 + 3.0 * b2 + b) / 8.0;
  const double dd = glm::dot(d, d);
  glm::dvec3 h = na + nb - (dd > 0 ? 2.0 * glm::dot(d, na + nb) / dd : 0.0) * d;
  const double hl = glm::length(h);
  h = hl > 0 ? h / hl : glm::dvec3(0.0);
  n = 0.25 * na + 0.25 * nb + 0.5 * h;
  const double nl = glm::length(n);
  n = nl > 0 ? n / nl : glm::dvec3(0.0);
}

namespace {
// Creases: non-manifold edges and edges whose two faces meet at more than crease_deg.
std::unordered_set<uint64_t> crease_edges(const Mesh& m, double crease_deg) {
  std::unordered_map<uint64_t, std::pair<int, glm::dvec3>> faces;  // edge -> (count, first normal)
  std::unordered_set<uint64_t> sharp;
  const double cos_lim = std::cos(crease_deg * M_PI / 180.0);
  faces.reserve(3 * m.triangles.size());
  for (const auto& t : m.triangles) {
    glm::dvec3 fn = glm::cross(m.positions[t[1]] - m.positions[t[0]], m.positions[t[2]] - m.positions[t[0]]);
    const double l = glm::length(fn);
    fn = l > 0 ? fn / l : glm::dvec3(0.0);
    for (int k = 0; k < 3; ++k) {
      const uint64_t e = edge_key(t[k], t[(k + 1) % 3]);
      auto it = faces.find(e);
      if (it == faces.end()) {
        faces.emplace(e, std::make_pair(1, fn));
      } else {
        if (++it->second.first > 2 || glm::dot(it->second.second, fn) < cos_lim) sharp.insert(e);
      }
    }
  }
  return sharp;
}
}  // namespace

void refine_to_edge_length(Mesh& m, double l_max, std::size_t max_triangles, const RefineOptions& opt,
                           RefineTrace* trace) {
  if (trace) {
    *trace = RefineTrace{};
    trace->input_vertices = m.positions.size();
    trace->normal_based = opt.normal_based;
    trace->pass_begin.push_back(0);
  }
  if (!(l_max > 0.0) || !std::isfinite(l_max))
    throw ptp::Error("refine_to_edge_length: l_max must be positive and finite (got " + std::to_string(l_max) + ")");
  check_indices(m, "refine_to_edge_length");
  if (m.triangles.empty()) return;
  if (m.triangles.size() > max_triangles)
    throw ptp::Error("refine_to_edge_length: mesh already has " + std::to_string(m.triangles.size()) +
                     " triangles, more than the limit of " + std::to_string(max_triangles));

  // Early estimate: a triangle with all edges <= l has area <= sqrt(3)/4 l^2.
  const double lower_bound = surface_area(m) / (std::sqrt(3.0) / 4.0 * l_max * l_max);
  if (lower_bound > static_cast<double>(max_triangles))
    throw ptp::Error("refine_to_edge_length: edge length " + std::to_string(l_max) + " needs at least " +
                     std::to_string(static_cast<uint64_t>(lower_bound)) + " triangles, more than the limit of " +
                     std::to_string(max_triangles));

  const double l2 = l_max * l_max;
  std::vector<glm::dvec3> pos = m.positions;
  std::vector<glm::dvec3> nrm;                 // vertex normals (normal_based only)
  std::unordered_set<uint64_t> sharp;          // crease edges (normal_based only)
  // Vertices on a crease have no single trustworthy normal (each side's faces want their own):
  // edges touching them split flat, and so do the vertices those splits create, so the faces
  // beside a crease stay flat instead of bulging.
  std::vector<char> on_crease;
  if (opt.normal_based) {
    nrm = vertex_normals(m);
    sharp = crease_edges(m, opt.crease_deg);
    on_crease.assign(pos.size(), 0);
    for (uint64_t e : sharp) {
      on_crease[uint32_t(e >> 32)] = 1;
      on_crease[uint32_t(e)] = 1;
    }
  }
  std::vector<std::array<uint32_t, 3>> tri = m.triangles, next;
  std::vector<uint8_t> marks;  // per triangle: bit k = edge (v_k, v_{k+1}) is long
  EdgeMap mid;

  while (true) {
    // Pass 1: mark long edges, count children exactly.
    marks.assign(tri.size(), 0);
    std::size_t children = 0, marked_incidences = 0;
    for (std::size_t i = 0; i < tri.size(); ++i) {
      const auto& t = tri[i];
      uint8_t mk = 0;
      for (int k = 0; k < 3; ++k)
        if (len2(pos[t[k]], pos[t[(k + 1) % 3]]) > l2) mk |= static_cast<uint8_t>(1u << k);
      marks[i] = mk;
      const int n = (mk & 1) + ((mk >> 1) & 1) + ((mk >> 2) & 1);
      children += 1 + static_cast<std::size_t>(n);
      marked_incidences += static_cast<std::size_t>(n);
    }
    if (marked_incidences == 0) break;
    if (children > max_triangles)
      throw ptp::Error("refine_to_edge_length: refining to edge length " + std::to_string(l_max) +
                       " exceeds the limit of " + std::to_string(max_triangles) + " triangles");
    // Each marked edge adds one vertex; at most marked_incidences of them.
    if (pos.size() + marked_incidences >= static_cast<std::size_t>(UINT32_MAX))
      throw ptp::Error("refine_to_edge_length: too many vertices for 32-bit indices");

    // Pass 2: split.
    mid.reset(marked_incidences);
    pos.reserve(pos.size() + marked_incidences);
    if (opt.normal_based) nrm.reserve(pos.capacity());
    next.clear();
    next.reserve(children);
    auto midpoint = [&](uint32_t a, uint32_t b) -> uint32_t {
      bool inserted = false;
      uint32_t& v = mid.find_or_insert(edge_key(a, b), static_cast<uint32_t>(pos.size()), inserted);
      if (inserted) {
        if (trace) trace->parents.push_back({a, b});
        if (!opt.normal_based) {
          pos.push_back(0.5 * (pos[a] + pos[b]));
          if (trace) trace->flat.push_back(1);
        } else {
          const uint64_t e = edge_key(a, b);
          const bool crease = sharp.count(e) != 0;
          const bool flat = crease || on_crease[a] || on_crease[b] || nrm[a] == glm::dvec3(0.0) ||
                            nrm[b] == glm::dvec3(0.0);
          glm::dvec3 p, n;
          if (flat) {
            p = 0.5 * (pos[a] + pos[b]);
            n = nrm[a] + nrm[b];
            const double l = glm::length(n);
            n = l > 0 ? n / l : glm::dvec3(0.0);
          } else {
            pn_edge_midpoint(pos[a], pos[b], nrm[a], nrm[b], p, n);
          }
          if (crease) {  // both halves of a crease stay creases
            sharp.erase(e);
            sharp.insert(edge_key(a, v));
            sharp.insert(edge_key(v, b));
          }
          pos.push_back(p);
          nrm.push_back(n);
          on_crease.push_back(flat ? 1 : 0);
          if (trace) trace->flat.push_back(flat ? 1 : 0);
        }
      }
      return v;
    };
    for (std::size_t i = 0; i < tri.size(); ++i) {
      const uint8_t mk = marks[i];
      const auto& t = tri[i];
      if (!mk) {
        next.push_back(t);
        continue;
      }
      // Rotate so that edge 0 = (a,b) is the longest (it is marked); winding unchanged.
      double e[3];
      for (int k = 0; k < 3; ++k) e[k] = len2(pos[t[k]], pos[t[(k + 1) % 3]]);
      int r = 0;
      if (e[1] > e[r]) r = 1;
      if (e[2] > e[r]) r = 2;
      const uint32_t a = t[r], b = t[(r + 1) % 3], c = t[(r + 2) % 3];
      const bool mark_bc = (mk >> ((r + 1) % 3)) & 1, mark_ca = (mk >> ((r + 2) % 3)) & 1;
      const uint32_t mab = midpoint(a, b);
      // Half (a, mab, c): edge (c, a) may be marked.
      if (mark_ca) {
        const uint32_t mca = midpoint(c, a);
        next.push_back({c, mca, mab});
        next.push_back({mca, a, mab});
      } else {
        next.push_back({a, mab, c});
      }
      // Half (mab, b, c): edge (b, c) may be marked.
      if (mark_bc) {
        const uint32_t mbc = midpoint(b, c);
        next.push_back({b, mbc, mab});
        next.push_back({mbc, c, mab});
      } else {
        next.push_back({mab, b, c});
      }
    }
    tri.swap(next);
    if (trace) trace->pass_begin.push_back(trace->parents.size());
  }
  m.positions.swap(pos);
  m.triangles.swap(tri);
}

// ==========================================================================================
// Stripification
//
// Adjacency: triangles t and u are neighbours across edge {a,b} when t has the directed edge
// (a,b), u has (b,a), and each of these directed edges occurs in exactly one triangle
// (consistently oriented, manifold edge). Walking a strip needs no swaps: the next triangle is
// always the neighbour across the edge formed by the strip's last two vertices, and because
// neighbours are consistently oriented the alternating winding comes out right by itself.
//
// Greedy: start at an unvisited triangle with the fewest unvisited neighbours (bucket queue,
// LIFO so that starts stay near the previous strip), try it and its unvisited neighbours in
// all three rotations, extend each forward and backward (fixing the parity if an odd number
// was prepended), keep the longest.
// ==========================================================================================

std::vector<uint32_t> triangle_neighbours(const Mesh& m) {
  const std::size_t nt = m.triangles.size();
  const std::size_t nv = m.positions.size();
  const auto& T = m.triangles;
  constexpr uint32_t NONE = UINT32_MAX;
  // Vertex -> incident triangles (CSR).
  std::vector<uint32_t> vstart(nv + 1, 0), vtri(3 * nt);
  for (const auto& t : T)
    for (uint32_t v : t) ++vstart[v + 1];
  for (std::size_t v = 0; v < nv; ++v) vstart[v + 1] += vstart[v];
  {
    std::vector<uint32_t> fill(vstart.begin(), vstart.end() - 1);
    for (std::size_t i = 0; i < nt; ++i)
      for (uint32_t v : T[i]) vtri[fill[v]++] = static_cast<uint32_t>(i);
  }
  auto has_directed = [&](uint32_t t, uint32_t a, uint32_t b) {
    const auto& x = T[t];
    return (x[0] == a && x[1] == b) || (x[1] == a && x[2] == b) || (x[2] == a && x[0] == b);
  };
  auto degenerate = [&](uint32_t t) {
    const auto& x = T[t];
    return x[0] == x[1] || x[1] == x[2] || x[0] == x[2];
  };

  // nbr[3t+k]: neighbour across edge (T[t][k], T[t][k+1]).
  std::vector<uint32_t> nbr(3 * nt, NONE);
  for (uint32_t t = 0; t < nt; ++t) {
    if (degenerate(t)) continue;
    for (int k = 0; k < 3; ++k) {
      const uint32_t a = T[t][k], b = T[t][(k + 1) % 3];
      // (a,b) must be unique around a; exactly one (b,a) around b.
      int same = 0;
      for (uint32_t j = vstart[a]; j < vstart[a + 1] && same < 2; ++j)
        if (!degenerate(vtri[j]) && has_directed(vtri[j], a, b)) ++same;
      if (same != 1) continue;
      uint32_t found = NONE;
      int opp = 0;
      for (uint32_t j = vstart[b]; j < vstart[b + 1] && opp < 2; ++j) {
        const uint32_t u = vtri[j];
        if (!degenerate(u) && has_directed(u, b, a)) {
          ++opp;
          found = u;
        }
      }
      if (opp == 1 && found != t) nbr[3 * t + k] = found;
    }
  }
  return nbr;
}

}  // namespace ptp::host

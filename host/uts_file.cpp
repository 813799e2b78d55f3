#include "host/uts_file.hpp"

#include <cmath>
#include <cstring>
#include <fstream>
#include <openssl/evp.h>

#include "models/util/atomic_file.hpp"
#include "models/util/error.hpp"

namespace ptp::host {

namespace {
constexpr char MAGIC[8] = {'P', 'T', 'P', 'U', 'T', 'S', '\0', '\n'};
constexpr uint32_t HEADER_BYTES = 512;
constexpr std::size_t NAME_BYTES = 64;
constexpr uint64_t CHUNK_BYTES = 64;  // entry (3 x uint64) + bounds (6 x int32) + cone (4 x float32)

struct Writer {
  std::vector<unsigned char> b;
  void u32(uint32_t v) { for (int i = 0; i < 4; ++i) b.push_back((unsigned char)(v >> (8 * i))); }
  void u64(uint64_t v) { for (int i = 0; i < 8; ++i) b.push_back((unsigned char)(v >> (8 * i))); }
  void i32(int32_t v) { u32(uint32_t(v)); }
  void f64(double v) { uint64_t u; std::memcpy(&u, &v, 8); u64(u); }
  void f32(float v) { uint32_t u; std::memcpy(&u, &v, 4); u32(u); }
  void vec(const glm::dvec3& v) { f64(v.x); f64(v.y); f64(v.z); }
};
struct Reader {
  const unsigned char* p;
  std::size_t n, pos = 0;
  const std::string& path;
  void need(std::size_t k) { if (pos + k > n) throw Error(path + ": truncated .uts header"); }
  uint32_t u32() { need(4); uint32_t v = 0; for (int i = 0; i < 4; ++i) v |= uint32_t(p[pos + i]) << (8 * i); pos += 4; return v; }
  uint64_t u64() { need(8); uint64_t v = 0; for (int i = 0; i < 8; ++i) v |= uint64_t(p[pos + i]) << (8 * i); pos += 8; return v; }
  int32_t i32() { return int32_t(u32()); }
  double f64() { const uint64_t u = u64(); double v; std::memcpy(&v, &u, 8); return v; }
  float f32() { const uint32_t u = u32(); float v; std::memcpy(&v, &u, 4); return v; }
  glm::dvec3 vec() { glm::dvec3 v; v.x = f64(); v.y = f64(); v.z = f64(); return v; }
};

void sha256(const unsigned char* data, std::size_t n, unsigned char out[32]) {
  EVP_MD_CTX* ctx = EVP_MD_CTX_new();
  EVP_DigestInit_ex(ctx, EVP_sha256(), nullptr);
  EVP_DigestUpdate(ctx, data, n);
  unsigned int len = 0;
  EVP_DigestFinal_ex(ctx, out, &len);
  EVP_MD_CTX_free(ctx);
}
}  // namespace

void write_uts(const PreparedScene& sc, const std::string& path) {
  const EncodedStream& es = sc.stream;
  Writer w;
  w.b.reserve(HEADER_BYTES + es.chunks.size() * CHUNK_BYTES + es.words.size() * 8 + 32);
  if (es.bounds.size() != es.chunks.size()) throw Error("internal: chunk bounds missing");
  for (char c : MAGIC) w.b.push_back((unsigned char)c);
  w.u32(UTS_VERSION);
  w.u32(HEADER_BYTES);
  w.u32(uint32_t(es.fmt.n_v));
  w.u32(uint32_t(es.fmt.n_off));
  for (int q = 0; q < 3; ++q) w.i32(es.fmt.base[q]);
  w.u32(uint32_t(sc.uts.m));
  w.u64(es.stats.strips);
  w.u64(es.stats.triangles);
  w.u64(es.stats.bits);
  w.u64(es.chunks.size());
  w.f64(es.xf.delta_l);
  w.vec(es.xf.origin);
  for (int c = 0; c < 3; ++c) for (int r = 0; r < 3; ++r) w.f64(es.xf.rot[c][r]);
  w.f64(es.radius);
  w.f64(sc.uts.d_min);
  w.f64(sc.uts.gamma);
  w.f64(sc.uts.l_max);
  w.f64(sc.uts.size);
  w.f64(sc.area);
  w.vec(sc.bounds.lo);
  w.vec(sc.bounds.hi);
  w.f64(sc.quant_max_error);
  w.f64(sc.quant_rms_error);
  w.u64(sc.input_triangles);
  w.f64(sc.longest_edge);
  w.u64(es.stats.long_starts);
  w.u64(es.stats.restarts_offset);
  w.u64(es.stats.restarts_length);
  std::string name = sc.name.substr(0, NAME_BYTES - 1);
  name.resize(NAME_BYTES, '\0');
  w.b.insert(w.b.end(), name.begin(), name.end());
  w.u32(es.closed ? 1 : 0);
  w.i32(es.orientation);
  for (int k = 0; k < dp::RES_CLASSES; ++k) w.b.push_back((unsigned char)es.fmt.res_w[k]);
  w.b.push_back((unsigned char)es.fmt.reuse_code);
  if (w.b.size() > HEADER_BYTES) throw Error("internal: .uts header overflow");
  w.b.resize(HEADER_BYTES, 0);
  for (std::size_t i = 0; i < es.chunks.size(); ++i) {
    const dp::ChunkEntry& c = es.chunks[i];
    const ChunkBounds& b = es.bounds[i];
    w.u64(c.bit); w.u64(c.strips); w.u64(c.triangles);
    for (int q = 0; q < 3; ++q) w.i32(b.lo[q]);
    for (int q = 0; q < 3; ++q) w.i32(b.hi[q]);
    for (int q = 0; q < 3; ++q) w.f32(b.axis[q]);
    w.f32(b.cos_half);
  }
  const uint64_t nwords = (es.stats.bits + 63) >> 6;
#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__
  {  // the payload words as they are in memory (u64's byte order): one copy, not 8 push_backs a word
    const std::size_t at = w.b.size();
    w.b.resize(at + nwords * 8);
    if (nwords) std::memcpy(w.b.data() + at, es.words.data(), nwords * 8);
  }
#else
  for (uint64_t i = 0; i < nwords; ++i) w.u64(es.words[i]);
#endif
  unsigned char md[32];
  sha256(w.b.data(), w.b.size(), md);
  w.b.insert(w.b.end(), md, md + 32);
  write_file_atomic(path, [&](std::ostream& out) { out.write(reinterpret_cast<const char*>(w.b.data()), std::streamsize(w.b.size())); });
}

PreparedScene read_uts(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error("cannot open " + path);
  return read_uts(in, path);
}

PreparedScene read_uts(std::istream& in, const std::string& path) {
  // Read straight into the stream's own arrays (no second copy of the file), hashing as we go.
  in.seekg(0, std::ios::end);
  const std::streamoff end = in.tellg();
  if (end < 0) throw Error("cannot read " + path);
  const uint64_t size = uint64_t(end);
  in.seekg(0);
  if (size < 8 + 4) throw Error(path + ": not a .uts file (too short)");
  std::vector<unsigned char> head(HEADER_BYTES);
  if (!in.read(reinterpret_cast<char*>(head.data()), std::streamsize(std::min<uint64_t>(size, HEADER_BYTES))))
    throw Error(path + ": truncated .uts header");
  if (std::memcmp(head.data(), MAGIC, 8) != 0) throw Error(path + ": not a .uts file (bad magic)");
  Reader r{head.data(), head.size(), 8, path};
  const uint32_t version = r.u32();
  if (version != UTS_VERSION)
    throw Error(path + ": .uts version " + std::to_string(version) + " is not supported (this ptp reads version " +
                std::to_string(UTS_VERSION) + (version < UTS_VERSION ? "; the stream encoding changed: re-run ptp prepare" : "") +
                ")");
  if (r.u32() != HEADER_BYTES) throw Error(path + ": unexpected .uts header size");
  if (size < HEADER_BYTES + 32) throw Error(path + ": truncated .uts file");
  PreparedScene sc;
  EncodedStream& es = sc.stream;
  es.fmt.n_v = int(r.u32());
  es.fmt.n_off = int(r.u32());
  for (int q = 0; q < 3; ++q) es.fmt.base[q] = r.i32();
  sc.uts.m = int(r.u32());
  es.stats.strips = r.u64();
  es.stats.triangles = r.u64();
  es.stats.bits = r.u64();
  const uint64_t nchunks = r.u64();
  // Sizes first: they say whether the checksum can even be where it should be.
  const uint64_t nwords = (es.stats.bits + 63) >> 6;
  if (nchunks > size / CHUNK_BYTES || nwords > size / 8 ||
      uint64_t(HEADER_BYTES) + nchunks * CHUNK_BYTES + nwords * 8 + 32 != size)
    throw Error(path + ": .uts file size does not match its header (truncated or corrupt)");
  EVP_MD_CTX* ctx = EVP_MD_CTX_new();
  EVP_DigestInit_ex(ctx, EVP_sha256(), nullptr);
  EVP_DigestUpdate(ctx, head.data(), head.size());
  std::vector<uint64_t> table(CHUNK_BYTES / 8 * nchunks);
  es.words.assign(nwords + 1, 0);  // + the zero padding word the decoder may touch
  const bool ok_table = bool(in.read(reinterpret_cast<char*>(table.data()), std::streamsize(table.size() * 8)));
  const bool ok_words = ok_table && bool(in.read(reinterpret_cast<char*>(es.words.data()), std::streamsize(nwords * 8)));
  unsigned char want[32] = {}, got[32] = {};
  const bool ok_sum = ok_words && bool(in.read(reinterpret_cast<char*>(want), 32));
  if (ok_sum) {
    EVP_DigestUpdate(ctx, table.data(), table.size() * 8);
    EVP_DigestUpdate(ctx, es.words.data(), nwords * 8);
  }
  unsigned int len = 0;
  EVP_DigestFinal_ex(ctx, got, &len);
  EVP_MD_CTX_free(ctx);
  if (!ok_sum) throw Error(path + ": truncated .uts file");
  if (std::memcmp(want, got, 32) != 0) throw Error(path + ": .uts checksum mismatch (the file is corrupt)");
  static_assert(sizeof(dp::ChunkEntry) == 24, "chunk entries are three uint64");
  es.chunks.resize(nchunks);
  es.bounds.resize(nchunks);
  for (uint64_t c = 0; c < nchunks; ++c) {
    const uint64_t* e = &table[CHUNK_BYTES / 8 * c];
    es.chunks[c] = {e[0], e[1], e[2]};
    const unsigned char* bb = reinterpret_cast<const unsigned char*>(e + 3);
    Reader br{bb, 40, 0, path};
    ChunkBounds& b = es.bounds[c];
    for (int q = 0; q < 3; ++q) b.lo[q] = br.i32();
    for (int q = 0; q < 3; ++q) b.hi[q] = br.i32();
    for (int q = 0; q < 3; ++q) b.axis[q] = br.f32();
    b.cos_half = br.f32();
  }
  es.xf.delta_l = r.f64();
  es.xf.origin = r.vec();
  for (int c = 0; c < 3; ++c) for (int rr = 0; rr < 3; ++rr) es.xf.rot[c][rr] = r.f64();
  es.radius = r.f64();
  const double d_min = r.f64(), gamma = r.f64(), l_max = r.f64(), size_l = r.f64();
  sc.area = r.f64();
  sc.bounds.lo = r.vec();
  sc.bounds.hi = r.vec();
  sc.quant_max_error = r.f64();
  sc.quant_rms_error = r.f64();
  sc.input_triangles = std::size_t(r.u64());
  sc.longest_edge = r.f64();
  es.stats.long_starts = r.u64();
  es.stats.restarts_offset = r.u64();
  es.stats.restarts_length = r.u64();
  sc.name.assign(reinterpret_cast<const char*>(head.data() + r.pos), NAME_BYTES);
  sc.name = sc.name.c_str();
  r.pos += NAME_BYTES;
  const uint32_t closed = r.u32();
  es.orientation = r.i32();
  for (int k = 0; k < dp::RES_CLASSES; ++k) es.fmt.res_w[k] = int(head[r.pos + std::size_t(k)]);
  r.pos += dp::RES_CLASSES;
  es.fmt.reuse_code = int(head[r.pos]);
  r.pos += 1;
  if (closed > 1 || es.orientation < -1 || es.orientation > 1 || (!closed && es.orientation != 0))
    throw Error(path + ": .uts header holds an invalid closed/orientation flag");
  es.closed = closed == 1;
  if (!(es.xf.delta_l > 0) || !std::isfinite(es.xf.delta_l) || !(d_min > 0) || !(gamma > 0) || !(l_max > 0) ||
      !std::isfinite(es.radius) || !(es.radius >= 0) || sc.uts.m < 2)
    throw Error(path + ": .uts header holds invalid parameters");
  try {
    sc.uts = make_uts_params(d_min, gamma, sc.uts.m, size_l, sc.area);
    validate_stream(es.view(), es.stats.strips, es.stats.triangles);
    // The host culls by these bounds before the bus: a table that lied would drop visible
    // triangles, so it must be exactly what the stream holds.
    const std::vector<ChunkBounds> want_bounds = chunk_bounds(es.view());
    for (uint64_t c = 0; c < nchunks; ++c) {
      es.bounds[c].bits = want_bounds[c].bits;
      if (!(es.bounds[c] == want_bounds[c]))
        throw Error("chunk " + std::to_string(c) + "'s bounds do not match its triangles");
    }
  } catch (const Error& e) {
    throw Error(path + ": " + e.what());
  }
  es.stats.steps = es.stats.triangles - es.stats.strips;
  sc.uts_triangles = std::size_t(es.stats.triangles);
  sc.from_file = false;
  return sc;
}

}  // namespace ptp::host

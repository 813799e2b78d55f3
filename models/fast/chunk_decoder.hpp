#pragma once
// The fast model's own stream decoder (issue 15, round 5): a whole chunk at a time into arrays,
// for the lean loop (models/fast/lean_loop.hpp). It decodes the stream of hw/datapath/decoder.hpp
// (docs/stream.md) to the same vertices and triangles as dp::decode_strip with its TriHistory;
// tests/fast_decoder_check.hpp compares the two vertex for vertex and triangle for triangle on
// every stream of the suite's stream tests (test_fast_passes, test_stream_history, test_stream).
//
// What differs from dp::decode_strip (the cost of the decoder was 57 % of the fast model's time
// at N_sub 1, docs/benchmarks.md round 4):
//   - the history is the chunk's triangle list itself: triangle k of TriHistory (0 = newest) is
//     triangle T - 1 - k of the chunk, so a step stores its vertex and its three corner numbers
//     and nothing else (dp::decode_strip also pushes the triangle's nine coordinates);
//   - a per-stream table (StepTable) gives, from the step's low five bits (swap and the code
//     word), the step's length, where its residuals start and their width, so the serial chain
//     from one step to the next is a window load, one table load and an add;
//   - the three residuals and the triple's nine coordinates stay in registers; the reuse and the
//     prediction are both formed and one is selected, without a branch;
//   - the window reads two words without a branch (the payload's padding word makes the second
//     always readable for a position inside the payload, decoder.hpp's BitReader).
// A strip start (one per 20-30 triangles) is read by chunk_strip_start: read_strip_start's fields
// from windows, an attached start's history triangles from the chunk's lists (since round 9; before,
// dp::read_strip_start itself on a TriHistory the start's one or two triangles were copied into).
#include <cstdint>
#include <vector>

#include "hw/datapath/decoder.hpp"

namespace ptp::fast {

// A decoded chunk: the vertices in stream order (a strip start's three, then one per step) and the
// triangles as three chunk-relative vertex numbers each, in stream order (the order of the
// triple after each start and step, as TriHistory holds it).
struct ChunkBuffer {
  std::vector<int32_t> x, y, z;  // padded by 16 (the vector vertex pass reads eight at a time)
  std::vector<uint32_t> tri;     // padded by 24 (the vector filter reads 24 corners at a time)
  uint32_t nv = 0, nt = 0;
  void fit(std::size_t vertices, std::size_t triangles) {
    if (vertices + 16 > x.size()) {
      const std::size_t n = 2 * vertices + 16;
      x.resize(n);
      y.resize(n);
      z.resize(n);
    }
    if (3 * triangles + 24 > tri.size()) tri.resize(6 * triangles + 24);
  }
};

// Per stream: by the step's first five bits (swap, then up to four bits of the code word),
// the step's length | where its residuals (or the reuse's history index) start << 8 | the
// residual width << 16 (1 for a reuse: formed and not used) | reuse << 24.
struct StepTable {
  uint32_t e[32];
  explicit StepTable(const dp::StreamFormat& f) {
    for (uint32_t v = 0; v < 32; ++v) {
      const int i = dp::code_word(v >> 1);
      const int k = dp::code_word_symbol(f, i);
      const int start = 1 + dp::code_word_bits(i);
      const bool reuse = k == dp::VCODE_REUSE;
      const int width = reuse ? 1 : f.res_w[k];
      e[v] = uint32_t(1 + dp::vcode_bits(f, k)) | uint32_t(start) << 8 | uint32_t(width) << 16 | uint32_t(reuse) << 24;
    }
  }
};

// The StepTable of the last format asked for, built again only when that format's residual widths
// or reuse code word differ (so once per stream, not once per chunk: the chunks of a prepared UTS
// hold 190-310 triangles, and the table's 32 entries cost about 1,000 instructions).
struct StepTableCache {
  StepTable tab{dp::StreamFormat{}};
  dp::StreamFormat key;
  const StepTable& get(const dp::StreamFormat& f) {
    bool same = f.reuse_code == key.reuse_code;
    for (int k = 0; k < dp::RES_CLASSES; ++k) same &= f.res_w[k] == key.res_w[k];
    if (!same) {
      tab = StepTable(f);
      key = f;
    }
    return tab;
  }
};

// The 64 stream bits from pos (the payload's padding word keeps w[i + 1] readable).
PTP_HOT uint64_t chunk_window(const uint64_t* w, uint64_t pos) {
  const uint64_t i = pos >> 6;
  const unsigned s = unsigned(pos & 63);
  return (w[i] >> s) | ((w[i + 1] << 1) << (63 - s));
}

// Component field q of width wd from bit start of v, sign-extended (start + 3 wd <= 50).
PTP_HOT int32_t chunk_residual(uint64_t v, unsigned start, unsigned wd, unsigned q) {
  return int32_t(int64_t(v << (64 - start - (q + 1) * wd)) >> (64 - wd));
}

// Chunk triangle T - 1 - k of a chunk of T triangles: history triangle k (clamped to the chunk's
// first for a corrupt stream, which validate_stream refuses).
PTP_HOT std::size_t chunk_history_tri(uint32_t nt, uint32_t k) {
  const int64_t src = int64_t(nt) - 1 - int64_t(k);
  return std::size_t(src < 0 ? 0 : src);
}

// A strip start from bit pos (moved past it) into x (the start triangle, winding order); returns
// the steps that follow. dp::read_strip_start's fields and arithmetic (decoder.hpp, docs/stream.md)
// read from 64-bit windows without a branch on a field's width, an attached start's vertex code
// through the step table (its code word follows the rotation field as a step's follows its swap
// bit), and the history triangles it names taken from the chunk's own lists, as the steps' reuses
// are (no TriHistory, no copies of their coordinates).
PTP_HOT uint32_t chunk_strip_start(const dp::StreamFormat& f, const StepTable& tab, const uint64_t* w, uint64_t& pos,
                                   const ChunkBuffer& c, int32_t x[3][3]) {
  using namespace dp;
  const uint64_t v = chunk_window(w, pos);
  const unsigned lb = (v & 1) ? STRIP_LEN_BITS : STRIP_LEN_SHORT_BITS;
  const uint32_t steps = uint32_t(v >> 1) & ((1u << lb) - 1u);
  const uint32_t mode = uint32_t(v >> (1 + lb)) & ((1u << START_MODE_BITS) - 1u);
  uint64_t p = pos + 1 + lb + START_MODE_BITS;
  const int32_t* P[3] = {c.x.data(), c.y.data(), c.z.data()};
  if (mode == START_ATTACHED) {
    // | hist:6 | edge:2 | rot:2 | the vertex code | (59 bits at most: one window)
    const uint64_t u = chunk_window(w, p);
    const uint32_t k = uint32_t(u) & uint32_t(HIST_TRIS - 1);
    const uint32_t e = uint32_t(u >> HIST_BITS) & 3u, r = uint32_t(u >> (HIST_BITS + START_EDGE_BITS)) & 3u;
    constexpr unsigned AT = HIST_BITS + START_EDGE_BITS + START_ROT_BITS - 1;  // the table's "swap" bit
    const uint64_t cv = u >> AT;
    const uint32_t te = tab.e[cv & 31];
    const unsigned start = (te >> 8) & 0xff, wd = (te >> 16) & 0xff;
    const bool reuse = (te >> 24) != 0;
    p += AT + (te & 0xff);
    // history triangle k's edge (p, q) = (h[e], h[e + 1 mod 3]), o the third (e = 3 read as 2)
    const uint32_t* ht = c.tri.data() + 3 * chunk_history_tri(c.nt, k);
    const int ec = e > 2 ? 2 : int(e), rc = r > 2 ? 2 : int(r);
    const uint32_t ip = ht[ec], iq = ht[ec == 2 ? 0 : ec + 1], io = ht[ec == 0 ? 2 : ec - 1];
    const uint32_t rv = c.tri[3 * chunk_history_tri(c.nt, uint32_t(cv >> start) & uint32_t(HIST_TRIS - 1)) + REUSE_SLOT];
    int32_t t[3][3];  // (q, p, n)
    for (int q = 0; q < 3; ++q) {
      t[0][q] = P[q][iq];
      t[1][q] = P[q][ip];
      t[2][q] = reuse ? P[q][rv] : step_predict(P[q][iq], P[q][ip], P[q][io], chunk_residual(cv, start, wd, unsigned(q)));
    }
    for (int j = 0; j < 3; ++j) {  // rotated by rot: x[j] = t[(j + rot) mod 3]
      const int src = j + rc >= 3 ? j + rc - 3 : j + rc;
      for (int q = 0; q < 3; ++q) x[j][q] = t[src][q];
    }
  } else {  // compact: V1 absolute, V2 - V1, V3 - V1; long (and the invalid mode 3): all absolute
    const bool long_start = mode != START_COMPACT;
    const unsigned nv = unsigned(f.n_v), wb = long_start ? nv : unsigned(f.n_off);
    const uint64_t mv = (uint64_t(1) << nv) - 1, mb = (uint64_t(1) << wb) - 1;
    for (int q = 0; q < 3; ++q, p += nv) x[0][q] = f.base[q] + int32_t(chunk_window(w, p) & mv);
    for (int j = 1; j < 3; ++j)
      for (int q = 0; q < 3; ++q, p += wb) {
        const uint64_t a = chunk_window(w, p) & mb;
        x[j][q] = long_start ? f.base[q] + int32_t(a) : x[0][q] + sign_extend(a, f.n_off);
      }
  }
  pos = p;
  return steps;
}

// One strip from bit pos (moved past it) appended to c; returns its steps.
PTP_HOT uint32_t chunk_strip(const dp::StreamFormat& f, const StepTable& tab, const uint64_t* w, uint64_t& pos,
                             ChunkBuffer& c) {
  using namespace dp;
  int32_t s0[3][3];
  const uint32_t steps = chunk_strip_start(f, tab, w, pos, c, s0);
  c.fit(std::size_t(c.nv) + 3 + steps, std::size_t(c.nt) + 1 + steps);
  int32_t* px = c.x.data();
  int32_t* py = c.y.data();
  int32_t* pz = c.z.data();
  uint32_t* tri = c.tri.data();
  uint32_t t0 = c.nv, t1 = c.nv + 1, t2 = c.nv + 2;
  int32_t x0 = s0[0][0], y0 = s0[0][1], z0 = s0[0][2];
  int32_t x1 = s0[1][0], y1 = s0[1][1], z1 = s0[1][2];
  int32_t x2 = s0[2][0], y2 = s0[2][1], z2 = s0[2][2];
  for (int j = 0; j < 3; ++j) {
    px[t0 + j] = s0[j][0];
    py[t0 + j] = s0[j][1];
    pz[t0 + j] = s0[j][2];
    tri[3 * std::size_t(c.nt) + j] = t0 + uint32_t(j);
  }
  uint32_t nt = c.nt + 1, fresh = c.nv + 3;
  for (uint32_t i = 0; i < steps; ++i, ++fresh, ++nt) {
    const uint64_t v = chunk_window(w, pos);
    const uint32_t e = tab.e[v & 31];
    pos += e & 0xff;
    const unsigned start = (e >> 8) & 0xff, wd = (e >> 16) & 0xff;
    const bool reuse = (e >> 24) != 0;
    const bool swap = (v & 1) != 0;
    // the reuse's vertex: slot 2 of history triangle hk, i.e. corner 2 of chunk triangle nt - 1 - hk
    const int64_t hk = int64_t((v >> start) & (HIST_TRIS - 1));
    const int64_t src = int64_t(nt) - 1 - hk;
    const uint32_t rv = tri[3 * std::size_t(src < 0 ? 0 : src) + 2];
    // swap 0: (x0, x2, n), x1 leaves; swap 1: (x2, x1, n), x0 leaves (decoder.hpp's Step)
    const uint32_t a = swap ? t2 : t0, b = swap ? t1 : t2;
    const int32_t ax = swap ? x2 : x0, ay = swap ? y2 : y0, az = swap ? z2 : z0;
    const int32_t bx = swap ? x1 : x2, by = swap ? y1 : y2, bz = swap ? z1 : z2;
    const int32_t cx = swap ? x0 : x1, cy = swap ? y0 : y1, cz = swap ? z0 : z1;
    const int32_t nx = reuse ? px[rv] : step_predict(ax, bx, cx, chunk_residual(v, start, wd, 0));
    const int32_t ny = reuse ? py[rv] : step_predict(ay, by, cy, chunk_residual(v, start, wd, 1));
    const int32_t nz = reuse ? pz[rv] : step_predict(az, bz, cz, chunk_residual(v, start, wd, 2));
    px[fresh] = nx;
    py[fresh] = ny;
    pz[fresh] = nz;
    uint32_t* o = tri + 3 * std::size_t(nt);
    o[0] = a;
    o[1] = b;
    o[2] = fresh;
    t0 = a;
    t1 = b;
    t2 = fresh;
    x0 = ax, y0 = ay, z0 = az;
    x1 = bx, y1 = by, z1 = bz;
    x2 = nx, y2 = ny, z2 = nz;
  }
  c.nv = fresh;
  c.nt = nt;
  return steps;
}

// The chunk of `strips` strips from the reader's position (moved past them) into c.
inline void decode_chunk(const dp::StreamFormat& f, const StepTable& tab, dp::BitReader& br, uint64_t strips,
                         ChunkBuffer& c) {
  c.nv = 0;
  c.nt = 0;
  for (uint64_t s = 0; s < strips; ++s) chunk_strip(f, tab, br.w, br.pos, c);
}

}  // namespace ptp::fast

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
//     word), the step's length, where its residuals start and their width;
//   - since round 10 the steps are a kernel of their own (chunk_steps): the next step's five bits
//     are taken from the current step's window shifted by its length (a step is at most 50 bits,
//     the window 57), so the serial chain from one step to the next is the table's length load
//     and a shift, and the window itself is one unaligned load (chunk_window57) off that chain;
//     only the newest vertex's coordinates are carried (the prediction reads the two older
//     corners back from the arrays); a BMI2 form (shifts by any register) is chosen at run time;
//   - the window reads never touch memory past the payload's padding word (decoder.hpp's BitReader).
// A strip start (one per 20-30 triangles) is read by chunk_strip_start: read_strip_start's fields
// from windows, an attached start's history triangles from the chunk's lists (since round 9; before,
// dp::read_strip_start itself on a TriHistory the start's one or two triangles were copied into).
#include <cstdint>
#include <cstdlib>
#include <cstring>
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
// For chunk_steps (round 10): len, the step's length alone (the serial chain's one load), and sh,
// the entry's shifts: component q's residual is int64(v << s_q) >> r with s_q = 64 - start -
// (q + 1) width in byte q and r = 64 - width in byte 3, start (where a reuse's history index lies)
// in byte 4, reuse in byte 6 (each count is below 64, which is all a shift reads of it).
struct StepTable {
  uint32_t e[32];
  uint64_t sh[32];
  uint8_t len[32];
  explicit StepTable(const dp::StreamFormat& f) {
    for (uint32_t v = 0; v < 32; ++v) {
      const int i = dp::code_word(v >> 1);
      const int k = dp::code_word_symbol(f, i);
      const int start = 1 + dp::code_word_bits(i);
      const bool reuse = k == dp::VCODE_REUSE;
      const int width = reuse ? 1 : f.res_w[k];
      const int len = 1 + dp::vcode_bits(f, k);
      e[v] = uint32_t(len) | uint32_t(start) << 8 | uint32_t(width) << 16 | uint32_t(reuse) << 24;
      sh[v] = 0;
      for (int q = 0; q < 3; ++q) sh[v] |= uint64_t(64 - start - (q + 1) * width) << (8 * q);
      this->len[v] = uint8_t(len);
      sh[v] |= uint64_t(64 - width) << 24 | uint64_t(start) << 32 | uint64_t(reuse) << 48;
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

// At least the 57 stream bits from pos (little-endian: stream bit b is bit b mod 8 of byte b / 8), by
// one unaligned load of the eight bytes from pos / 8: a shorter chain from a bit position to its
// window than chunk_window's two word loads and shifts. The bytes read lie in words pos / 64 and
// pos / 64 + 1, which the padding word keeps readable for any pos up to the payload's end.
static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__, "chunk_window57 reads the words as bytes");
PTP_HOT uint64_t chunk_window57(const unsigned char* bytes, uint64_t pos) {
  uint64_t v;
  std::memcpy(&v, bytes + (pos >> 3), sizeof v);
  return v >> (pos & 7);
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

// The steps of one strip after its start triangle (vertices fresh - 3, fresh - 2, fresh - 1, the
// coordinates s0), a kernel of its own (round 10). In chunk_strip GCC kept the bit position in
// BitReader::pos and stored it every step, reloaded the table and the array pointers from the
// stack (a store into tri might alias the StepTable for all it knew) and spilled the triple's nine
// coordinates: about 100 instructions a step, and a serial chain from one step's bit position to
// the next of two word loads, five shifts and ors, the table load and an add. Here the next step's
// table index is this step's window shifted by this step's length (the chain: the length's load
// and a shift; the window of the next step, one unaligned load, leaves the chain), the outputs are
// restrict-qualified, the position is a local, and only the newest vertex's coordinates (x2, y2,
// z2) are carried: the
// prediction a + b - c of decoder.hpp's Step is, for the two cases of the swap bit,
//   swap 0: (t0, t2, n), t1 leaves:  n = P[t0] + x2 - P[t1] + d
//   swap 1: (t2, t1, n), t0 leaves:  n = x2 + P[t1] - P[t0] + d
// i.e. x2 + d + (P[t0] - P[t1]) negated when swap is 1, formed without a branch from the two older
// corners, which were stored at least a step before (the same integers mod 2^32 as step_predict).
// A reuse's vertex is loaded unconditionally (a valid vertex of the chunk even when not a reuse)
// and selected. The residuals' shifts come from the table (StepTable::sh). Returns the bit
// position after the last step.
PTP_HOT uint64_t chunk_steps_body(const StepTable* __restrict tab,
                                  const uint64_t* __restrict w, uint64_t pos,
                             uint32_t steps, int32_t* __restrict px, int32_t* __restrict py,
                             int32_t* __restrict pz, uint32_t* __restrict tri, uint32_t nt, uint32_t fresh,
                             const int32_t s0[3][3]) {
  using namespace dp;
  uint32_t t0 = fresh - 3, t1 = fresh - 2;
  uint32_t x2 = uint32_t(s0[2][0]), y2 = uint32_t(s0[2][1]), z2 = uint32_t(s0[2][2]);
  const uint32_t end = nt + steps;
  const uint32_t dv = fresh - nt;  // fresh = nt + dv through the strip
  const unsigned char* bytes = reinterpret_cast<const unsigned char*>(w);
  uint64_t v = chunk_window57(bytes, pos);
  unsigned k = unsigned(v & 31);
  for (; nt != end; ++nt) {
    const uint32_t fr = nt + dv, t2 = fr - 1;
    const uint64_t h = tab->sh[k];  // (one base register for both arrays)
    const unsigned len = tab->len[k];
    pos += len;
    k = unsigned(v >> len) & 31;  // the next step's first five bits, still in this window (len <= 50)
    const bool reuse = ((h >> 48) & 1) != 0;
    const uint32_t m = 0u - uint32_t(v & 1);  // all ones when swap
    // the reuse's vertex: slot 2 of history triangle hk, i.e. corner 2 of chunk triangle nt - 1 - hk
    const int64_t hk = int64_t((v >> ((h >> 32) & 63)) & (HIST_TRIS - 1));
    const int64_t src = int64_t(nt) - 1 - hk;
    const uint32_t rv = tri[3 * std::size_t(src < 0 ? 0 : src) + REUSE_SLOT];
    const unsigned r = unsigned(h >> 24) & 63;
    const uint32_t rx = uint32_t(int64_t(v << (h & 63)) >> r);
    const uint32_t ry = uint32_t(int64_t(v << ((h >> 8) & 63)) >> r);
    const uint32_t rz = uint32_t(int64_t(v << ((h >> 16) & 63)) >> r);
    const uint32_t ex = uint32_t(px[t0]) - uint32_t(px[t1]), ey = uint32_t(py[t0]) - uint32_t(py[t1]),
                   ez = uint32_t(pz[t0]) - uint32_t(pz[t1]);
    const uint32_t nx = reuse ? uint32_t(px[rv]) : x2 + rx + ((ex ^ m) - m);
    const uint32_t ny = reuse ? uint32_t(py[rv]) : y2 + ry + ((ey ^ m) - m);
    const uint32_t nz = reuse ? uint32_t(pz[rv]) : z2 + rz + ((ez ^ m) - m);
    px[fr] = int32_t(nx);
    py[fr] = int32_t(ny);
    pz[fr] = int32_t(nz);
    const uint32_t a = m ? t2 : t0, b = m ? t1 : t2;
    uint32_t* o = tri + 3 * std::size_t(nt);
    o[0] = a;
    o[1] = b;
    o[2] = fr;
    t0 = a;
    t1 = b;
    x2 = nx, y2 = ny, z2 = nz;
    v = chunk_window57(bytes, pos);
  }
  return pos;
}

// The kernel as a function of its own (not inlined into the chunk loop, whose strip start's live
// values made GCC spill the kernel's registers), in the generic and the BMI2 form.
#define PTP_CHUNK_STEPS_ARGS                                                                          \
  const StepTable *__restrict tab, const uint64_t *__restrict w, uint64_t pos, uint32_t steps,         \
      int32_t *__restrict px, int32_t *__restrict py, int32_t *__restrict pz, uint32_t *__restrict tri, \
      uint32_t nt, uint32_t fresh, const int32_t s0[3][3]
__attribute__((noinline)) inline uint64_t chunk_steps(PTP_CHUNK_STEPS_ARGS) {
  return chunk_steps_body(tab, w, pos, steps, px, py, pz, tri, nt, fresh, s0);
}
#if defined(__x86_64__) && defined(__GNUC__)
#define PTP_DECODER_BMI2 1
__attribute__((noinline, target("bmi2"))) inline uint64_t chunk_steps_bmi2(PTP_CHUNK_STEPS_ARGS) {
  return chunk_steps_body(tab, w, pos, steps, px, py, pz, tri, nt, fresh, s0);
}
#endif
#undef PTP_CHUNK_STEPS_ARGS

// One strip from bit pos (moved past it) appended to c; returns its steps.
template <bool BMI2>
PTP_HOT uint32_t chunk_strip(const dp::StreamFormat& f, const StepTable& tab, const uint64_t* w, uint64_t& pos,
                             ChunkBuffer& c) {
  int32_t s0[3][3];
  uint64_t p = pos;
  const uint32_t steps = chunk_strip_start(f, tab, w, p, c, s0);
  c.fit(std::size_t(c.nv) + 3 + steps, std::size_t(c.nt) + 1 + steps);
  const uint32_t t0 = c.nv;
  for (int j = 0; j < 3; ++j) {
    c.x[t0 + j] = s0[j][0];
    c.y[t0 + j] = s0[j][1];
    c.z[t0 + j] = s0[j][2];
    c.tri[3 * std::size_t(c.nt) + j] = t0 + uint32_t(j);
  }
#ifdef PTP_DECODER_BMI2
  if (BMI2)
    pos = chunk_steps_bmi2(&tab, w, p, steps, c.x.data(), c.y.data(), c.z.data(), c.tri.data(), c.nt + 1, c.nv + 3, s0);
  else
#endif
    pos = chunk_steps(&tab, w, p, steps, c.x.data(), c.y.data(), c.z.data(), c.tri.data(), c.nt + 1, c.nv + 3, s0);
  c.nv += 3 + steps;
  c.nt += 1 + steps;
  return steps;
}

// The chunk of `strips` strips from the reader's position (moved past them) into c.
template <bool BMI2>
PTP_HOT void decode_chunk_body(const dp::StreamFormat& f, const StepTable& tab, dp::BitReader& br, uint64_t strips,
                               ChunkBuffer& c) {
  c.nv = 0;
  c.nt = 0;
  uint64_t pos = br.pos;
  for (uint64_t s = 0; s < strips; ++s) chunk_strip<BMI2>(f, tab, br.w, pos, c);
  br.pos = pos;
}
// The same code compiled for BMI2 (shlx, shrx, sarx: a shift by any register, without the count in
// cl, which the step's five variable shifts otherwise queue on), chosen at run time (round 10).
#ifdef PTP_DECODER_BMI2
__attribute__((target("bmi2"))) inline void decode_chunk_bmi2(const dp::StreamFormat& f, const StepTable& tab,
                                                              dp::BitReader& br, uint64_t strips, ChunkBuffer& c) {
  decode_chunk_body<true>(f, tab, br, strips, c);
}
inline bool decoder_bmi2_enabled() {
  static const bool on = [] {
    const char* e = std::getenv("PTP_SIMD");
    if (e && std::strcmp(e, "0") == 0) return false;
    __builtin_cpu_init();
    return __builtin_cpu_supports("bmi2") != 0;
  }();
  return on;
}
#else
inline bool decoder_bmi2_enabled() { return false; }
#endif
// bmi2: the BMI2 form where the CPU has it (PTP_SIMD=0 takes the generic form, as for the vertex pass).
inline void decode_chunk(const dp::StreamFormat& f, const StepTable& tab, dp::BitReader& br, uint64_t strips,
                         ChunkBuffer& c, bool bmi2 = decoder_bmi2_enabled()) {
#ifdef PTP_DECODER_BMI2
  if (bmi2) return decode_chunk_bmi2(f, tab, br, strips, c);
#endif
  (void)bmi2;
  decode_chunk_body<false>(f, tab, br, strips, c);
}

}  // namespace ptp::fast

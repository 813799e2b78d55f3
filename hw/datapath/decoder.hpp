#pragma once
// The stream decoder (Fig. 3's input side): offset-encoded generalized triangle strips (eq. 2) in,
// one new vertex per triangle out. Bit layout: docs/stream.md. Pure integer code, shared by the
// fast model, the .uts validator and the SystemC decoder module.
#include <cstdint>

#include "hw/datapath/formats.hpp"

namespace ptp::dp {

// A step's residual (the new vertex less its parallelogram prediction) is sent in one of
// RES_CLASSES widths res_w[k] (each 1..N_RES_MAX bits, two's complement, per component; in any
// order), or the step reuses a vertex of the decoder's history. Which of the five is sent is a
// prefix code word (code_word): 0, 10, 110, 1110, 1111; the stream's reuse_code says which word
// is the reuse, and the classes take the other four words in order.
constexpr int RES_CLASSES = 4;
constexpr int N_RES_MAX = 15;

// Per-stream constants (the .uts header).
struct StreamFormat {
  int n_v = 16;          // bits of an absolute coordinate (unsigned, relative to base)
  int n_off = 6;         // bits of an offset component of a strip start (two's complement)
  int32_t base[3] = {0, 0, 0};  // grid coordinates of the stream's bounding-box minimum
  int res_w[RES_CLASSES] = {2, 4, 6, 8};  // the residual widths of the four step classes
  int reuse_code = 4;    // the code word (0..CODE_WORDS - 1) of a reuse; the classes take the others
};
// A strip header: | short:1 | steps: STRIP_LEN_SHORT_BITS (short = 0) or STRIP_LEN_BITS (short = 1)
// | mode:2 | and the start triangle in that mode (START_*, read_strip_start).
constexpr int STRIP_LEN_BITS = 12;                      // steps after the start triangle
constexpr int STRIP_LEN_SHORT_BITS = 5;                 // the short length field (most strips)
constexpr uint32_t STRIP_MAX_STEPS = (1u << STRIP_LEN_BITS) - 1;
constexpr int START_MODE_BITS = 2;
constexpr uint32_t START_COMPACT = 0, START_LONG = 1, START_ATTACHED = 2;
// An attached start names a triangle of the decoder's history (TriHistory: the chunk's last
// HIST_TRIS triangles) and one of its edges; the start triangle lies across that edge.
constexpr int START_EDGE_BITS = 2, START_ROT_BITS = 2;
constexpr int strip_len_field_bits(uint32_t steps) {
  return 1 + (steps < (1u << STRIP_LEN_SHORT_BITS) ? STRIP_LEN_SHORT_BITS : STRIP_LEN_BITS);
}
constexpr int STRIP_HEADER_MAX_BITS = 1 + STRIP_LEN_BITS + START_MODE_BITS;
constexpr int N_V_MAX = 24;                              // = VERTEX_BITS
constexpr int N_OFF_MIN = 2, N_OFF_MAX = 12;

// A new vertex (of a step, or the third of an attached start) is coded as a residual in one of the
// four classes or as a reuse of a vertex of the triangle history (HIST_BITS bits: which
// triangle; the vertex is its third, slot 2: the one its step or start brought last). The code word i, read first to last: 0 -> 0, 10 -> 1,
// 110 -> 2, 1110 -> 3, 1111 -> 4; word f.reuse_code is the reuse, the others are classes 0..3 in
// order (with reuse_code = 4: 0 -> class 0, ..., 1110 -> class 3, 1111 -> reuse). The encoder
// picks reuse_code and the widths per stream, so the most frequent kind of step gets the shortest
// word. VCODE_REUSE stands for the reuse "class".
constexpr int VCODE_REUSE = RES_CLASSES;
constexpr int CODE_WORDS = RES_CLASSES + 1;
constexpr int HIST_BITS = 6;  // the triangle history (TriHistory): its last HIST_TRIS triangles
constexpr int HIST_TRIS = 1 << HIST_BITS;
constexpr int REUSE_BITS = HIST_BITS;
constexpr uint32_t REUSE_SLOT = 2;  // the history triangle's vertex a reuse names
// Bits of code word i (1, 2, 3, 4, 4); the word of class k (or of the reuse, k = VCODE_REUSE) and
// the class a word stands for.
constexpr int code_word_bits(int i) { return i < 3 ? i + 1 : 4; }
constexpr int symbol_code_word(const StreamFormat& f, int k) {
  return k == VCODE_REUSE ? f.reuse_code : (k < f.reuse_code ? k : k + 1);
}
constexpr int code_word_symbol(const StreamFormat& f, int i) {
  return i == f.reuse_code ? VCODE_REUSE : (i < f.reuse_code ? i : i - 1);
}
// Bits of the code of class k (or of the reuse), of the vertex after it, and of a whole step.
constexpr int class_code_bits(const StreamFormat& f, int k) { return code_word_bits(symbol_code_word(f, k)); }
constexpr int vcode_bits(const StreamFormat& f, int k) {
  return class_code_bits(f, k) + (k == VCODE_REUSE ? REUSE_BITS : 3 * f.res_w[k]);
}
constexpr int class_step_bits(const StreamFormat& f, int k) { return 1 + vcode_bits(f, k); }
constexpr int vcode_max_bits(const StreamFormat& f) {
  int m = 0;
  for (int k = 0; k < CODE_WORDS; ++k) m = vcode_bits(f, k) > m ? vcode_bits(f, k) : m;
  return m;
}
constexpr int vcode_min_bits(const StreamFormat& f) {
  int m = vcode_bits(f, 0);
  for (int k = 1; k < CODE_WORDS; ++k) m = vcode_bits(f, k) < m ? vcode_bits(f, k) : m;
  return m;
}
// The longest step: what a decoder must have at hand; and the shortest.
constexpr int step_bits(const StreamFormat& f) { return 1 + vcode_max_bits(f); }
constexpr int step_bits_min(const StreamFormat& f) { return 1 + vcode_min_bits(f); }
constexpr bool residual_widths_valid(const StreamFormat& f) {
  bool ok = f.reuse_code >= 0 && f.reuse_code < CODE_WORDS;
  for (int k = 0; k < RES_CLASSES; ++k) ok = ok && f.res_w[k] >= 1 && f.res_w[k] <= N_RES_MAX;
  return ok;
}
// Bits of a start triangle after the header, per mode; the longest whole strip start.
constexpr int start_bits_compact(const StreamFormat& f) { return 3 * f.n_v + 6 * f.n_off; }
constexpr int start_bits_long(const StreamFormat& f) { return 9 * f.n_v; }
constexpr int start_bits_attached(const StreamFormat& f, int k) {
  return HIST_BITS + START_EDGE_BITS + START_ROT_BITS + vcode_bits(f, k);
}
constexpr int max2(int a, int b) { return a > b ? a : b; }
constexpr int start_bits_max(const StreamFormat& f) {
  return STRIP_HEADER_MAX_BITS + max2(max2(start_bits_compact(f), start_bits_long(f)),
                                      HIST_BITS + START_EDGE_BITS + START_ROT_BITS + vcode_max_bits(f));
}
// The shortest strip start (a short header and the shortest attached start, or a compact one).
constexpr int start_bits_min(const StreamFormat& f) {
  const int attached = HIST_BITS + START_EDGE_BITS + START_ROT_BITS + vcode_min_bits(f);
  return 1 + STRIP_LEN_SHORT_BITS + START_MODE_BITS + (attached < start_bits_compact(f) ? attached : start_bits_compact(f));
}

// Where a thread may start decoding: every chunk begins with a strip header.
struct ChunkEntry {
  uint64_t bit;        // bit offset of the chunk's first strip
  uint64_t strips;     // strips in the chunk
  uint64_t triangles;  // triangles in the chunk
};

// A whole encoded stream as the processor sees it.
struct StreamView {
  const uint64_t* words = nullptr;  // payload, LSB-first, plus one zero word of padding
  uint64_t bits = 0;                // payload length
  StreamFormat fmt;
  const ChunkEntry* chunks = nullptr;
  uint64_t n_chunks = 0;
};

// LSB-first bit reader over 64-bit words. The payload carries one padding word, so a read of up
// to 64 bits at any position below `bits` never touches memory past the buffer.
// peek_bits is the reader itself, on the words and a bit position (the hardware decoder's window:
// ICSC takes no pointer inside a record, issue 14); BitReader is the software callers' form.
PTP_HOT uint64_t peek_bits(const uint64_t* w, uint64_t pos, int n) {  // 1 <= n <= 57, without moving
  const uint64_t i = pos >> 6;
  const int s = int(pos & 63);
  uint64_t v = w[i] >> s;
  if (s + n > 64) v |= w[i + 1] << (64 - s);
  return v & ((uint64_t(1) << n) - 1);
}
PTP_HOT uint64_t read_bits(const uint64_t* w, uint64_t& pos, int n) {  // 1 <= n <= 57
  const uint64_t v = peek_bits(w, pos, n);
  pos += uint64_t(n);
  return v;
}
struct BitReader {
  const uint64_t* w;
  uint64_t pos;
  PTP_HOT uint64_t peek(int n) const { return peek_bits(w, pos, n); }
  PTP_HOT uint64_t read(int n) { return read_bits(w, pos, n); }
};

PTP_HOT int32_t sign_extend(uint64_t v, int n) {
  const uint64_t m = uint64_t(1) << (n - 1);
  return int32_t(int64_t((v ^ m) - m));
}

// The code word i (0 / 10 / 110 / 1110 / 1111 in the low bits of v, the first bit read is bit 0):
// i = b0 + b0 b1 + b0 b1 b2 + b0 b1 b2 b3, AND gates and an adder, no branch (as a chain of
// conditions the compiler made it data-dependent branches, which mispredicted on streams of mixed
// classes: 3.5 ns of the fast model's 43 per triangle, docs/benchmarks.md).
PTP_HOT int code_word(uint64_t v) {
  const int b0 = int(v & 1), b1 = int((v >> 1) & 1), b2 = int((v >> 2) & 1), b3 = int((v >> 3) & 1);
  return b0 + (b0 & b1) + (b0 & b1 & b2) + (b0 & b1 & b2 & b3);
}

// A vertex code as read (after a step's swap bit, or in an attached start): a residual in class
// k, or (k == VCODE_REUSE) vertex j = REUSE_SLOT of the history's triangle `hist`.
struct VCode {
  int k;
  uint32_t hist, j;
  int32_t d[3];
};
// v: the stream's bits from the code on (at least vcode_max_bits of them); returns the bits read.
PTP_HOT int read_vcode(uint64_t v, const StreamFormat& f, VCode& c) {
  const int i = code_word(v);
  const int k = code_word_symbol(f, i);
  c.k = k;
  const int code = code_word_bits(i);
  int bits = code + REUSE_BITS;  // one return at the end (ICSC: "Code after function return")
  if (k == VCODE_REUSE) {
    c.hist = uint32_t((v >> code) & ((1u << HIST_BITS) - 1));
    c.j = REUSE_SLOT;
    for (int q = 0; q < 3; ++q) c.d[q] = 0;
  } else {
    c.hist = 0;
    c.j = 0;
    const int w = f.res_w[k];
    const uint64_t mask = (uint64_t(1) << w) - 1;
    for (int q = 0; q < 3; ++q) {  // the field in a local first: ICSC, finding I11 (docs/hw.md)
      const uint64_t dq = (v >> (code + q * w)) & mask;
      c.d[q] = sign_extend(dq, w);
    }
    bits = code + 3 * w;
  }
  return bits;
}

// The decoder keeps the current triangle as a winding-ordered triple x0, x1, x2 (x2 the newest
// vertex). A step crosses one of the two edges at x2 to the neighbouring triangle, whose winding
// runs the shared edge the other way:
//   swap = 0: across edge (x2 -> x0): the new triangle is (x0, x2, n)
//   swap = 1: across edge (x1 -> x2): the new triangle is (x2, x1, n)
// and n is predicted by the parallelogram over the shared edge, n = a + b - c, with (a, b) the
// vertices the new triangle keeps and c the one that leaves (swap 0: a = x0, b = x2, c = x1;
// swap 1: a = x2, b = x1, c = x0; the new triple is (a, b, n)); the step carries the residual d,
// n = a + b - c + d, exact in integers. On a regular grid the prediction is exact or one grid step
// off, so most residuals take the narrowest class. Standard strips alternate swap 0, 1, 0, 1, ...
struct Step {
  uint32_t swap;
  VCode c;  // the new vertex: a residual (n = a + b - c + d) or a reuse of a history vertex
};

// The triple's indices of a step's a, b (kept, in the new triple's order) and c (leaving).
PTP_HOT int step_keep0(uint32_t swap) { return swap ? 2 : 0; }
PTP_HOT int step_keep1(uint32_t swap) { return swap ? 1 : 2; }
PTP_HOT int step_leaves(uint32_t swap) { return swap ? 0 : 1; }
// One component of the new vertex: a + b - c + d.
PTP_HOT int32_t step_predict(int32_t a, int32_t b, int32_t c, int32_t d) { return a + b - c + d; }

// | swap:1 | code word:1..4 | d.x d.y d.z: res_w[class] bits each, or hist:HIST_BITS (reuse) |
// The step's fields into c; returns its swap bit. (The form the hardware decoder calls: ICSC
// takes no record inside a local record, issue 14 finding I3.)
// On the words w from bit pos (moved past the step): the form the hardware decoder calls on its
// window (ICSC takes no record inside a local record, issue 14 finding I3, nor a pointer in a record).
PTP_HOT uint32_t read_step_code(const uint64_t* w, uint64_t& pos, const StreamFormat& f, VCode& c) {
  const int need = step_bits(f);
  const uint64_t v = peek_bits(w, pos, need);
  const int n = read_vcode(v >> 1, f, c);
  pos += uint64_t(1 + n);
  return uint32_t(v & 1);
}
PTP_HOT uint32_t read_step_code(BitReader& br, const StreamFormat& f, VCode& c) { return read_step_code(br.w, br.pos, f, c); }
PTP_HOT Step read_step(BitReader& br, const StreamFormat& f) {
  Step s;
  s.swap = read_step_code(br.w, br.pos, f, s.c);
  return s;
}

// The decoder's triangle history: the last HIST_TRIS triangles of the chunk, as decoded (the
// triple after each start and step). A ring; k = 0 is the newest. Cleared at every chunk start
// by the software decoders (an encoder never names a triangle of an earlier chunk, so the
// hardware decoder, which sees merged chunks as one packet, need not know where chunks begin).
struct TriHistory {
  int32_t t[HIST_TRIS][3][3] = {};
  uint32_t head = 0;   // where the next triangle goes
  uint64_t count = 0;  // triangles pushed since the last clear
  PTP_HOT void clear() { head = 0; count = 0; }
  PTP_HOT void push(const int32_t* a, const int32_t* b, const int32_t* c) {
    for (int q = 0; q < 3; ++q) {
      t[head][0][q] = a[q];
      t[head][1][q] = b[q];
      t[head][2][q] = c[q];
    }
    head = (head + 1) & uint32_t(HIST_TRIS - 1);
    ++count;
  }
  PTP_HOT uint32_t slot(uint32_t k) const { return (head - 1u - k) & uint32_t(HIST_TRIS - 1); }  // triangle k's entry
  PTP_HOT const int32_t (&at(uint32_t k) const)[3][3] { return t[slot(k)]; }
  // Vertex j of triangle k (j = 3, invalid, reads vertex 2).
  PTP_HOT const int32_t* vertex(uint32_t k, uint32_t j) const { return at(k)[j > 2 ? 2 : j]; }
};

// Component q of the vertex a code gives: the parallelogram over (a, b) with c leaving, or the reuse.
// (No call in a subscript or in another call's arguments, and one return: ICSC, issue 14.)
// On the reused vertex itself (rv: vertex c.j of the history's triangle c.hist, fetched by the
// caller: the hardware decoder's history is register cells, not a TriHistory), and on a TriHistory.
PTP_HOT int32_t code_vertex_v(const VCode& c, const int32_t rv[3], int32_t a, int32_t b, int32_t cc, int q) {
  const int32_t d = c.d[q];
  int32_t v = rv[q];
  if (c.k != VCODE_REUSE) v = step_predict(a, b, cc, d);
  return v;
}
PTP_HOT int32_t code_vertex(const VCode& c, const TriHistory& h, int32_t a, int32_t b, int32_t cc, int q) {
  const uint32_t hs = h.slot(c.hist);
  const uint32_t j = c.j > 2 ? 2 : c.j;
  const int32_t d = c.d[q];
  int32_t v = h.t[hs][j][q];
  if (c.k != VCODE_REUSE) v = step_predict(a, b, cc, d);
  return v;
}

// The fields of a strip start (for the validator and the bit counts).
struct StartFields {
  uint32_t mode = 0;
  uint32_t hist = 0, edge = 0, rot = 0;  // attached starts
  int header_bits = 0, bits = 0;         // the header's bits, and the whole start's
  int vcode = 0;                         // attached: the third vertex's code (class or reuse)
  uint32_t reuse_hist = 0, reuse_j = 0;
};

// Strip header and start triangle x (winding order); returns the number of steps that follow.
//   compact  (mode 0): V1 absolute (3 x n_v, unsigned from base), V2 - V1, V3 - V1 (6 x n_off)
//   long     (mode 1): V1, V2, V3 absolute (9 x n_v)
//   attached (mode 2): | hist:HIST_BITS | edge:2 | rot:2 | class code | d: 3 x res_w[class] |
//     h = the history's triangle `hist` (0 = newest); its edge (p, q) = (h[edge], h[edge+1 mod 3])
//     and o the third; the new triangle across it is (q, p, n), n = q + p - o + d (step_predict),
//     or n a vertex of the history when the code is a reuse (code_vertex);
//     the start triple is that triangle rotated by rot: x[j] = (q, p, n)[(j + rot) mod 3].
//   (mode 3, edge 3 or rot 3: invalid; validate_stream refuses them, the decoders read them as
//   mode 1 / edge 2 / rot 2, never outside their registers.)
// On the words w from bit pos (moved past the start); info gets the start's fields. The form the
// hardware decoder calls on its window (no pointer in a record, no call in another call's
// arguments: ICSC, issue 14).
// The strip start in two parts, for a decoder that fetches the history's entries itself (the
// hardware decoder: its history is register cells, docs/hw.md): read_start_head reads the header
// and, for an attached start, its fields and the third vertex's code (info.hist, info.edge,
// info.rot; c), so the caller can fetch triangle info.hist (ht, vertex by vertex) and, for a reuse,
// vertex c.j of triangle c.hist (rv); read_start_body reads the rest and builds x from them.
// read_strip_start below is the two on a TriHistory.
PTP_HOT uint32_t read_start_head(const uint64_t* w, uint64_t& pos, const StreamFormat& f, VCode& c,
                                 StartFields& info) {
  const uint64_t p0 = pos;
  // long_len and mode are not const: ICSC evaluates a const local from its initializer where an
  // argument expression reads it under a branch, and stops at the call there (finding I11)
  bool long_len = read_bits(w, pos, 1) != 0;
  const uint32_t steps = uint32_t(read_bits(w, pos, long_len ? STRIP_LEN_BITS : STRIP_LEN_SHORT_BITS));
  uint32_t mode = uint32_t(read_bits(w, pos, START_MODE_BITS));
  const int header = int(pos - p0);
  uint32_t k = 0, e = 0, r = 0;
  if (mode == START_ATTACHED) {
    k = uint32_t(read_bits(w, pos, HIST_BITS));
    e = uint32_t(read_bits(w, pos, START_EDGE_BITS));
    r = uint32_t(read_bits(w, pos, START_ROT_BITS));
    const int vneed = vcode_max_bits(f);
    const uint64_t cv = peek_bits(w, pos, vneed);
    const int vbits = read_vcode(cv, f, c);
    pos += uint64_t(vbits);
  } else {  // (no code: the fields the caller fetches by are zero; field by field, ICSC I2)
    c.k = 0;
    c.hist = 0;
    c.j = 0;
    c.d[0] = 0;
    c.d[1] = 0;
    c.d[2] = 0;
  }
  info.mode = mode;
  info.hist = k;
  info.edge = e;
  info.rot = r;
  info.header_bits = header;
  info.bits = int(pos - p0);
  return steps;
}
PTP_HOT void read_start_body(const uint64_t* w, uint64_t& pos, const StreamFormat& f, const VCode& c,
                             const int32_t ht[3][3], const int32_t rv[3], int32_t x[3][3], StartFields& info) {
  const uint64_t p1 = pos;
  int vk = 0;
  uint32_t vj = 0, vh = 0;
  if (info.mode == START_ATTACHED) {
    const uint32_t e = info.edge, r = info.rot;
    const int ec = e > 2 ? 2 : int(e), rc = r > 2 ? 2 : int(r);
    const int ip = ec, iq = ec == 2 ? 0 : ec + 1, io = ec == 0 ? 2 : ec - 1;
    int32_t tri[3][3];
    for (int q = 0; q < 3; ++q) {
      const int32_t vq = ht[iq][q], vp = ht[ip][q], vo = ht[io][q];
      tri[0][q] = vq;
      tri[1][q] = vp;
      tri[2][q] = code_vertex_v(c, rv, vq, vp, vo, q);
    }
    vk = c.k;
    vj = c.j;
    vh = c.hist;
    for (int j = 0; j < 3; ++j) {
      const int src = (j + rc) % 3;
      for (int q = 0; q < 3; ++q) x[j][q] = tri[src][q];
    }
  } else {
    const bool long_start = info.mode != START_COMPACT;
    for (int q = 0; q < 3; ++q) x[0][q] = f.base[q] + int32_t(read_bits(w, pos, f.n_v));
    for (int j = 1; j < 3; ++j)
      for (int q = 0; q < 3; ++q) {
        const uint64_t a = read_bits(w, pos, long_start ? f.n_v : f.n_off);
        const int32_t off = sign_extend(a, f.n_off);
        x[j][q] = long_start ? f.base[q] + int32_t(a) : x[0][q] + off;
      }
  }
  info.vcode = vk;
  info.reuse_j = vj;
  info.reuse_hist = vh;
  info.bits += int(pos - p1);
}
PTP_HOT uint32_t read_strip_start(const uint64_t* w, uint64_t& pos, const StreamFormat& f, const TriHistory& hist,
                                  int32_t x[3][3], StartFields& info) {
  VCode c;
  const uint32_t steps = read_start_head(w, pos, f, c, info);
  int32_t ht[3][3], rv[3];
  const uint32_t hs = hist.slot(info.hist), rs = hist.slot(c.hist), rj = c.j > 2 ? 2 : c.j;
  for (int j = 0; j < 3; ++j)
    for (int q = 0; q < 3; ++q) ht[j][q] = hist.t[hs][j][q];
  for (int q = 0; q < 3; ++q) rv[q] = hist.t[rs][rj][q];
  read_start_body(w, pos, f, c, ht, rv, x, info);
  return steps;
}
PTP_HOT uint32_t read_strip_start(BitReader& br, const StreamFormat& f, const TriHistory& hist, int32_t x[3][3],
                                  StartFields* info = nullptr) {
  StartFields sf;
  const uint32_t steps = read_strip_start(br.w, br.pos, f, hist, x, sf);
  if (info) *info = sf;
  return steps;
}

// The swap rule on a three-slot register file: slot[0..2] name the registers holding x0, x1, x2.
// After a step the triple is (x0, x2, n) (swap 0) or (x2, x1, n) (swap 1); the new vertex n goes
// into the register of the vertex that leaves (x1, or x0). Updates slot[] and returns the register
// for n. (Read the prediction's three vertices before the call, first: c's register is the one
// n overwrites.)
// The three slots by reference (the hardware decoder's form: ICSC, issue 14), and on an array.
PTP_HOT int step_slots(uint32_t swap, int& s0, int& s1, int& s2) {
  const int fresh = swap ? s0 : s1;
  const int n0 = swap ? s2 : s0;
  const int n1 = swap ? s1 : s2;
  s0 = n0;
  s1 = n1;
  s2 = fresh;
  return fresh;
}
PTP_HOT int step_slots(uint32_t swap, int slot[3]) {  // (its own body: the splitter's form, translated as it was)
  const int fresh = swap ? slot[0] : slot[1];
  const int n0 = swap ? slot[2] : slot[0];
  const int n1 = swap ? slot[1] : slot[2];
  slot[0] = n0;
  slot[1] = n1;
  slot[2] = fresh;
  return fresh;
}

}  // namespace ptp::dp

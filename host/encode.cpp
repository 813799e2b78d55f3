#include "host/encode.hpp"

#include "host/encode_history.hpp"
#include "host/parallel.hpp"
#include "host/uts.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <sstream>
#include <thread>
#include <unordered_map>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include <glm/geometric.hpp>

#include "models/util/atomic_file.hpp"
#include "models/util/error.hpp"

namespace ptp::host {

GridMesh quantize_mesh(const Mesh& mesh, double delta_l) {
  if (!(delta_l > 0.0) || !std::isfinite(delta_l)) throw Error("grid step delta_l must be positive");
  GridMesh gm;
  const Bounds b = bounds(mesh);
  gm.xf.origin = b.centre();
  gm.xf.delta_l = delta_l;
  const std::size_t nv = mesh.positions.size();
  gm.v.resize(nv);
  // Both cores round and measure (each vertex its own error); the sum of squares is then taken in
  // vertex order, so the rms is the same whatever the cores.
  UninitVector<double> err(nv);  // (every entry written below before it is read)
  const unsigned slices = slice_count(nv, 0);
  std::vector<double> slice_max(slices, 0.0), slice_radius(slices, 0.0);
  std::vector<std::size_t> slice_bad(slices, nv);  // the first vertex that does not fit
  parallel_slices(nv, slices, [&](unsigned s, std::size_t lo, std::size_t hi) {
    double max_err = 0.0, radius = 0.0;
    for (std::size_t i = lo; i < hi; ++i) {
      const glm::dvec3 q = (mesh.positions[i] - gm.xf.origin) / delta_l;
      for (int c = 0; c < 3; ++c) {
        const double r = std::nearbyint(q[c]);
        if (!(std::fabs(r) <= dp::VERTEX_MAX)) {
          slice_bad[s] = i;
          return;
        }
        gm.v[i][c] = int32_t(r);
      }
      const glm::dvec3 w = grid_to_world(gm.xf, gm.v[i].data());
      const double e = glm::length(w - mesh.positions[i]);
      err[i] = e;
      max_err = std::max(max_err, e);
      const glm::dvec3 r = w - gm.xf.origin;
      radius = std::max(radius, glm::dot(r, r));  // squared: one square root per slice
    }
    slice_max[s] = max_err;
    slice_radius[s] = std::sqrt(radius);  // sqrt is monotone: the same as the largest length
  });
  for (unsigned s = 0; s < slices; ++s)
    if (slice_bad[s] < nv) {
      const glm::dvec3 q = (mesh.positions[slice_bad[s]] - gm.xf.origin) / delta_l;
      int c = 0;
      while (c < 2 && std::fabs(std::nearbyint(q[c])) <= dp::VERTEX_MAX) ++c;
      std::ostringstream m;
      m << "the object does not fit the " << dp::VERTEX_BITS << "-bit vertex format at grid step "
        << delta_l << " (needs " << std::ceil(std::log2(std::fabs(q[c]) + 1)) + 1
        << " bits); raise D_min or lower M";
      throw Error(m.str());
    }
  double max_err = 0.0, sum_sq = 0.0, radius = 0.0;
  for (unsigned s = 0; s < slices; ++s) {
    max_err = std::max(max_err, slice_max[s]);
    radius = std::max(radius, slice_radius[s]);
  }
  for (std::size_t i = 0; i < nv; ++i) sum_sq += err[i] * err[i];
  gm.quant_max_error = max_err;
  gm.quant_rms_error = mesh.positions.empty() ? 0.0 : std::sqrt(sum_sq / double(nv));
  gm.radius = radius;
  gm.tri = mesh.triangles;
  return gm;
}

namespace {
constexpr uint32_t NONE = UINT32_MAX;

struct BitWriter {
  std::vector<uint64_t>& w;
  uint64_t pos = 0;
  void put(uint64_t v, int n) {  // n <= 64, v < 2^n
    if (n == 0) return;
    const uint64_t i = pos >> 6;
    const int s = int(pos & 63);
    if (i + 1 >= w.size()) w.resize(std::max<std::size_t>(2 * w.size(), i + 2), 0);
    w[i] |= v << s;
    if (s + n > 64) w[i + 1] |= v >> (64 - s);
    pos += uint64_t(n);
  }
};

bool fits(int64_t d, int n) { return d >= -(int64_t(1) << (n - 1)) && d < (int64_t(1) << (n - 1)); }
uint64_t twos(int64_t d, int n) { return uint64_t(d) & ((uint64_t(1) << n) - 1); }
// A step's residual (decoder.hpp): n less the parallelogram a + b - c; returns the width it needs,
// the fewest two's-complement bits that hold every component (d ^ (d >> 63) has the bits of d's
// magnitude less its sign; at most 62).
// Inlined: out of line it was 8.6 % of a re-evaluated frame, mostly the call around three subtractions.
inline __attribute__((always_inline)) int residual(const int32_t* a, const int32_t* b, const int32_t* c, const int32_t* n, int64_t d[3]) {
  uint64_t mag = 0;
#pragma GCC unroll 3
  for (int q = 0; q < 3; ++q) {
    d[q] = int64_t(n[q]) - (int64_t(a[q]) + b[q] - c[q]);
    mag |= uint64_t(d[q] ^ (d[q] >> 63));
  }
  return mag ? std::min(62, 65 - __builtin_clzll(mag)) : 1;
}

// Whether the decoder's history still holds the vertex last pushed (as a triangle's third vertex)
// by push number `pushed` (0: never), now that `serial` pushes were made, `chunk_serial` of them
// before this chunk (whose history starts empty): the test of a reuse step, for the encoder's own
// history (Emit) and for the plan's (plan_histogram, encode's walk, encode_planned), which count
// pushes alike.
inline bool in_chunk_history(uint32_t pushed, uint32_t chunk_serial, uint32_t serial) {
  return pushed > chunk_serial && serial - pushed < uint32_t(dp::HIST_TRIS);  // (pushed > 0 follows)
}

// plan_histogram's count of one strip step: its residual width rw (the last class: rw past
// N_RES_MAX) and, beside it, whether the plan's history (seen: each vertex's last push as a third
// vertex; chunk_serial, serial as in in_chunk_history) still holds its new vertex n, which it pushes.
inline void count_plan_step(uint64_t* hist, uint64_t* reusable, int rw, uint32_t* seen, uint32_t n, uint32_t chunk_serial,
                            uint32_t& serial) {
  const int hw = std::min(rw, dp::N_RES_MAX + 1);
  ++hist[hw];
  if (in_chunk_history(seen[n], chunk_serial, serial)) ++reusable[hw];
  seen[n] = ++serial;
}

// The generalized-strip walk (decoder.hpp): from the triple (x0, x1, x2), swap 0 crosses edge
// (x2 -> x0), swap 1 crosses (x1 -> x2).
struct Walker {
  const Triangles& T;
  const uint32_t* nbr;  // 3 per triangle (triangle_neighbours)
  // Neighbour of triangle t across its directed edge (a -> b), and that neighbour's third vertex.
  uint32_t across(uint32_t t, uint32_t a, uint32_t b) const {
    for (int k = 0; k < 3; ++k)
      if (T[t][k] == a && T[t][(k + 1) % 3] == b) return nbr[3 * t + k];
    return NONE;
  }
  uint32_t third(uint32_t t, uint32_t a, uint32_t b) const {
    for (uint32_t v : T[t])
      if (v != a && v != b) return v;
    return T[t][0];
  }
};

// The class of a residual of width w in format f: the one of fewest bits that holds it (the widths
// need not rise; RES_CLASSES when none holds it).
int class_of(const dp::StreamFormat& f, int w) {
  int best = dp::RES_CLASSES;
  for (int k = 0; k < dp::RES_CLASSES; ++k)
    if (f.res_w[k] >= w && (best == dp::RES_CLASSES || dp::vcode_bits(f, k) < dp::vcode_bits(f, best))) best = k;
  return best;
}
// What a step needs of the stream format, computed once per stream instead of per step: the class
// of each residual width (class_of), and per symbol (the four classes, then the reuse) its code's
// bits, its code word as the decoder reads it (dp::read_vcode: 0, 10, 110, 1110, 1111 LSB first;
// which word is which symbol is the format's reuse_code) and that word's length.
struct VcodeTable {
  static_assert(1 + 4 + 3 * dp::N_RES_MAX <= 64 && 1 + 4 + dp::REUSE_BITS <= 64, "a step is one BitWriter::put");
  int8_t cls[64];
  int res_bits[dp::RES_CLASSES + 1];  // the code bits of class k; [RES_CLASSES]: none fits
  int bits[dp::CODE_WORDS], word_len[dp::CODE_WORDS], res_w[dp::RES_CLASSES];
  uint64_t word[dp::CODE_WORDS];
  explicit VcodeTable(const dp::StreamFormat& f) {
    for (int w = 0; w < 64; ++w) cls[w] = int8_t(class_of(f, w));
    for (int k = 0; k < dp::RES_CLASSES; ++k) res_bits[k] = dp::vcode_bits(f, k), res_w[k] = f.res_w[k];
    res_bits[dp::RES_CLASSES] = 1 << 20;
    for (int k = 0; k < dp::CODE_WORDS; ++k) {
      const int wd = dp::symbol_code_word(f, k);
      bits[k] = dp::vcode_bits(f, k);
      word_len[k] = dp::code_word_bits(wd);
      word[k] = (uint64_t(1) << (wd < 4 ? wd : 4)) - 1;
    }
  }
  // The vertex code of class k and residual d, or the reuse's word and the history triangle h
  // (its slot is always dp::REUSE_SLOT); after lead_bits bits `lead` (a step's swap bit), in one
  // write (at most 1 + 4 + 3 x 15 bits).
  void put(BitWriter& bw, int k, const int64_t d[3], uint32_t h, uint64_t lead = 0, int lead_bits = 0) const {
    const int code = word_len[k] + lead_bits;
    uint64_t v = word[k] << lead_bits | lead;
    if (k == dp::VCODE_REUSE) {
      v |= uint64_t(h) << code;
    } else {
      const int rw = res_w[k];
#pragma GCC unroll 3
      for (int q = 0; q < 3; ++q) v |= twos(d[q], rw) << (code + q * rw);
    }
    bw.put(v, bits[k] + lead_bits);
  }
};

// Everything the encoder writes for one strip before it knows whether the strip continues: the
// start and the steps go to a strip buffer, and the header (whose length field's width depends on
// the steps) and the buffer go to the stream when the strip ends. It mirrors the decoder's
// triangle history (dp::TriHistory) as vertex numbers, to attach a start to a recent triangle.
struct Emit {
  const GridMesh& gm;
  const dp::StreamFormat& f;
  BitWriter bw;
  EncodedStream& es;
  VcodeTable vt{f};
  uint64_t chunk_tris = 0, chunk_strips = 0, chunk_bit = 0;
  uint32_t steps = 0, mode = 0;
  std::vector<uint64_t> body_words = std::vector<uint64_t>(64, 0);
  BitWriter body{body_words};
  uint32_t hist[dp::HIST_TRIS][3] = {};
  uint32_t hist_head = 0;
  uint64_t hist_count = 0;  // triangles of this chunk so far
  // Where each vertex was last pushed as a triangle's third vertex (the one a reuse can name):
  // serial << 2 | slot, 0 = never; serial counts every push of this writer, chunk_serial is the
  // last before the current chunk.
  std::vector<uint32_t> seen = std::vector<uint32_t>(gm.v.size(), 0);
  uint32_t serial = 0, chunk_serial = 0;
  HistoryIndex index{gm.v};  // hist by edge, for the attached starts
  std::vector<HistoryIndex::Candidate> cand = std::vector<HistoryIndex::Candidate>(HistoryIndex::MAX_CANDIDATES);
  const int32_t* P(uint32_t v) const { return gm.v[v].data(); }
  void push(uint32_t a, uint32_t b, uint32_t c) {
    hist[hist_head][0] = a;
    hist[hist_head][1] = b;
    hist[hist_head][2] = c;
    hist_head = (hist_head + 1) & uint32_t(dp::HIST_TRIS - 1);
    ++hist_count;
    ++serial;
    (void)a;
    (void)b;
    seen[c] = serial << 2 | dp::REUSE_SLOT;  // a reuse names a triangle's third vertex only
  }
  // Whether a step to vertex v could reuse it from this chunk's history (reusable's test).
  bool in_history(uint32_t v) const { return in_chunk_history(seen[v] >> 2, chunk_serial, serial); }
  // The newest history triangle and slot holding vertex v, if it is in this chunk's history.
  bool reusable(uint32_t v, uint32_t& k, uint32_t& j) const {
    if (!in_history(v)) return false;
    k = serial - (seen[v] >> 2);
    j = seen[v] & 3u;
    return true;
  }

  // The candidates of the last start (the index's, or those it was given), for StartTraces.
  const HistoryIndex::Candidate* last_cand = nullptr;
  int last_nc = 0;
  // given, n_given: the candidates the index would find for this start (recorded: StartTraces), or
  // n_given < 0 to ask the index.
  void start(uint32_t a, uint32_t b, uint32_t c, const HistoryIndex::Candidate* given = nullptr, int n_given = -1) {
    steps = 0;
    // Attached: the newest history triangle with an edge the start runs the other way, with the
    // narrowest residual of the vertex across (the index gives every such triangle, edge and
    // rotation in the order of a scan of the history, newest first; a scan stopped after the first
    // triangle giving class 0).
    const uint32_t x[3] = {a, b, c};
    int nc = n_given;
    const HistoryIndex::Candidate* cd = given;
    if (n_given < 0) {  // (the index is synced lazily: a start given its candidates leaves it behind)
      index.sync(hist, hist_head, hist_count);
      nc = index.find(x, hist, hist_head, cand.data());
      cd = cand.data();
    }
    last_cand = cd;
    last_nc = nc;
    int best = -1, best_cls = dp::RES_CLASSES, best_bits = 1 << 20;
    int64_t best_d[3] = {0, 0, 0};
    for (int i = 0; i < nc; ++i) {
      const HistoryIndex::Candidate& h = cd[i];
      if (best_cls == 0 && h.k != cd[best].k) break;
      int64_t d[3];
      const int k_cls = vt.cls[residual(P(h.a), P(h.b), P(h.o), P(x[(h.j + 2) % 3]), d)];
      const int bits = vt.res_bits[k_cls];
      if (bits >= best_bits) continue;
      best_bits = bits;
      best_cls = k_cls;
      best = i;
      for (int q = 0; q < 3; ++q) best_d[q] = d[q];
    }
    const int best_k = best >= 0 ? int(cd[best].k) : -1;
    bool compact = true;
    for (int q = 0; q < 3; ++q)
      compact = compact && fits(int64_t(P(b)[q]) - P(a)[q], f.n_off) && fits(int64_t(P(c)[q]) - P(a)[q], f.n_off);
    const int plain_bits = compact ? dp::start_bits_compact(f) : dp::start_bits_long(f);
    uint32_t rk = 0, rj = 0;
    if (best_k >= 0 && reusable(x[(cd[best].j + 2) % 3], rk, rj) &&
        vt.bits[dp::VCODE_REUSE] < best_bits) {
      best_cls = dp::VCODE_REUSE;
      best_bits = vt.bits[dp::VCODE_REUSE];
    }
    if (best_k >= 0 && best_bits < (1 << 20) && dp::start_bits_attached(f, best_cls) < plain_bits) {
      mode = dp::START_ATTACHED;
      body.put(uint64_t(best_k), dp::HIST_BITS);
      body.put(cd[best].e, dp::START_EDGE_BITS);
      body.put(cd[best].r, dp::START_ROT_BITS);
      vt.put(body, best_cls, best_d, rk);
      ++es.stats.attached_starts;
    } else {
      mode = compact ? dp::START_COMPACT : dp::START_LONG;
      for (int q = 0; q < 3; ++q) body.put(uint64_t(int64_t(P(a)[q]) - f.base[q]), f.n_v);
      for (uint32_t v : {b, c})
        for (int q = 0; q < 3; ++q) {
          if (compact) body.put(twos(int64_t(P(v)[q]) - P(a)[q], f.n_off), f.n_off);
          else body.put(uint64_t(int64_t(P(v)[q]) - f.base[q]), f.n_v);
        }
      if (!compact) ++es.stats.long_starts;
    }
    push(a, b, c);
    ++es.stats.strips;
    ++es.stats.triangles;
    ++chunk_strips;
    ++chunk_tris;
  }
  // Tries to append a step to the new triangle (a, b, n), c the vertex that leaves; false if the
  // residual fits no class (or the strip is full).
  // pre_d, pre_w: the step's residual and its width when the caller has them already.
  // Inlined into its callers (out of line, its prologue and epilogue were 14 % of its instructions).
  __attribute__((always_inline)) bool step(uint32_t swap, uint32_t a, uint32_t b, uint32_t c, uint32_t n,
                                           const int64_t* pre_d = nullptr, int pre_w = 0) {
    if (steps == dp::STRIP_MAX_STEPS) { ++es.stats.restarts_length; return false; }
    int64_t own[3];
    const int64_t* d = pre_d ? pre_d : own;
    int k = vt.cls[pre_d ? pre_w : residual(P(a), P(b), P(c), P(n), own)];
    uint32_t rk = 0, rj = 0;
    const bool reuse = reusable(n, rk, rj) && vt.bits[dp::VCODE_REUSE] < vt.res_bits[k];
    if (reuse) k = dp::VCODE_REUSE;
    else if (k == dp::RES_CLASSES) { ++es.stats.restarts_offset; return false; }
    vt.put(body, k, d, rk, swap, 1);
    push(a, b, n);
    if (reuse) ++es.stats.reuse_steps;
    else ++es.stats.class_steps[k];
    ++steps;
    ++es.stats.steps;
    ++es.stats.triangles;
    ++chunk_tris;
    return true;
  }
  void end_strip() {
    const bool long_len = steps >= (1u << dp::STRIP_LEN_SHORT_BITS);
    bw.put(long_len ? 1 : 0, 1);
    bw.put(steps, long_len ? dp::STRIP_LEN_BITS : dp::STRIP_LEN_SHORT_BITS);
    bw.put(mode, dp::START_MODE_BITS);
    for (uint64_t i = 0; i < body.pos; i += 64) {
      const int n = int(std::min<uint64_t>(64, body.pos - i));
      const uint64_t v = body_words[i >> 6];
      bw.put(n == 64 ? v : v & ((uint64_t(1) << n) - 1), n);
    }
    std::fill(body_words.begin(), body_words.begin() + std::ptrdiff_t(std::min<uint64_t>(body_words.size(), (body.pos >> 6) + 2)), 0);
    body.pos = 0;
  }
  // Takes out everything written from payload bit `bit` on (a whole chunk: its history is gone).
  void rewind(uint64_t bit) {
    const uint64_t w0 = bit >> 6, w1 = std::min<uint64_t>(bw.w.size(), (bw.pos >> 6) + 1);
    if (w0 < w1) {
      bw.w[w0] &= (uint64_t(1) << (bit & 63)) - 1;
      std::fill(bw.w.begin() + std::ptrdiff_t(w0 + 1), bw.w.begin() + std::ptrdiff_t(w1), 0);
    }
    bw.pos = chunk_bit = bit;
  }
  void close_chunk() {
    if (chunk_strips) es.chunks.push_back({chunk_bit, chunk_strips, chunk_tris});
    chunk_bit = bw.pos;
    chunk_strips = 0;
    chunk_tris = 0;
    hist_count = 0;
    hist_head = 0;
    index.clear();
    chunk_serial = serial;
  }
};

// The stream's coordinate base and widths: the grid bounds of every vertex.
dp::StreamFormat stream_format(const GridMesh& gm, int n_off) {
  dp::StreamFormat f;
  f.n_off = n_off;
  int32_t lo[3] = {0, 0, 0}, hi[3] = {0, 0, 0};
  if (!gm.v.empty()) {  // (in six scalars the compiler keeps them in registers: 4x fewer instructions)
    int32_t l0 = gm.v[0][0], l1 = gm.v[0][1], l2 = gm.v[0][2], h0 = l0, h1 = l1, h2 = l2;
    for (const auto& v : gm.v) {
      l0 = std::min(l0, v[0]);
      l1 = std::min(l1, v[1]);
      l2 = std::min(l2, v[2]);
      h0 = std::max(h0, v[0]);
      h1 = std::max(h1, v[1]);
      h2 = std::max(h2, v[2]);
    }
    lo[0] = l0, lo[1] = l1, lo[2] = l2, hi[0] = h0, hi[1] = h1, hi[2] = h2;
  }
  int64_t span = 0;
  for (int q = 0; q < 3; ++q) {
    f.base[q] = lo[q];
    span = std::max<int64_t>(span, int64_t(hi[q]) - lo[q]);
  }
  f.n_v = 1;
  while ((int64_t(1) << f.n_v) <= span) ++f.n_v;
  if (f.n_v > dp::N_V_MAX) throw Error("object too large for the stream's coordinate field");
  return f;
}
}  // namespace

void choose_residual_widths(const uint64_t hist[dp::N_RES_MAX + 2], dp::StreamFormat& f) {
  const uint64_t none[dp::N_RES_MAX + 2] = {};
  choose_residual_widths(hist, none, f);
}

void choose_residual_widths(const uint64_t hist[dp::N_RES_MAX + 2], const uint64_t reusable[dp::N_RES_MAX + 2],
                            dp::StreamFormat& f) {
  int top = 1;  // the widest residual (wider ones than N_RES_MAX restart their strips)
  for (int w = 1; w <= dp::N_RES_MAX; ++w)
    if (hist[w]) top = w;
  // The widths (each 1..top, one of them top) and the reuse's code word of least total step bits:
  // a step takes the class of fewest bits that holds its residual, or the reuse when it can and
  // that is shorter. Ties keep the first found: the reuse at 1111 (today's layout), wider widths.
  constexpr int INF = 1 << 20;
  double best = -1.0;
  int pick[dp::RES_CLASSES] = {top, top, top, top}, pick_reuse = dp::CODE_WORDS - 1;
  dp::StreamFormat c = f;
  for (int p = dp::CODE_WORDS - 1; p >= 0; --p) {
    c.reuse_code = p;
    const int reuse_bits = dp::vcode_bits(c, dp::VCODE_REUSE);
    for (int w0 = top; w0 >= 1; --w0)
      for (int w1 = top; w1 >= 1; --w1)
        for (int w2 = top; w2 >= 1; --w2)
          for (int w3 = top; w3 >= 1; --w3) {
            if (w0 != top && w1 != top && w2 != top && w3 != top) continue;
            c.res_w[0] = w0;
            c.res_w[1] = w1;
            c.res_w[2] = w2;
            c.res_w[3] = w3;
            int cheapest[dp::N_RES_MAX + 2];  // the fewest code bits of a class of width >= w
            for (int w = 1; w <= top + 1; ++w) cheapest[w] = INF;
            for (int k = 0; k < dp::RES_CLASSES; ++k)
              if (dp::vcode_bits(c, k) < cheapest[c.res_w[k]]) cheapest[c.res_w[k]] = dp::vcode_bits(c, k);
            for (int w = top - 1; w >= 1; --w)
              if (cheapest[w + 1] < cheapest[w]) cheapest[w] = cheapest[w + 1];
            double bits = 0.0;
            for (int w = 1; w <= top; ++w) {
              if (!hist[w]) continue;
              const uint64_t r = reusable[w] < hist[w] ? reusable[w] : hist[w];
              bits += double(hist[w] - r) * double(cheapest[w]) + double(r) * double(std::min(cheapest[w], reuse_bits));
            }
            if (best < 0.0 || bits < best) {
              best = bits;
              for (int k = 0; k < dp::RES_CLASSES; ++k) pick[k] = c.res_w[k];
              pick_reuse = p;
            }
          }
  }
  for (int k = 0; k < dp::RES_CLASSES; ++k) f.res_w[k] = pick[k];
  f.reuse_code = pick_reuse;
}

dp::StreamFormat plan_format(const GridMesh& gm, const StripPlan& plan, int n_off) {
  dp::StreamFormat f = stream_format(gm, n_off);
  const PlanHistogram h = plan_histogram(gm, plan);
  choose_residual_widths(h.hist, h.reusable, f);
  return f;
}

namespace {
struct BoundsAcc;
const char* walk_plan_chunk(const GridMesh& gm, const StripPlan& plan, std::size_t i, std::size_t end, std::size_t k,
                            PlanHistogram* hist, uint32_t* seen, uint32_t& serial, BoundsAcc* acc,
                            const FaceNormals* face_normals);
}  // namespace

PlanHistogram plan_histogram(const GridMesh& gm, const StripPlan& plan) {
  // Histogram of the residual widths of every step of the plan (the triple evolves the same
  // whether a step is sent or restarts its strip, so this bounds what encode_planned sends), and
  // beside it that of the steps whose new vertex the decoder's history will still hold (the
  // encoder's Emit::reusable, by vertex number: the triangles pushed are the plan's triples), since
  // a reuse step sends no residual. Each chunk's walk starts afresh: runs of whole chunks, one per core.
  const std::size_t nops = plan.ops.size(), nc = plan.chunk_end.size();
  if ((nc ? plan.chunk_end.back() : 0) != nops) throw Error("strip plan: ops past the last chunk");
  const unsigned slices = slice_count(nops, 0, 1u << 16);
  std::vector<std::size_t> cut(slices + 1, nc);  // chunk numbers
  cut[0] = 0;
  for (unsigned s = 1; s < slices; ++s) {
    const auto it = std::lower_bound(plan.chunk_end.begin(), plan.chunk_end.end(), nops * s / slices);
    cut[s] = std::max(cut[s - 1], std::min(nc, std::size_t(it - plan.chunk_end.begin()) + 1));
  }
  std::vector<PlanHistogram> part(slices);
  std::vector<const char*> err(slices, nullptr);
  const std::size_t nv = gm.v.size();
  parallel_slices(slices, slices, [&](unsigned s, std::size_t, std::size_t) {
    std::vector<uint32_t> seen(nv, 0);  // the serial of the last triangle pushed holding the vertex
    uint32_t serial = 0;
    for (std::size_t c = cut[s]; c < cut[s + 1] && !err[s]; ++c)
      err[s] = walk_plan_chunk(gm, plan, c ? plan.chunk_end[c - 1] : 0, plan.chunk_end[c], 0, &part[s], seen.data(),
                               serial, nullptr, nullptr);
  });
  for (const char* e : err)
    if (e) throw Error(e);
  PlanHistogram h;
  for (const PlanHistogram& p : part) h += p;
  return h;
}

void append_stream(EncodedStream& a, const EncodedStream& b) {
  const uint64_t shift = a.stats.bits;
  const uint64_t total = shift + b.stats.bits;
  a.words.resize(((total + 63) >> 6) + 1, 0);
  for (uint64_t i = 0; i < b.stats.bits; i += 64) {
    const int n = int(std::min<uint64_t>(64, b.stats.bits - i));
    const uint64_t v = b.words[i >> 6] & (n == 64 ? ~uint64_t(0) : ((uint64_t(1) << n) - 1));
    const uint64_t p = shift + i;
    const int s = int(p & 63);
    a.words[p >> 6] |= v << s;
    if (s + n > 64) a.words[(p >> 6) + 1] |= v >> (64 - s);
  }
  for (dp::ChunkEntry c : b.chunks) {
    c.bit += shift;
    a.chunks.push_back(c);
  }
  a.bounds.insert(a.bounds.end(), b.bounds.begin(), b.bounds.end());
  a.stats.strips += b.stats.strips;
  a.stats.triangles += b.stats.triangles;
  a.stats.steps += b.stats.steps;
  a.stats.long_starts += b.stats.long_starts;
  a.stats.attached_starts += b.stats.attached_starts;
  a.stats.restarts_offset += b.stats.restarts_offset;
  a.stats.restarts_length += b.stats.restarts_length;
  for (int k = 0; k < dp::RES_CLASSES; ++k) a.stats.class_steps[k] += b.stats.class_steps[k];
  a.stats.reuse_steps += b.stats.reuse_steps;
  a.stats.bits = total;
  for (int r = 0; r < 2; ++r) {
    a.dropped.chunks[r] += b.dropped.chunks[r];
    a.dropped.triangles[r] += b.dropped.triangles[r];
  }
  a.dropped.rewound += b.dropped.rewound;
  a.dropped.walked_sent += b.dropped.walked_sent;
}

std::size_t StartTraces::bytes() const {
  std::size_t b = chunk.size() * sizeof(ChunkStarts);
  for (const ChunkStarts& c : chunk)
    b += (c.op.size() + c.cand_end.size()) * 4 + c.cand.size() * sizeof(HistoryIndex::Candidate);
  return b;
}

namespace {
EncodedStream encode_chunks(const GridMesh& gm, const StripPlan& plan, const dp::StreamFormat& fmt,
                            const std::vector<char>* skip, std::size_t chunk_begin, std::size_t chunk_end,
                            const FaceNormals* face_normals, const SplitChildren* children, PlanHistogram* plan_hist,
                            const ChunkFilter* filter, const StartTraces* starts, StartTraces* record);
}  // namespace

EncodedStream encode_plan(const GridMesh& gm, const StripPlan& plan, const dp::StreamFormat& fmt,
                          const std::vector<char>* skip, unsigned threads, const FaceNormals* face_normals,
                          const SplitChildren* children, PlanHistogram* plan_hist, const ChunkFilter* filter,
                          const StartTraces* starts, StartTraces* record) {
  const std::size_t nc = plan.chunk_end.size();
  const std::size_t half_tris = nc ? plan.chunk_tri_end[nc - 1] / 2 : 0;
  const std::size_t mid = std::size_t(std::lower_bound(plan.chunk_tri_end.begin(), plan.chunk_tri_end.end(), half_tris) -
                                      plan.chunk_tri_end.begin());
  if (starts && starts->chunk.size() != nc) starts = nullptr;
  if (record && (skip || children || filter)) record = nullptr;
  if (record) record->chunk.assign(nc, ChunkStarts{});
  if (threads <= 1 || mid == 0 || mid >= nc)
    return encode_chunks(gm, plan, fmt, skip, 0, nc, face_normals, children, plan_hist, filter, starts, record);
  EncodedStream second;
  PlanHistogram second_hist;
  std::exception_ptr err;
  std::thread worker([&] {
    try {
      second = encode_chunks(gm, plan, fmt, skip, mid, nc, face_normals, children, plan_hist ? &second_hist : nullptr,
                             filter, starts, record);
    } catch (...) {
      err = std::current_exception();
    }
  });
  EncodedStream es;
  try {
    es = encode_chunks(gm, plan, fmt, skip, 0, mid, face_normals, children, plan_hist, filter, starts, record);
  } catch (...) {
    worker.join();
    throw;
  }
  worker.join();
  if (err) std::rethrow_exception(err);
  append_stream(es, second);
  if (plan_hist) *plan_hist += second_hist;
  return es;
}

PlanHistogram& PlanHistogram::operator+=(const PlanHistogram& o) {
  for (int w = 0; w < dp::N_RES_MAX + 2; ++w) {
    hist[w] += o.hist[w];
    reusable[w] += o.reusable[w];
  }
  return *this;
}

EncodedStream encode_plan_guessed(const GridMesh& gm, const StripPlan& plan, int n_off, const dp::StreamFormat& guess,
                                  const std::vector<char>* skip, unsigned threads,
                                  const FaceNormals* face_normals, const SplitChildren* children,
                                  bool* reencoded, const ChunkFilter* filter, const StartTraces* starts) {
  dp::StreamFormat f = stream_format(gm, n_off);  // base and n_v: plan_format's
  dp::StreamFormat g = f;
  for (int k = 0; k < dp::RES_CLASSES; ++k) g.res_w[k] = guess.res_w[k];
  g.reuse_code = guess.reuse_code;
  if (!dp::residual_widths_valid(g)) g = f;  // (a default guess: encoded again below)
  PlanHistogram h;
  EncodedStream es = encode_plan(gm, plan, g, skip, threads, face_normals, children, &h, filter, starts);
  choose_residual_widths(h.hist, h.reusable, f);
  const bool same = f.reuse_code == g.reuse_code && std::equal(f.res_w, f.res_w + dp::RES_CLASSES, g.res_w);
  if (reencoded) *reencoded = !same;
  if (!same) es = encode_plan(gm, plan, f, skip, threads, face_normals, children, nullptr, filter, starts);
  return es;
}

EncodedStream encode(const GridMesh& gm, int n_off) {
  EncodeOptions o;
  o.n_off = n_off;
  return encode(gm, o);
}

namespace {
// (Every product and difference here is exact for grid coordinates below 2^24, so the normal of a
// triangle is the same whichever of its vertices comes first.)
// Inlined: out of line it was 4.9 % of a re-evaluated frame's instructions, one call per triangle.
inline __attribute__((always_inline)) glm::dvec3 face_cross(const int32_t* a, const int32_t* b, const int32_t* c) {
  const glm::dvec3 u(double(b[0]) - a[0], double(b[1]) - a[1], double(b[2]) - a[2]);
  const glm::dvec3 v(double(c[0]) - a[0], double(c[1]) - a[1], double(c[2]) - a[2]);
  return glm::cross(u, v);
}
glm::dvec3 unit_of(const glm::dvec3& n) {
  const double l = std::sqrt((n.x * n.x + n.y * n.y) + n.z * n.z);  // glm::length
  return l > 0.0 ? glm::dvec3(n.x / l, n.y / l, n.z / l) : glm::dvec3(0.0);
}
// unit_of for n vectors in place: the same operations (IEEE square root and division are exact
// roundings), two at a time where SSE2 is there — the chunk cones' normals were the encoder's
// largest single cost per moving frame.
void units_of(glm::dvec3* v, std::size_t n) {
  std::size_t i = 0;
#if defined(__SSE2__)
  const __m128d zero = _mm_setzero_pd();
  for (; i + 2 <= n; i += 2) {
    const __m128d x = _mm_set_pd(v[i + 1].x, v[i].x), y = _mm_set_pd(v[i + 1].y, v[i].y), z = _mm_set_pd(v[i + 1].z, v[i].z);
    const __m128d l = _mm_sqrt_pd(_mm_add_pd(_mm_add_pd(_mm_mul_pd(x, x), _mm_mul_pd(y, y)), _mm_mul_pd(z, z)));
    const __m128d keep = _mm_cmpgt_pd(l, zero);  // l = 0: the zero vector (0 / 0 masked away)
    double ux[2], uy[2], uz[2];
    _mm_storeu_pd(ux, _mm_and_pd(_mm_div_pd(x, l), keep));
    _mm_storeu_pd(uy, _mm_and_pd(_mm_div_pd(y, l), keep));
    _mm_storeu_pd(uz, _mm_and_pd(_mm_div_pd(z, l), keep));
    v[i] = glm::dvec3(ux[0], uy[0], uz[0]);
    v[i + 1] = glm::dvec3(ux[1], uy[1], uz[1]);
  }
#endif
  for (; i < n; ++i) v[i] = unit_of(v[i]);
}

// The bounds of one chunk from its triangles in stream order (chunk_bounds decodes them,
// encode_planned has them as it writes them): the grid box, and the cone of the unit face normals.
struct BoundsAcc {
  ChunkBounds b;
  bool any = false;
  // The box so far (lanes 0-2; lane 3 unused). With SSE2 one compare and select per bound for the
  // three coordinates: the per-coordinate min/max loop on the struct's arrays was 8 % of a moving
  // frame's instructions (a vertex per triangle).
#if defined(__SSE2__)
  __m128i vlo, vhi;
#else
  int32_t lo[3], hi[3];
#endif
  std::vector<glm::dvec3> normals;  // unit normals, or (raw) cross products made unit in finish
  bool raw = false;
  glm::dvec3 sum{0.0};
  void reset() {
    b = ChunkBounds{};
    any = false;
#if defined(__SSE2__)
    vlo = _mm_set1_epi32(INT32_MAX);
    vhi = _mm_set1_epi32(INT32_MIN);
#else
    for (int q = 0; q < 3; ++q) {
      lo[q] = INT32_MAX;
      hi[q] = INT32_MIN;
    }
#endif
    normals.clear();
    raw = false;
    sum = glm::dvec3(0.0);
  }
  BoundsAcc() { reset(); }
  void box(const int32_t* v) {
#if defined(__SSE2__)
    // (x, y) in one 8-byte load, z beside it: never a read past the vertex's 12 bytes
    const __m128i p = _mm_unpacklo_epi64(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(v)), _mm_cvtsi32_si128(v[2]));
    const __m128i below = _mm_cmpgt_epi32(vlo, p), above = _mm_cmpgt_epi32(p, vhi);  // (signed, as int32_t)
    vlo = _mm_or_si128(_mm_and_si128(below, p), _mm_andnot_si128(below, vlo));
    vhi = _mm_or_si128(_mm_and_si128(above, p), _mm_andnot_si128(above, vhi));
#else
    for (int q = 0; q < 3; ++q) {
      lo[q] = std::min(lo[q], v[q]);
      hi[q] = std::max(hi[q], v[q]);
    }
#endif
    any = true;
  }
  void normal(const glm::dvec3& n) { normals.push_back(n); }  // a unit face normal (or zero)
  void cross(const int32_t* t0, const int32_t* t1, const int32_t* t2) {  // the same, made in finish
    normals.push_back(face_cross(t0, t1, t2));
    raw = true;
  }
  void add(const int32_t* t0, const int32_t* t1, const int32_t* t2) {
    box(t0);
    box(t1);
    box(t2);
    cross(t0, t1, t2);
  }
  ChunkBounds finish(uint64_t bits) {
    if (raw) units_of(normals.data(), normals.size());
    std::size_t kept = 0;  // the non-zero normals, summed in triangle order
    for (const glm::dvec3& n : normals)
      if (glm::dot(n, n) > 0.0) {
        normals[kept++] = n;
        sum += n;
      }
    normals.resize(kept);
    if (any) {
#if defined(__SSE2__)
      int32_t lo[4], hi[4];
      _mm_storeu_si128(reinterpret_cast<__m128i*>(lo), vlo);
      _mm_storeu_si128(reinterpret_cast<__m128i*>(hi), vhi);
#endif
      for (int q = 0; q < 3; ++q) {
        b.lo[q] = lo[q];
        b.hi[q] = hi[q];
      }
    }
    b.bits = bits;
    const double l = glm::length(sum);
    if (normals.empty() || !(l > 1e-9)) return b;  // no cone: never culled by facing
    for (int q = 0; q < 3; ++q) b.axis[q] = float(sum[q] / l);
    const glm::dvec3 a(b.axis[0], b.axis[1], b.axis[2]);
    const double al = glm::length(a);
    // min(dot / al) is min(dot) / al (al > 0; a rounded division is monotone): one division
    double dmin = al;
    for (const glm::dvec3& n : normals) dmin = std::min(dmin, glm::dot(n, a));
    const double cmin = std::min(1.0, dmin / al);
    // Rounded outwards: the float cone must still hold every normal.
    b.cos_half = std::max(-1.f, float(cmin - 1e-6));
    return b;
  }
};

// The walk of one chunk's plan ops [i, end) (its triangles from plan triangle k on) as the plan's
// triples, whatever the encoder would restart: when hist is given, the histograms of its steps'
// residuals with `seen` and `serial` the plan's history (plan_histogram's; the chunk's history starts
// empty); when acc is given, every triangle's corners and face normal as encode_planned adds them
// (face_normals: the unit normals it was given), so acc finishes to the chunk's ChunkBounds. Returns
// what is wrong with the plan, or nullptr.
const char* walk_plan_chunk(const GridMesh& gm, const StripPlan& plan, std::size_t i, std::size_t end, std::size_t k,
                            PlanHistogram* hist, uint32_t* seen, uint32_t& serial, BoundsAcc* acc,
                            const FaceNormals* face_normals) {
  const uint32_t nv = uint32_t(gm.v.size()), chunk_serial = serial;
  auto P = [&](uint32_t v) { return gm.v[v].data(); };
  auto normal = [&](uint32_t a, uint32_t b, uint32_t c) {
    if (face_normals) acc->normal((*face_normals)[plan.tri[k]]);
    else acc->cross(P(a), P(b), P(c));
  };
  uint32_t x0 = 0, x1 = 0, x2 = 0;
  for (; i < end; ++k) {
    const uint32_t w = plan.ops[i];
    if (w & StripPlan::START) {
      if (i + 3 > end) return "strip plan: a start runs past its chunk";
      x0 = w & ~StripPlan::START;
      x1 = plan.ops[i + 1];
      x2 = plan.ops[i + 2];
      if (x0 >= nv || x1 >= nv || x2 >= nv) return "strip plan: vertex out of range";
      if (hist) seen[x2] = ++serial;  // a reuse names the third vertex (dp::REUSE_SLOT) of a history triangle
      if (acc) {
        acc->box(P(x0));
        acc->box(P(x1));
        acc->box(P(x2));
        normal(x0, x1, x2);
      }
      i += 3;
      continue;
    }
    const uint32_t swap = w >> 30, n = w & ((1u << 30) - 1);
    if (n >= nv || swap > 1) return "strip plan: bad step";
    const uint32_t y0 = swap == 0 ? x0 : x2, y1 = swap == 0 ? x2 : x1, c = swap == 0 ? x1 : x0;
    if (hist) {
      int64_t d[3];
      count_plan_step(hist->hist, hist->reusable, residual(P(y0), P(y1), P(c), P(n), d), seen, n, chunk_serial, serial);
    }
    if (acc) {  // (y0, y1 are corners boxed already)
      acc->box(P(n));
      normal(y0, y1, n);
    }
    x0 = y0;
    x1 = y1;
    x2 = n;
    ++i;
  }
  return nullptr;
}

constexpr std::size_t kPatchAhead = 6;  // queue places grow_patches fetches ahead

// Connected patches of at most `cap` triangles whose face normals lie within the cone of the
// seed's; the next seed is taken next to the previous patch so patches tile the surface in order.
// patch_of: each triangle's patch (NONE in every entry on entry).
std::vector<std::vector<uint32_t>> grow_patches(const GridMesh& gm, const uint32_t* nbr, uint32_t cap,
                                                double cone_deg, uint32_t min_tris, const FaceNormals& nf,
                                                UninitVector<uint32_t>& patch_of) {
  const std::size_t nt = gm.tri.size();
  const double cos_cone = std::cos(cone_deg * M_PI / 180.0);
  std::vector<std::vector<uint32_t>> patches;
  std::vector<uint32_t> frontier;  // unassigned neighbours of finished patches: the next seeds
  std::size_t scan = 0;
  while (true) {
    uint32_t seed = NONE;
    while (!frontier.empty() && seed == NONE) {
      const uint32_t t = frontier.back();
      frontier.pop_back();
      if (patch_of[t] == NONE) seed = t;
    }
    while (seed == NONE && scan < nt) {
      if (patch_of[scan] == NONE) seed = uint32_t(scan);
      ++scan;
    }
    if (seed == NONE) break;
    const uint32_t id = uint32_t(patches.size());
    patches.emplace_back();
    std::vector<uint32_t>& p = patches.back();
    const glm::dvec3 axis = nf[seed];
    const bool any = glm::dot(axis, axis) > 0.0;
    patch_of[seed] = id;
    p.push_back(seed);
    for (std::size_t head = 0; head < p.size(); ++head) {  // breadth first: round, compact patches
      const uint32_t t = p[head];
      // The walk waits on the normals and patch marks of the triangles it reaches (random to the
      // cache): fetch those of a triangle a few places ahead in the queue.
      // Two stages: the neighbour list of the triangle 2 * kPatchAhead places ahead (itself a miss),
      // then the normals and marks of the neighbours of the one kPatchAhead places ahead.
      if (head + 2 * kPatchAhead < p.size()) __builtin_prefetch(&nbr[3 * std::size_t(p[head + 2 * kPatchAhead])]);
      if (head + kPatchAhead < p.size()) {
        const uint32_t* ahead = &nbr[3 * std::size_t(p[head + kPatchAhead])];
        for (int k = 0; k < 3; ++k)
          if (ahead[k] != NONE) {
            __builtin_prefetch(&nf[ahead[k]]);
            __builtin_prefetch(&patch_of[ahead[k]]);
          }
      }
      for (int k = 0; k < 3; ++k) {
        const uint32_t u = nbr[3 * t + k];
        if (u == NONE || patch_of[u] != NONE) continue;
        const bool fits_cone = !any || glm::dot(nf[u], nf[u]) == 0.0 || glm::dot(nf[u], axis) >= cos_cone;
        if ((fits_cone || p.size() < min_tris) && p.size() < cap) {
          patch_of[u] = id;
          p.push_back(u);
        } else {
          frontier.push_back(u);
        }
      }
    }
    // A patch that stopped short of min_tris had no free neighbour left: a pocket between earlier
    // patches. It joins the neighbouring patch with room (cap) whose seed normal lies nearest its
    // mean normal (the chunk's cone widens least), since a chunk of its own would start with an
    // absolute strip start (80-90 bits).
    if (p.size() < min_tris) {
      glm::dvec3 mean(0.0);
      for (uint32_t t : p) mean += nf[t];
      uint32_t into = NONE;
      double best_cos = -2.0;
      for (uint32_t t : p)
        for (int k = 0; k < 3; ++k) {
          const uint32_t u = nbr[3 * t + k];
          if (u == NONE || patch_of[u] == NONE || patch_of[u] == id) continue;
          const uint32_t q = patch_of[u];
          if (q == into || patches[q].size() + p.size() > cap) continue;
          const double c = glm::dot(nf[patches[q][0]], mean);
          if (c > best_cos || (c == best_cos && q < into)) {
            best_cos = c;
            into = q;
          }
        }
      if (into != NONE) {
        for (uint32_t t : p) patch_of[t] = into;
        patches[into].insert(patches[into].end(), p.begin(), p.end());
        patches.pop_back();
      }
    }
  }
  return patches;
}
}  // namespace

EncodedStream encode(const GridMesh& gm, const EncodeOptions& opt) {
  const int n_off = opt.n_off;
  if (opt.chunk_triangles < 1) throw Error("chunk size must be at least one triangle");
  if (!(opt.cone_deg > 0.0 && opt.cone_deg <= 180.0)) throw Error("chunk normal cone must lie in (0, 180] degrees");
  if (n_off < dp::N_OFF_MIN || n_off > dp::N_OFF_MAX)
    throw Error("offset bits must lie in " + std::to_string(dp::N_OFF_MIN) + ".." + std::to_string(dp::N_OFF_MAX));
  if (opt.format) {
    if (!dp::residual_widths_valid(*opt.format)) throw Error("encode: the given stream format's residual widths are invalid");
    for (const auto& v : gm.v)
      for (int q = 0; q < 3; ++q)
        if (v[q] < opt.format->base[q] || int64_t(v[q]) - opt.format->base[q] >= (int64_t(1) << opt.format->n_v))
          throw Error("encode: a vertex lies outside the given stream format");
  }
  bool closed = false;
  int orientation = 0;

  // Connectivity (consistently oriented manifold edges only).
  std::vector<uint32_t> own_nbr;
  if (!opt.neighbours || opt.neighbours->size() != 3 * gm.tri.size()) {
    Mesh topo;
    topo.triangles = gm.tri;
    topo.positions.resize(gm.v.size());
    own_nbr = triangle_neighbours(topo);
  }
  const uint32_t* const nbr = own_nbr.empty() && opt.neighbours ? opt.neighbours->data() : own_nbr.data();
  const auto& T = gm.tri;
  const std::size_t nt = T.size();
  Walker wk{T, nbr};

  // Closed, and the sign of the enclosed volume (whether the winding points outwards): one serial
  // sum in triangle order, so it runs on a second thread beside the serial patch growth below.
  auto closed_and_orientation = [&] {
    closed = nt > 0 && std::find(nbr, nbr + 3 * nt, NONE) == nbr + 3 * nt;
    if (!closed) return;
    double vol = 0.0;
    for (const auto& t : T) {
      const glm::dvec3 a(gm.v[t[0]][0], gm.v[t[0]][1], gm.v[t[0]][2]), b(gm.v[t[1]][0], gm.v[t[1]][1], gm.v[t[1]][2]),
          c(gm.v[t[2]][0], gm.v[t[2]][1], gm.v[t[2]][2]);
      vol += glm::dot(a, glm::cross(b, c));
    }
    orientation = vol > 0.0 ? 1 : vol < 0.0 ? -1 : 0;
  };

  // Chunks: normal-coherent patches; the strip walk stays inside the current patch.
  // (the unit face normals serve the patches and then the chunks' normal cones). The per-triangle
  // buffers here are UninitVector, first written on both cores (nf, patch_of: 28 B per triangle
  // that one core had zeroed first).
  FaceNormals nf(nt);
  UninitVector<uint32_t> patch_of(nt);
  parallel_for(nt, 0, [&](std::size_t lo, std::size_t hi) {
    for (std::size_t t = lo; t < hi; ++t) nf[t] = face_cross(gm.v[T[t][0]].data(), gm.v[T[t][1]].data(), gm.v[T[t][2]].data());
    units_of(nf.data() + lo, hi - lo);
    std::fill(patch_of.begin() + std::ptrdiff_t(lo), patch_of.begin() + std::ptrdiff_t(hi), NONE);
  });
  std::vector<std::vector<uint32_t>> patches;
  if (nt >= 65536) {
    std::thread side(closed_and_orientation);
    patches = grow_patches(gm, nbr, opt.chunk_triangles, opt.cone_deg, opt.chunk_min_triangles, nf, patch_of);
    side.join();
  } else {
    closed_and_orientation();
    patches = grow_patches(gm, nbr, opt.chunk_triangles, opt.cone_deg, opt.chunk_min_triangles, nf, patch_of);
  }
  UninitVector<char> visited(nt);
  UninitVector<uint8_t> degree(nt);
  auto same = [&](uint32_t t, uint32_t u) { return u != NONE && patch_of[u] == patch_of[t]; };
  parallel_for(nt, 0, [&](std::size_t lo, std::size_t hi) {
    for (std::size_t t = lo; t < hi; ++t) {
      uint8_t d = 0;
      for (int k = 0; k < 3; ++k) d += same(uint32_t(t), nbr[3 * t + k]);
      degree[t] = d;
      visited[t] = 0;
    }
  });

  // The walk is recorded as a plan; the plan is then encoded (encode_plan: the two halves of the
  // chunks on two cores) in a format whose residual widths fit the plan's steps. A patch's walk
  // reads and writes only its own triangles' state, so runs of patches are walked on both cores
  // and their plans joined in patch order (the same plan as one walk).
  if (gm.v.size() >= (std::size_t(1) << 30)) throw Error("a strip plan holds at most 2^30 vertices");
  StripPlan local;
  StripPlan& plan = opt.plan ? *opt.plan : local;
  plan = StripPlan{};
  plan.closed = closed;
  plan.orientation = orientation;
  const unsigned slices = slice_count(patches.size(), 0, 16);
  std::vector<StripPlan> part(slices);
  // Each slice also takes plan_histogram's counts of its steps as it walks them (every chunk is a
  // patch and starts with an empty history; the counts add up whatever the slices): no second walk
  // of the plan for the format.
  std::vector<PlanHistogram> part_hist(slices);
  const uint32_t nv = uint32_t(gm.v.size());
  std::vector<std::size_t> patch_cut(slices + 1, patches.size());  // by triangles, not by patches
  {
    std::size_t acc = 0, s = 1;
    patch_cut[0] = 0;
    for (std::size_t p = 0; p < patches.size() && s < slices; ++p) {
      acc += patches[p].size();
      if (acc * slices >= nt * s) patch_cut[s++] = p + 1;
    }
  }
  parallel_slices(slices, slices, [&](unsigned sl, std::size_t, std::size_t) {
    StripPlan& out = sl == 0 ? plan : part[sl];
    std::vector<uint32_t>& ops = out.ops;
    std::vector<uint32_t>& tri = out.tri;
    std::size_t sl_tris = 0;
    for (std::size_t p = patch_cut[sl]; p < patch_cut[sl + 1]; ++p) sl_tris += patches[p].size();
    // Slice 0's plan is the whole plan once the others are joined to it: room for all of it (the
    // join then copies only theirs, not slice 0's again into fresh memory). A step is one op, a
    // start three; room for a start every two triangles (pages never touched cost nothing).
    const std::size_t room = sl == 0 ? nt : sl_tris;
    ops.reserve(2 * room + 2 * patches.size());
    tri.reserve(room);
    std::vector<std::vector<uint32_t>> bucket(4);
    uint32_t cur_patch = 0;
    // plan_histogram's counts: seen[v], the serial of the last triangle pushed with v third.
    uint64_t* hist = part_hist[sl].hist;
    uint64_t* rhist = part_hist[sl].reusable;
    std::vector<uint32_t> seen(nv, 0);
    uint32_t serial = 0, chunk_serial = 0;
    // (the patch first: another core may be walking u's patch)
    auto free_nbr = [&](uint32_t u) { return u != NONE && patch_of[u] == cur_patch && !visited[u]; };
    auto visit = [&](uint32_t t) {
      visited[t] = 1;
      for (int k = 0; k < 3; ++k) {
        const uint32_t u = nbr[3 * t + k];
        if (same(t, u) && !visited[u] && degree[u] > 0) {
          --degree[u];
          bucket[degree[u]].push_back(u);
        }
      }
    };
    for (cur_patch = uint32_t(patch_cut[sl]); cur_patch < patch_cut[sl + 1]; ++cur_patch) {
      const std::vector<uint32_t>& members = patches[cur_patch];
      for (auto& bk : bucket) bk.clear();
      for (int d = 3; d >= 0; --d)
        for (std::size_t i = members.size(); i-- > 0;)
          if (degree[members[i]] == d) bucket[std::size_t(d)].push_back(members[i]);
      std::size_t done = 0;
      const std::size_t patch_tri0 = tri.size();
      chunk_serial = serial;  // a chunk: the decoder's history starts empty
      while (done < members.size()) {
        // Start: beside one of the chunk's last HIST_TRIS triangles if one is free (the decoder's
        // history still holds that triangle, so the start can be attached to it: 20-30 bits
        // instead of an absolute start's 80-90), the one with the fewest free neighbours, the
        // newest of those; else any unvisited triangle with the fewest unvisited neighbours.
        uint32_t start = NONE;
        {
          const std::size_t lo = std::max(patch_tri0, tri.size() - std::min<std::size_t>(tri.size(), dp::HIST_TRIS));
          uint32_t best_deg = 4;
          for (std::size_t i = tri.size(); i-- > lo && best_deg > 0;)
            for (int k = 0; k < 3; ++k) {
              const uint32_t u = nbr[3 * tri[i] + k];
              if (free_nbr(u) && degree[u] < best_deg) {
                best_deg = degree[u];
                start = u;
              }
            }
        }
        for (auto& bk : bucket) {
          if (start != NONE) break;
          while (!bk.empty()) {
            const uint32_t t = bk.back();
            if (visited[t] || &bk != &bucket[degree[t]]) { bk.pop_back(); continue; }
            start = t;
            break;
          }
          if (start != NONE) break;
        }
        if (start == NONE) break;  // cannot happen
        // Rotation: the triple (x0, x1, x2) can leave across (x2->x0) and (x1->x2), not (x0->x1);
        // leave out the edge whose neighbour is taken (or has the most other free neighbours).
        int rot = 0, best = -1;
        for (int r = 0; r < 3; ++r) {
          const uint32_t excluded = nbr[3 * start + r];  // edge (T[r] -> T[r+1]) = (x0 -> x1)
          const int score = !free_nbr(excluded) ? 10 : int(degree[excluded]);
          if (score > best) { best = score; rot = r; }
        }
        uint32_t x0 = T[start][rot], x1 = T[start][(rot + 1) % 3], x2 = T[start][(rot + 2) % 3];
        uint32_t cur = start;
        visit(cur);
        ++done;
        ops.insert(ops.end(), {StripPlan::START | x0, x1, x2});
        tri.push_back(start);
        seen[x2] = ++serial;
        for (;;) {
          const uint32_t u0 = wk.across(cur, x2, x0), u1 = wk.across(cur, x1, x2);
          const bool f0 = free_nbr(u0), f1 = free_nbr(u1);
          if (!f0 && !f1) break;
          uint32_t swap;
          if (f0 && f1) swap = degree[u0] <= degree[u1] ? 0 : 1;
          else swap = f0 ? 0 : 1;
          const uint32_t u = swap == 0 ? u0 : u1;
          const uint32_t n = swap == 0 ? wk.third(u, x2, x0) : wk.third(u, x1, x2);
          // new triple: swap 0 -> (x0, x2, n); swap 1 -> (x2, x1, n)
          uint32_t y0, y1;
          if (swap == 0) { y0 = x0; y1 = x2; } else { y0 = x2; y1 = x1; }
          {  // (plan_histogram's residual: the triple evolves whether the step is sent or restarts)
            int64_t d[3];
            const uint32_t c = swap == 0 ? x1 : x0;
            count_plan_step(hist, rhist, residual(gm.v[y0].data(), gm.v[y1].data(), gm.v[c].data(), gm.v[n].data(), d), seen.data(),
                            n, chunk_serial, serial);
          }
          visit(u);
          ++done;
          ops.push_back(swap << 30 | n);
          tri.push_back(u);
          x0 = y0;
          x1 = y1;
          x2 = n;
          cur = u;
        }
      }
      out.chunk_end.push_back(ops.size());  // one chunk per patch
      out.chunk_tri_end.push_back(tri.size());
    }
  });
  for (unsigned sl = 1; sl < slices; ++sl) {
    const std::size_t ops0 = plan.ops.size(), tri0 = plan.tri.size();
    plan.ops.insert(plan.ops.end(), part[sl].ops.begin(), part[sl].ops.end());
    plan.tri.insert(plan.tri.end(), part[sl].tri.begin(), part[sl].tri.end());
    for (std::size_t e : part[sl].chunk_end) plan.chunk_end.push_back(ops0 + e);
    for (std::size_t e : part[sl].chunk_tri_end) plan.chunk_tri_end.push_back(tri0 + e);
    part[sl] = StripPlan{};
  }
  // plan_format(gm, plan, n_off), from the walk's counts
  dp::StreamFormat f = stream_format(gm, n_off);
  {
    PlanHistogram h;
    for (const PlanHistogram& ph : part_hist) h += ph;
    choose_residual_widths(h.hist, h.reusable, f);
  }
  if (opt.format) {
    f = *opt.format;
    f.n_off = n_off;
  }
  return encode_plan(gm, plan, f, nullptr, 2, &nf, nullptr, nullptr, nullptr, nullptr, opt.plan ? opt.starts : nullptr);
}

namespace {
// Whether two distinct vertices of a chunk's plan ops [i, end) share a grid point (coordinate
// twins, for StartTraces): the chunk's vertices through a small open-addressed table (entries
// stamped with the chunk's generation, so nothing is cleared between chunks), near the vertices
// the encoder reads next. (A pass over every vertex of the frame through one table of the whole
// grid cost as many instructions, and its table missed the cache at 640x480.)
struct ChunkTwins {
  std::vector<uint64_t> table;  // generation << 32 | vertex
  uint32_t gen = 0;
  bool operator()(const GridMesh& gm, const StripPlan& plan, std::size_t i, std::size_t end) {
    std::size_t size = 64;
    while (size < 2 * (end - i)) size <<= 1;  // (at least as many ops as distinct vertices)
    if (table.size() < size || ++gen == 0) {
      table.assign(std::max(size, table.size()), 0);
      gen = 1;
    }
    const std::size_t mask = size - 1;
    const uint64_t stamp = uint64_t(gen) << 32;
    auto twin = [&](uint32_t v) {
      const int32_t* p = gm.v[v].data();
      uint64_t k = (uint64_t(uint32_t(p[0])) * 0x9E3779B97F4A7C15ull + uint64_t(uint32_t(p[1]))) * 0xBF58476D1CE4E5B9ull +
                   uint64_t(uint32_t(p[2]));
      k ^= k >> 29;
      for (std::size_t s = std::size_t(k) & mask;; s = (s + 1) & mask) {
        const uint64_t e = table[s];
        if ((e >> 32) != gen) {
          table[s] = stamp | v;
          return false;
        }
        const uint32_t u = uint32_t(e);
        if (u == v) return false;
        const int32_t* q = gm.v[u].data();
        if (q[0] == p[0] && q[1] == p[1] && q[2] == p[2]) return true;
      }
    };
    const uint32_t nv = uint32_t(gm.v.size());
    while (i < end) {
      const uint32_t w = plan.ops[i];
      if (w & StripPlan::START) {
        if (i + 3 > end) return true;  // (malformed: the walk throws)
        for (uint32_t v : {w & ~StripPlan::START, plan.ops[i + 1], plan.ops[i + 2]})
          if (v >= nv || twin(v)) return true;
        i += 3;
      } else {
        const uint32_t v = w & ((1u << 30) - 1);
        if (v >= nv || twin(v)) return true;
        ++i;
      }
    }
    return false;
  }
};

// Writes a skipped triangle's children in its place (encode_planned with SplitChildren): the strip
// steps into a child across an edge of the triangle written last where one lies there, walks on
// through the children so, and starts anew (attached where the history allows) where none does.
struct ChildWriter {
  const SplitChildren& ch;
  const GridMesh& gm;
  Emit& em;
  BoundsAcc& acc;
  bool unit_normals;  // the chunk's normals go in unit (face_normals given), else as cross products
  std::vector<char> used;
  const int32_t* P(uint32_t v) const { return gm.v[v].data(); }
  // Unused children of [b, e) other than `self` with the directed edge (u -> v).
  int across(uint32_t b, uint32_t e, uint32_t self, uint32_t u, uint32_t v) const {
    int n = 0;
    for (uint32_t q = b; q < e; ++q)
      if (q != self && !used[q - b])
        for (int s = 0; s < 3; ++s) n += ch.tri[q][std::size_t(s)] == u && ch.tri[q][std::size_t((s + 1) % 3)] == v;
    return n;
  }
  // The children of root; (e0, e1, e2) the triple written last (when in_strip), then after them.
  void write(uint32_t root, bool& in_strip, uint32_t& e0, uint32_t& e1, uint32_t& e2) {
    const auto it = std::lower_bound(ch.roots.begin(), ch.roots.end(), root);
    if (it == ch.roots.end() || *it != root || ch.end.size() != ch.roots.size())
      throw Error("split children: a skipped triangle has none");
    const std::size_t r = std::size_t(it - ch.roots.begin());
    const uint32_t b = r ? ch.end[r - 1] : 0, e = ch.end[r];
    if (b > e || e > ch.tri.size()) throw Error("split children: out of range");
    used.assign(e - b, 0);
    for (uint32_t left = e - b; left > 0; --left) {
      // swap 0 crosses (e2 -> e0): a child wound (e0 -> e2); swap 1 crosses (e1 -> e2): (e2 -> e1)
      uint32_t pick = e, swap = 0, n = 0;
      for (uint32_t q = b; in_strip && q < e && pick == e; ++q) {
        if (used[q - b]) continue;
        const auto& t = ch.tri[q];
        for (std::size_t s = 0; s < 3 && pick == e; ++s) {
          const uint32_t u = t[s], v = t[(s + 1) % 3];
          if ((u == e0 && v == e2) || (u == e2 && v == e1)) {
            pick = q;
            swap = u == e0 ? 0 : 1;
            n = t[(s + 2) % 3];
          }
        }
      }
      if (pick < e) {
        const uint32_t y0 = swap == 0 ? e0 : e2, y1 = swap == 0 ? e2 : e1, leaves = swap == 0 ? e1 : e0;
        if (!em.step(swap, y0, y1, leaves, n)) {
          em.end_strip();
          em.start(y0, y1, n);
        }
        e0 = y0;
        e1 = y1;
        e2 = n;
      } else {  // a new strip on the first child left, turned to leave by an edge with children across
        for (pick = b; used[pick - b];) ++pick;
        const auto& t = ch.tri[pick];
        int rot = 0, best = -1;
        for (int q = 0; q < 3; ++q) {  // (x0 -> x1) = (t[q] -> t[q+1]) cannot be left by
          const uint32_t a0 = t[std::size_t(q)], a1 = t[std::size_t((q + 1) % 3)], a2 = t[std::size_t((q + 2) % 3)];
          const int score = across(b, e, pick, a0, a2) + across(b, e, pick, a2, a1);
          if (score > best) {
            best = score;
            rot = q;
          }
        }
        if (in_strip) em.end_strip();
        e0 = t[std::size_t(rot)];
        e1 = t[std::size_t((rot + 1) % 3)];
        e2 = t[std::size_t((rot + 2) % 3)];
        em.start(e0, e1, e2);
        in_strip = true;
      }
      used[pick - b] = 1;
      acc.box(P(e0));
      acc.box(P(e1));
      acc.box(P(e2));
      if (unit_normals) acc.normal(unit_of(face_cross(P(e0), P(e1), P(e2))));
      else acc.cross(P(e0), P(e1), P(e2));
    }
  }
};
}  // namespace

EncodedStream encode_planned(const GridMesh& gm, const StripPlan& plan, const dp::StreamFormat& fmt,
                             const std::vector<char>* skip, std::size_t chunk_begin, std::size_t chunk_end,
                             const FaceNormals* face_normals, const SplitChildren* children,
                             PlanHistogram* plan_hist, const ChunkFilter* filter, const StartTraces* starts,
                             StartTraces* record) {
  if (starts && starts->chunk.size() != plan.chunk_end.size()) starts = nullptr;
  if (record && (skip || children || filter)) record = nullptr;
  if (record && record->chunk.size() != plan.chunk_end.size()) record->chunk.assign(plan.chunk_end.size(), ChunkStarts{});
  return encode_chunks(gm, plan, fmt, skip, chunk_begin, chunk_end, face_normals, children, plan_hist, filter, starts,
                       record);
}

namespace {
EncodedStream encode_chunks(const GridMesh& gm, const StripPlan& plan, const dp::StreamFormat& fmt,
                            const std::vector<char>* skip, std::size_t chunk_begin, std::size_t chunk_end,
                            const FaceNormals* face_normals, const SplitChildren* children, PlanHistogram* plan_hist,
                            const ChunkFilter* filter, const StartTraces* starts, StartTraces* record) {
  if (chunk_end == 0) chunk_end = plan.chunk_end.size();
  if (face_normals && face_normals->size() != gm.tri.size()) face_normals = nullptr;
  if (chunk_begin > chunk_end || chunk_end > plan.chunk_end.size() || plan.chunk_tri_end.size() != plan.chunk_end.size())
    throw Error("strip plan: chunk range out of range");
  if (fmt.n_off < dp::N_OFF_MIN || fmt.n_off > dp::N_OFF_MAX)
    throw Error("offset bits must lie in " + std::to_string(dp::N_OFF_MIN) + ".." + std::to_string(dp::N_OFF_MAX));
  if (!dp::residual_widths_valid(fmt)) throw Error("encode: the stream format's residual widths are invalid");
  EncodedStream es;
  es.xf = gm.xf;
  es.radius = gm.radius;
  es.closed = plan.closed;
  es.orientation = plan.orientation;
  es.fmt = fmt;
  std::size_t i = chunk_begin ? plan.chunk_end[chunk_begin - 1] : 0;  // op word
  std::size_t k = chunk_begin ? plan.chunk_tri_end[chunk_begin - 1] : 0;  // triangle
  const std::size_t tris = (chunk_end ? plan.chunk_tri_end[chunk_end - 1] : 0) - k;
  es.words.assign(std::max<std::size_t>(1024, tris / 3), 0);
  Emit em{gm, es.fmt, BitWriter{es.words}, es};
  ChunkTwins twins;
  const uint32_t nv = uint32_t(gm.v.size());
  BoundsAcc acc;
  static const SplitChildren no_children;
  ChildWriter cw{children ? *children : no_children, gm, em, acc, face_normals != nullptr, {}};
  auto P = [&](uint32_t v) { return gm.v[v].data(); };
  // The plan's histograms (plan_format's): each plan step's residual over the plan's triple, and
  // whether the plan's history (one push per plan triangle) holds its new vertex. Without skipped
  // triangles the encoder pushes exactly the plan's triangles, so its own history answers; else
  // the plan's is kept beside it (plan_seen: the serial of the plan push that last brought a vertex),
  // and so it is with a filter (a chunk it drops is never pushed to the encoder's history).
  PlanHistogram ph;
  std::vector<uint32_t> plan_seen;
  uint32_t plan_serial = 0, plan_chunk_serial = 0;
  if (plan_hist && (skip || filter)) plan_seen.assign(nv, 0);
  const bool own_plan_history = !plan_seen.empty();
  for (std::size_t c = chunk_begin; c < chunk_end; ++c) {
    const std::size_t end = plan.chunk_end[c];
    plan_chunk_serial = plan_serial;
    acc.reset();
    // With a filter, a chunk without skipped triangles that is not guessed sent is walked for its
    // bounds (and histograms) first, and encoded only when sent: then with those bounds, its
    // histograms taken.
    bool walked = false;
    ChunkBounds walked_bounds;
    const std::size_t k_begin = k, k_end = plan.chunk_tri_end[c];
    auto drop = [&](int why, uint64_t triangles) {
      ++es.dropped.chunks[why - 1];
      es.dropped.triangles[why - 1] += triangles;
    };
    if (filter && !(c < filter->likely_sent.size() && filter->likely_sent[c])) {
      bool plain = true;
      for (std::size_t q = k; skip && plain && q < k_end; ++q) plain = !(*skip)[plan.tri[q]];
      if (plain) {
        if (const char* e = walk_plan_chunk(gm, plan, i, end, k, plan_hist ? &ph : nullptr, plan_seen.data(),
                                            plan_serial, &acc, face_normals))
          throw Error(e);
        walked_bounds = acc.finish(0);
        if (const int why = filter->test(walked_bounds)) {
          drop(why, k_end - k_begin);  // (no skipped triangle: the plan's are the chunk's)
          i = end;
          k = k_end;
          continue;
        }
        walked = true;
        ++es.dropped.walked_sent;
      }
    }
    const EncodeStats stats_before = es.stats;  // (a chunk the test drops after encoding is taken out)
    // The chunk's recorded strip starts (StartTraces), re-used while the starts fall on their ops
    // (and no triangle is skipped): the same candidates the index would find, without it.
    const ChunkStarts* cs = starts && starts->chunk[c].valid ? &starts->chunk[c] : nullptr;
    ChunkStarts* rec = record ? &record->chunk[c] : nullptr;
    const bool twinned = (cs || rec) && twins(gm, plan, i, end);
    if (twinned) cs = nullptr;
    std::size_t next_start = 0;
    auto start_at = [&](std::size_t op, uint32_t a, uint32_t b, uint32_t t) {
      if (cs && next_start < cs->op.size() && cs->op[next_start] == op) {
        const uint32_t c0 = next_start ? cs->cand_end[next_start - 1] : 0;
        em.start(a, b, t, cs->cand.data() + c0, int(cs->cand_end[next_start] - c0));
        ++next_start;
      } else {
        cs = nullptr;
        em.start(a, b, t);
      }
      if (rec) {
        rec->op.push_back(uint32_t(op));
        rec->cand.insert(rec->cand.end(), em.last_cand, em.last_cand + em.last_nc);
        rec->cand_end.push_back(uint32_t(rec->cand.size()));
      }
    };
    const bool bounding = !walked, histogram = plan_hist && !walked;
    bool in_strip = false;
    bool boxed = false;  // (x0, x1, x2) are in acc's box already
    uint32_t x0 = 0, x1 = 0, x2 = 0;
    bool detached = false;  // children were written: the strip's triple is (e0, e1, e2), not the plan's
    uint32_t e0 = 0, e1 = 0, e2 = 0;
    while (i < end) {
      const uint32_t w = plan.ops[i];
      const bool skipped = skip && (*skip)[plan.tri[k]];
      if (skipped) cs = nullptr;  // (from here the strips are not the recorded ones)
      if (w & StripPlan::START) {
        if (i + 3 > end) throw Error("strip plan: a start runs past its chunk");
        x0 = w & ~StripPlan::START;
        x1 = plan.ops[i + 1];
        x2 = plan.ops[i + 2];
        if (x0 >= nv || x1 >= nv || x2 >= nv) throw Error("strip plan: vertex out of range");
        if (own_plan_history && histogram) plan_seen[x2] = ++plan_serial;
        if (in_strip) em.end_strip();
        in_strip = !skipped;
        detached = skipped && children;
        if (detached) cw.write(plan.tri[k], in_strip, e0, e1, e2);
        if (!skipped) start_at(i, x0, x1, x2);
        if (!skipped && bounding) {
          acc.box(P(x0));
          acc.box(P(x1));
          acc.box(P(x2));
          if (face_normals) acc.normal((*face_normals)[plan.tri[k]]);
          else acc.cross(P(x0), P(x1), P(x2));
        }
        boxed = !skipped;
        i += 3;
      } else {
        const uint32_t swap = w >> 30, n = w & ((1u << 30) - 1);
        if (n >= nv || swap > 1) throw Error("strip plan: bad step");
        const uint32_t y0 = swap == 0 ? x0 : x2, y1 = swap == 0 ? x2 : x1, leaves = swap == 0 ? x1 : x0;
        int64_t d[3];
        int rw = 0;
        if (histogram) {
          rw = residual(P(y0), P(y1), P(leaves), P(n), d);
          if (own_plan_history) {
            count_plan_step(ph.hist, ph.reusable, rw, plan_seen.data(), n, plan_chunk_serial, plan_serial);
          } else {
            const int hw = std::min(rw, dp::N_RES_MAX + 1);
            ++ph.hist[hw];
            if (em.in_history(n)) ++ph.reusable[hw];
          }
        }
        if (skipped && children) {
          if (!detached) e0 = x0, e1 = x1, e2 = x2;
          cw.write(plan.tri[k], in_strip, e0, e1, e2);
          detached = true;
        } else if (skipped) {
          if (in_strip) em.end_strip();
          in_strip = false;
        } else if (in_strip && detached) {  // on from the children when a step gives the plan's triple
          detached = false;
          const bool s0 = e0 == y0 && e2 == y1, s1 = e2 == y0 && e1 == y1;
          if (!(s0 || s1) || !em.step(s0 ? 0 : 1, y0, y1, s0 ? e1 : e0, n)) {
            em.end_strip();
            em.start(y0, y1, n);
          }
        } else if (!in_strip) {
          em.start(y0, y1, n);
          in_strip = true;
        } else if (!em.step(swap, y0, y1, leaves, n, histogram ? d : nullptr, rw)) {
          em.end_strip();
          start_at(i, y0, y1, n);
        }
        if (!skipped && bounding) {  // y0, y1 are two of (x0, x1, x2)
          if (!boxed) {
            acc.box(P(y0));
            acc.box(P(y1));
          }
          acc.box(P(n));
          if (face_normals) acc.normal((*face_normals)[plan.tri[k]]);
          else acc.cross(P(y0), P(y1), P(n));
        }
        if (!skipped) detached = false;
        boxed = !skipped;
        x0 = y0;
        x1 = y1;
        x2 = n;
        i += 1;
      }
      ++k;
    }
    if (in_strip) em.end_strip();
    if (rec) rec->valid = !twinned;
    const std::size_t before = es.chunks.size();
    const uint64_t chunk_bit = em.chunk_bit;
    em.close_chunk();
    if (es.chunks.size() == before) continue;
    const ChunkBounds b = walked ? walked_bounds : acc.finish(0);
    const int why = filter && !walked ? filter->test(b) : 0;
    if (!why) {
      es.bounds.push_back(b);
      continue;
    }
    drop(why, es.chunks.back().triangles);  // encoded after all: its bits and counts taken out again
    ++es.dropped.rewound;
    es.chunks.pop_back();
    es.stats = stats_before;
    em.rewind(chunk_bit);
  }
  if (plan_hist) *plan_hist += ph;
  es.stats.bits = em.bw.pos;
  es.words.resize(((es.stats.bits + 63) >> 6) + 1);
  for (std::size_t c = 0; c < es.chunks.size(); ++c)
    es.bounds[c].bits = (c + 1 < es.chunks.size() ? es.chunks[c + 1].bit : es.stats.bits) - es.chunks[c].bit;
  return es;
}
}  // namespace

bool ChunkBounds::operator==(const ChunkBounds& o) const {
  return std::memcmp(lo, o.lo, sizeof lo) == 0 && std::memcmp(hi, o.hi, sizeof hi) == 0 &&
         std::memcmp(axis, o.axis, sizeof axis) == 0 && cos_half == o.cos_half && bits == o.bits;
}

namespace {
// The bits of the strip start at br (header and start triangle), from its header and class code
// alone; throws when the stream ends inside it (so reading it never runs past the padding word).
uint64_t checked_start_bits(const dp::BitReader& br, const dp::StreamFormat& f, uint64_t bits) {
  const auto need = [&](uint64_t n) {
    if (br.pos + n > bits) throw Error("stream ends inside a strip start");
  };
  need(uint64_t(1 + dp::STRIP_LEN_SHORT_BITS + dp::START_MODE_BITS));
  const int hb = 1 + (br.peek(1) ? dp::STRIP_LEN_BITS : dp::STRIP_LEN_SHORT_BITS) + dp::START_MODE_BITS;
  need(uint64_t(hb));
  const uint32_t mode = uint32_t(br.peek(hb) >> (hb - dp::START_MODE_BITS));
  uint64_t n = uint64_t(hb);
  if (mode == dp::START_ATTACHED) {
    const int fixed = dp::HIST_BITS + dp::START_EDGE_BITS + dp::START_ROT_BITS;
    need(n + uint64_t(fixed) + 1);
    const uint64_t code = br.peek(hb + fixed + 4) >> (hb + fixed);
    n += uint64_t(dp::start_bits_attached(f, dp::code_word_symbol(f, dp::code_word(code))));
  } else {
    n += uint64_t(mode == dp::START_COMPACT ? dp::start_bits_compact(f) : dp::start_bits_long(f));
  }
  need(n);
  return n;
}

// Calls fn(triangle) for every triangle of chunk c in stream order (grid vertices, winding order).
template <class Fn>
void for_each_triangle(const dp::StreamView& s, uint64_t c, Fn&& fn) {
  dp::BitReader br{s.words, s.chunks[c].bit};
  dp::TriHistory hist;
  for (uint64_t st = 0; st < s.chunks[c].strips; ++st) {
    (void)checked_start_bits(br, s.fmt, s.bits);
    int32_t x[3][3];
    dp::StartFields sf;
    const uint32_t steps = dp::read_strip_start(br, s.fmt, hist, x, &sf);
    if (sf.mode == dp::START_ATTACHED &&
        (sf.hist >= hist.count || (sf.vcode == dp::VCODE_REUSE && sf.reuse_hist >= hist.count)))
      throw Error("a strip start names a triangle before its chunk (corrupt stream)");
    if (br.pos > s.bits) throw Error("stream ends inside a strip start");
    std::array<std::array<int32_t, 3>, 3> t;
    for (int k = 0; k < 3; ++k)
      for (int q = 0; q < 3; ++q) t[k][q] = x[k][q];
    hist.push(t[0].data(), t[1].data(), t[2].data());
    fn(t);
    for (uint32_t i = 0; i < steps; ++i) {
      if (br.pos >= s.bits) throw Error("stream ends inside a strip");
      const dp::Step stp = dp::read_step(br, s.fmt);
      const auto& a = t[dp::step_keep0(stp.swap)];
      const auto& b = t[dp::step_keep1(stp.swap)];
      const auto& c = t[dp::step_leaves(stp.swap)];
      std::array<int32_t, 3> n;
      if (stp.c.k == dp::VCODE_REUSE && stp.c.hist >= hist.count)
        throw Error("a step reuses a vertex before its chunk (corrupt stream)");
      for (int q = 0; q < 3; ++q) n[q] = dp::code_vertex(stp.c, hist, a[q], b[q], c[q], q);
      t = {a, b, n};
      hist.push(t[0].data(), t[1].data(), t[2].data());
      fn(t);
    }
    if (br.pos > s.bits) throw Error("stream ends inside a strip");
  }
}
}  // namespace

std::vector<ChunkBounds> chunk_bounds(const dp::StreamView& s) {
  std::vector<ChunkBounds> out(s.n_chunks);
  BoundsAcc acc;
  for (uint64_t c = 0; c < s.n_chunks; ++c) {
    acc.reset();
    for_each_triangle(s, c, [&](const std::array<std::array<int32_t, 3>, 3>& t) {
      acc.add(t[0].data(), t[1].data(), t[2].data());
    });
    out[c] = acc.finish((c + 1 < s.n_chunks ? s.chunks[c + 1].bit : s.bits) - s.chunks[c].bit);
  }
  return out;
}

StreamBitCounts& StreamBitCounts::operator+=(const StreamBitCounts& o) {
  strip_header += o.strip_header;
  first_vertex += o.first_vertex;
  start_rest += o.start_rest;
  attached += o.attached;
  attached_starts += o.attached_starts;
  swap += o.swap;
  class_code += o.class_code;
  for (int k = 0; k < dp::RES_CLASSES; ++k) {
    residual[k] += o.residual[k];
    steps[k] += o.steps[k];
  }
  reuse += o.reuse;
  reuse_steps += o.reuse_steps;
  return *this;
}

StreamBitCounts stream_bit_counts(const dp::StreamView& s) {
  const dp::StreamFormat& f = s.fmt;
  // Chunks are independent (each starts with a strip header), so the chunk table is cut into runs
  // of about equal triangles, walked on both cores, and their (integer) counts added.
  const unsigned slices = slice_count(std::size_t(s.n_chunks), 0, 16);
  uint64_t tris = 0;
  for (uint64_t c = 0; c < s.n_chunks; ++c) tris += s.chunks[c].triangles;
  std::vector<uint64_t> cut(slices + 1, s.n_chunks);
  cut[0] = 0;
  for (uint64_t c = 0, acc = 0, sl = 1; c < s.n_chunks && sl < slices; ++c) {
    acc += s.chunks[c].triangles;
    if (acc * slices >= tris * sl) cut[sl++] = c + 1;
  }
  std::vector<StreamBitCounts> part(slices);
  parallel_slices(slices, slices, [&](unsigned sl, std::size_t, std::size_t) {
    StreamBitCounts& n = part[sl];
    for (uint64_t c = cut[sl]; c < cut[sl + 1]; ++c) {
      dp::BitReader br{s.words, s.chunks[c].bit};
      const dp::TriHistory hist;  // the positions do not matter here, only the fields' sizes
      for (uint64_t st = 0; st < s.chunks[c].strips; ++st) {
        int32_t x[3][3];
        dp::StartFields sf;
        const uint32_t steps = dp::read_strip_start(br, f, hist, x, &sf);
        n.strip_header += uint64_t(sf.header_bits);
        if (sf.mode == dp::START_ATTACHED) {
          ++n.attached_starts;
          n.attached += uint64_t(sf.bits - sf.header_bits);
        } else {
          n.first_vertex += uint64_t(3 * f.n_v);
          n.start_rest += uint64_t(sf.bits - sf.header_bits - 3 * f.n_v);
        }
        for (uint32_t i = 0; i < steps; ++i) {
          const dp::Step stp = dp::read_step(br, f);
          const int k = stp.c.k;
          ++n.swap;
          n.class_code += uint64_t(dp::class_code_bits(f, k));
          if (k == dp::VCODE_REUSE) {
            n.reuse += uint64_t(dp::REUSE_BITS);
            ++n.reuse_steps;
          } else {
            n.residual[k] += uint64_t(3 * f.res_w[k]);
            ++n.steps[k];
          }
        }
      }
    }
  });
  StreamBitCounts n;
  for (const StreamBitCounts& p : part) n += p;
  return n;
}

std::vector<std::array<std::array<int32_t, 3>, 3>> decode_triangles(const dp::StreamView& s) {
  std::vector<std::array<std::array<int32_t, 3>, 3>> out;
  uint64_t total = 0;
  for (uint64_t c = 0; c < s.n_chunks; ++c) total += s.chunks[c].triangles;
  out.reserve(total);
  for (uint64_t c = 0; c < s.n_chunks; ++c)
    for_each_triangle(s, c, [&](const std::array<std::array<int32_t, 3>, 3>& t) { out.push_back(t); });
  return out;
}

void validate_stream(const dp::StreamView& s, uint64_t strips, uint64_t triangles) {
  const dp::StreamFormat& f = s.fmt;
  if (f.n_v < 1 || f.n_v > dp::N_V_MAX || f.n_off < dp::N_OFF_MIN || f.n_off > dp::N_OFF_MAX)
    throw Error("stream format out of range (n_v " + std::to_string(f.n_v) + ", n_off " + std::to_string(f.n_off) + ")");
  if (!dp::residual_widths_valid(f))
    throw Error("stream format's residual widths or reuse code out of range (" + std::to_string(f.res_w[0]) + ", " +
                std::to_string(f.res_w[1]) + ", " + std::to_string(f.res_w[2]) + ", " + std::to_string(f.res_w[3]) +
                ", reuse code " + std::to_string(f.reuse_code) + "; the widths must lie in 1.." + std::to_string(dp::N_RES_MAX) +
                ", the code in 0.." + std::to_string(dp::CODE_WORDS - 1) + ")");
  for (int q = 0; q < 3; ++q)
    if (std::llabs(int64_t(f.base[q])) > dp::VERTEX_MAX) throw Error("stream base outside the vertex format");
  uint64_t st_total = 0, tri_total = 0, expect_bit = 0;
  auto in_range = [](int64_t v) { return v >= -dp::VERTEX_MAX && v <= dp::VERTEX_MAX; };
  for (uint64_t c = 0; c < s.n_chunks; ++c) {
    const dp::ChunkEntry& ch = s.chunks[c];
    if (ch.bit != expect_bit) throw Error("chunk " + std::to_string(c) + " does not start where the previous one ended");
    if (ch.strips == 0 || ch.triangles < ch.strips) throw Error("chunk " + std::to_string(c) + " has implausible counts");
    dp::BitReader br{s.words, ch.bit};
    dp::TriHistory hist;
    uint64_t tris = 0;
    for (uint64_t st = 0; st < ch.strips; ++st) {
      (void)checked_start_bits(br, f, s.bits);
      int32_t x[3][3];
      dp::StartFields sf;
      const uint32_t steps = dp::read_strip_start(br, f, hist, x, &sf);
      if (br.pos > s.bits) throw Error("stream ends inside a strip start");
      if (sf.mode > dp::START_ATTACHED) throw Error("a strip start has an unknown mode (corrupt stream)");
      if (sf.mode == dp::START_ATTACHED) {
        if (sf.edge > 2 || sf.rot > 2) throw Error("an attached strip start names an edge or rotation past 2 (corrupt stream)");
        if (sf.hist >= hist.count) throw Error("a strip start names a triangle before its chunk (corrupt stream)");
        if (sf.vcode == dp::VCODE_REUSE && sf.reuse_hist >= hist.count)
          throw Error("a strip start reuses a vertex before its chunk (corrupt stream)");
      }
      if (br.pos + uint64_t(steps) * uint64_t(dp::step_bits_min(f)) > s.bits) throw Error("stream ends inside a strip");
      int64_t t[3][3];
      for (int k = 0; k < 3; ++k)
        for (int q = 0; q < 3; ++q) {
          t[k][q] = x[k][q];
          if (!in_range(t[k][q])) throw Error("a strip start lies outside the vertex format");
        }
      hist.push(x[0], x[1], x[2]);
      for (uint32_t i = 0; i < steps; ++i) {
        // the padding word lets a step be read from any position up to the end
        if (br.pos >= s.bits) throw Error("stream ends inside a strip");
        const dp::Step stp = dp::read_step(br, f);
        if (br.pos > s.bits) throw Error("stream ends inside a strip");
        const int a = dp::step_keep0(stp.swap), b = dp::step_keep1(stp.swap), c = dp::step_leaves(stp.swap);
        const bool reuse = stp.c.k == dp::VCODE_REUSE;
        if (reuse && stp.c.hist >= hist.count) throw Error("a step reuses a vertex before its chunk (corrupt stream)");
        int64_t n[3];
        for (int q = 0; q < 3; ++q) {
          // dp::code_vertex, the parallelogram in 64 bits
          n[q] = reuse ? int64_t(hist.vertex(stp.c.hist, stp.c.j)[q]) : t[a][q] + t[b][q] - t[c][q] + stp.c.d[q];
          if (!in_range(n[q])) throw Error("a decoded vertex leaves the vertex format (corrupt stream)");
        }
        int64_t y0[3], y1[3];  // swap 0: (x0, x2, n); swap 1: (x2, x1, n)
        for (int q = 0; q < 3; ++q) {
          y0[q] = t[a][q];
          y1[q] = t[b][q];
        }
        int32_t h[3][3];
        for (int q = 0; q < 3; ++q) {
          t[0][q] = y0[q];
          t[1][q] = y1[q];
          t[2][q] = n[q];
          for (int k = 0; k < 3; ++k) h[k][q] = int32_t(t[k][q]);
        }
        hist.push(h[0], h[1], h[2]);
      }
      tris += 1 + steps;
    }
    if (tris != ch.triangles) throw Error("chunk " + std::to_string(c) + " holds a different number of triangles than its table entry says");
    st_total += ch.strips;
    tri_total += tris;
    expect_bit = br.pos;
  }
  if (expect_bit != s.bits) throw Error("stream payload length does not match its strips");
  if (st_total != strips || tri_total != triangles)
    throw Error("stream counts do not match the header (strips " + std::to_string(st_total) + " vs " +
                std::to_string(strips) + ", triangles " + std::to_string(tri_total) + " vs " +
                std::to_string(triangles) + ")");
}

void dump_uts_ply(const dp::StreamView& s, const ObjectTransform& xf, const std::string& path) {
  const auto tris = decode_triangles(s);
  struct Key {
    int32_t x, y, z;
    bool operator==(const Key& o) const { return x == o.x && y == o.y && z == o.z; }
  };
  struct H {
    std::size_t operator()(const Key& k) const {
      uint64_t h = uint64_t(uint32_t(k.x)) * 0x9E3779B97F4A7C15ull ^ uint64_t(uint32_t(k.y)) * 0xC2B2AE3D27D4EB4Full ^
                   uint64_t(uint32_t(k.z)) * 0x165667B19E3779F9ull;
      return std::size_t(h ^ (h >> 29));
    }
  };
  std::unordered_map<Key, uint32_t, H> ids;
  ids.reserve(tris.size());
  std::vector<Key> verts;
  std::vector<std::array<uint32_t, 3>> faces;
  faces.reserve(tris.size());
  for (const auto& t : tris) {
    std::array<uint32_t, 3> f;
    for (int k = 0; k < 3; ++k) {
      const Key key{t[k][0], t[k][1], t[k][2]};
      auto it = ids.find(key);
      if (it == ids.end()) {
        it = ids.emplace(key, uint32_t(verts.size())).first;
        verts.push_back(key);
      }
      f[k] = it->second;
    }
    faces.push_back(f);
  }
  write_file_atomic(path, [&](std::ostream& out) {
    out << "ply\nformat binary_little_endian 1.0\ncomment ptp UTS: the exact triangles the processor renders, "
           "world coordinates (origin + delta_l * grid)\nelement vertex "
        << verts.size() << "\nproperty double x\nproperty double y\nproperty double z\nelement face " << faces.size()
        << "\nproperty list uchar int vertex_indices\nend_header\n";
    for (const Key& k : verts) {
      const int32_t g[3] = {k.x, k.y, k.z};
      const glm::dvec3 w = grid_to_world(xf, g);
      out.write(reinterpret_cast<const char*>(&w.x), 8);
      out.write(reinterpret_cast<const char*>(&w.y), 8);
      out.write(reinterpret_cast<const char*>(&w.z), 8);
    }
    for (const auto& f : faces) {
      const unsigned char n = 3;
      out.write(reinterpret_cast<const char*>(&n), 1);
      for (uint32_t i : f) {
        const int32_t v = int32_t(i);
        out.write(reinterpret_cast<const char*>(&v), 4);
      }
    }
  });
}

}  // namespace ptp::host

// The stream's history fields (.uts version 4, docs/stream.md "Bit layout"): strip starts attached
// to an edge of a recent triangle, steps whose new vertex reuses a vertex of the decoder's
// triangle history, the short strip-length field, and residuals at the edges of their width
// classes. Every test decodes what the encoder wrote with the one decoder (hw/datapath/decoder.hpp)
// and compares it with the mesh, so a wrong history index, edge, rotation or residual frame fails.
#include <catch2/catch.hpp>

#include <algorithm>
#include <array>
#include <random>

#include "host/encode.hpp"
#include "hw/datapath/decoder.hpp"
#include "models/util/error.hpp"
#include "fast_decoder_check.hpp"

using namespace ptp;

namespace {
using Tri = std::array<std::array<int32_t, 3>, 3>;

Tri canonical(Tri t) {
  Tri best = t;
  for (int m = 1; m < 3; ++m) {
    const Tri r{t[m], t[(m + 1) % 3], t[(m + 2) % 3]};
    if (r < best) best = r;
  }
  return best;
}

// Decoded triangles (in winding order, any rotation) equal the mesh's, and the stream validates.
void require_round_trip(const host::GridMesh& gm, const host::EncodedStream& es) {
  REQUIRE_NOTHROW(host::validate_stream(es.view(), es.stats.strips, es.stats.triangles));
  CHECK(test::check_fast_decoder(es.view()) == es.stats.triangles);  // the fast model's decoder too
  std::vector<Tri> want, got;
  for (const auto& t : gm.tri) want.push_back(canonical({gm.v[t[0]], gm.v[t[1]], gm.v[t[2]]}));
  for (const Tri& t : host::decode_triangles(es.view())) got.push_back(canonical(t));
  std::sort(want.begin(), want.end());
  std::sort(got.begin(), got.end());
  REQUIRE(got.size() == want.size());
  std::size_t diff = 0;
  for (std::size_t i = 0; i < got.size(); ++i) diff += got[i] != want[i];
  CHECK(diff == 0);
}

// A w x h lattice of quads, two triangles each, with the vertices moved by jitter(i, j).
template <class J>
host::GridMesh lattice(int w, int h, int step, J&& jitter) {
  host::GridMesh gm;
  for (int j = 0; j <= h; ++j)
    for (int i = 0; i <= w; ++i) {
      const std::array<int32_t, 3> d = jitter(i, j);
      gm.v.push_back({step * i + d[0], step * j + d[1], d[2]});
    }
  auto id = [&](int i, int j) { return uint32_t(j * (w + 1) + i); };
  for (int j = 0; j < h; ++j)
    for (int i = 0; i < w; ++i) {
      gm.tri.push_back({id(i, j), id(i + 1, j), id(i, j + 1)});
      gm.tri.push_back({id(i + 1, j), id(i + 1, j + 1), id(i, j + 1)});
    }
  return gm;
}

// Flips `bits` bits from bit `at` of the payload.
void set_bits(host::EncodedStream& es, uint64_t at, int n, uint64_t v) {
  for (int i = 0; i < n; ++i) {
    const uint64_t p = at + uint64_t(i), m = uint64_t(1) << (p & 63);
    if ((v >> i) & 1) es.words[p >> 6] |= m;
    else es.words[p >> 6] &= ~m;
  }
}

void expect_invalid(const host::EncodedStream& es, const std::string& what) {
  try {
    host::validate_stream(es.view(), es.stats.strips, es.stats.triangles);
    FAIL("no error for " << what);
  } catch (const Error& e) {
    INFO(what << ": " << e.what());
    CHECK(std::string(e.what()).find("corrupt") != std::string::npos);
  }
}
}  // namespace

TEST_CASE("stream history: a lattice decodes through attached starts and reused vertices", "[stream][history]") {
  // A 40 x 40 lattice with random jitter: the greedy strips end often (each row of triangles has
  // neighbours on both sides), so later strips start next to earlier ones, and a step's new vertex
  // is often one the strip beside it already sent.
  std::mt19937 rng(7);
  const host::GridMesh gm = lattice(40, 40, 16, [&](int, int) {
    return std::array<int32_t, 3>{int32_t(rng() % 7) - 3, int32_t(rng() % 7) - 3, int32_t(rng() % 5) - 2};
  });
  host::EncodeOptions o;
  o.cone_deg = 180.0;
  const host::EncodedStream es = host::encode(gm, o);
  require_round_trip(gm, es);
  CHECK(es.stats.attached_starts > 0);
  CHECK(es.stats.reuse_steps > 0);
  // the reuse and attached starts pay: the same walk without them would send every start compact
  // (3 n_v + 6 n_off bits) and every step's residual
  INFO("strips " << es.stats.strips << ", attached " << es.stats.attached_starts << ", reused " << es.stats.reuse_steps);
  const host::StreamBitCounts n = host::stream_bit_counts(es.view());
  CHECK(n.attached_starts == es.stats.attached_starts);
  CHECK(n.reuse_steps == es.stats.reuse_steps);
}

TEST_CASE("stream history: a strip starts beside a recent triangle when one is free", "[stream][history]") {
  // One chunk of a connected lattice: whenever a strip ends, a free triangle borders the chunk's
  // last 64 triangles (the decoder's history) unless the walk has boxed itself in, so nearly
  // every start after the first is attached; the first strip of a chunk is always absolute.
  // Each quad is cut along a random diagonal, so the greedy strips end all over the lattice.
  std::mt19937 rng(5);
  host::GridMesh gm = lattice(40, 40, 16, [&](int, int) {
    return std::array<int32_t, 3>{int32_t(rng() % 7) - 3, int32_t(rng() % 7) - 3, int32_t(rng() % 5) - 2};
  });
  for (std::size_t q = 0; q < gm.tri.size(); q += 2)
    if (rng() & 1) {  // (a, b, c), (b, d, c) -> (a, d, c), (a, b, d)
      const uint32_t a = gm.tri[q][0], b = gm.tri[q][1], c = gm.tri[q][2], d = gm.tri[q + 1][1];
      gm.tri[q] = {a, d, c};
      gm.tri[q + 1] = {a, b, d};
    }
  host::EncodeOptions o;
  o.cone_deg = 180.0;
  const host::EncodedStream es = host::encode(gm, o);
  REQUIRE(es.chunks.size() == 1);
  require_round_trip(gm, es);
  const uint64_t absolute = es.stats.strips - es.stats.attached_starts;
  INFO("strips " << es.stats.strips << ", attached " << es.stats.attached_starts);
  CHECK(es.stats.strips > 20);
  CHECK(absolute * 20 <= es.stats.strips);
}

TEST_CASE("stream history: a reuse or attached start never reaches into the previous chunk", "[stream][history]") {
  // Small chunks: every chunk must decode alone (the fast model's threads and the host's culling
  // take chunks one by one), so each is decoded here from a fresh history, one at a time.
  std::mt19937 rng(11);
  const host::GridMesh gm = lattice(30, 30, 12, [&](int, int) {
    return std::array<int32_t, 3>{int32_t(rng() % 5) - 2, int32_t(rng() % 5) - 2, int32_t(rng() % 3)};
  });
  host::EncodeOptions o;
  o.cone_deg = 180.0;
  o.chunk_triangles = 50;
  o.chunk_min_triangles = 1;
  const host::EncodedStream es = host::encode(gm, o);
  REQUIRE(es.chunks.size() > 20);
  require_round_trip(gm, es);
  CHECK(es.stats.reuse_steps > 0);
  uint64_t total = 0;
  for (std::size_t c = 0; c < es.chunks.size(); ++c) {
    dp::StreamView one = es.view();
    one.chunks = es.chunks.data() + c;
    one.n_chunks = 1;
    // validate_stream wants chunk 0 at bit 0; decode_triangles checks history indices per chunk
    const auto t = host::decode_triangles(one);
    CHECK(t.size() == es.chunks[c].triangles);
    total += t.size();
  }
  CHECK(total == gm.tri.size());
}

TEST_CASE("stream history: residuals at the edges of their width classes", "[stream][history]") {
  // Bent lattices whose vertices jump by the extremes of w-bit two's complement (2^(w-1) - 1 and
  // -2^(w-1)), so residuals spread over several widths. The encoder chooses the classes from the
  // histogram; each residual must land in a class that holds it and decode to the same vertex, and
  // some residuals must sit exactly on a class's extremes (checked from the decoded steps).
  uint64_t on_edge = 0;
  for (int w = 2; w <= 7; ++w) {
    const int32_t hi = (1 << (w - 1)) - 1, lo = -(1 << (w - 1));
    std::mt19937 rng{uint32_t(w)};
    const host::GridMesh gm = lattice(20, 20, 64, [&](int i, int j) {
      const int32_t pick[4] = {hi, lo, 0, (i + j) % 2 ? hi : lo};
      return std::array<int32_t, 3>{pick[rng() % 4] / 2, pick[rng() % 4] / 2, pick[rng() % 4]};
    });
    host::EncodeOptions o;
    o.cone_deg = 180.0;
    const host::EncodedStream es = host::encode(gm, o);
    INFO("w = " << w << ", widths " << es.fmt.res_w[0] << "/" << es.fmt.res_w[1] << "/" << es.fmt.res_w[2] << "/"
                << es.fmt.res_w[3]);
    require_round_trip(gm, es);
    CHECK(es.stats.restarts_offset == 0);
    dp::BitReader br{es.words.data(), 0};
    dp::TriHistory h;
    for (uint64_t st = 0; st < es.stats.strips; ++st) {
      int32_t x[3][3];
      const uint32_t steps = dp::read_strip_start(br, es.fmt, h, x);
      for (uint32_t i = 0; i < steps; ++i) {
        const dp::Step s = dp::read_step(br, es.fmt);
        if (s.c.k == dp::VCODE_REUSE) continue;
        const int cw = es.fmt.res_w[s.c.k];
        for (int q = 0; q < 3; ++q) on_edge += s.c.d[q] == (1 << (cw - 1)) - 1 || s.c.d[q] == -(1 << (cw - 1));
      }
    }
  }
  CHECK(on_edge > 0);
}

TEST_CASE("stream history: strip lengths on both sides of the short length field", "[stream][history]") {
  // One row strip of exactly 2^5 - 1, 2^5 and 2^5 + 1 steps: the short field holds the first, the
  // long one the other two.
  for (int tris : {31, 32, 33, 34}) {
    host::GridMesh gm;
    const int quads = (tris + 1) / 2;
    for (int i = 0; i <= quads; ++i) {
      gm.v.push_back({4 * i, 0, 0});
      gm.v.push_back({4 * i, 4, 0});
    }
    for (int t = 0; t < tris; ++t) {
      const uint32_t b = uint32_t(t);
      gm.tri.push_back((t & 1) ? std::array<uint32_t, 3>{b + 1, b, b + 2} : std::array<uint32_t, 3>{b, b + 1, b + 2});
    }
    const host::EncodedStream es = host::encode(gm, 6);
    INFO(tris << " triangles, " << es.stats.strips << " strips");
    require_round_trip(gm, es);
  }
}

TEST_CASE("stream history: corrupt history fields are refused by name", "[stream][history][bad]") {
  std::mt19937 rng(3);
  const host::GridMesh gm = lattice(12, 12, 16, [&](int, int) {
    return std::array<int32_t, 3>{int32_t(rng() % 5) - 2, int32_t(rng() % 5) - 2, 0};
  });
  host::EncodeOptions o;
  o.cone_deg = 180.0;
  const host::EncodedStream good = host::encode(gm, o);
  require_round_trip(gm, good);
  // The first strip of a chunk has an empty history: mode 2 (attached) there names a triangle
  // before the chunk; mode 3 is no mode. The header: long-length flag, 5 or 12 length bits, mode.
  const int hb = 1 + (good.words[0] & 1 ? dp::STRIP_LEN_BITS : dp::STRIP_LEN_SHORT_BITS);
  {
    host::EncodedStream es = good;
    set_bits(es, uint64_t(hb), 2, 3);
    expect_invalid(es, "mode 3");
  }
  {
    host::EncodedStream es = good;
    set_bits(es, uint64_t(hb), 2, dp::START_ATTACHED);
    expect_invalid(es, "an attached first start");
  }
  // A reuse step naming history triangle 63 in the first strip (which has pushed one triangle):
  // the step after the start triangle, swap bit, then the reuse's code word (the format's
  // reuse_code: i ones and a zero, or 1111) and the triangle's index (its third vertex).
  {
    host::EncodedStream es = good;
    dp::BitReader br{es.words.data(), 0};
    dp::TriHistory h;
    int32_t x[3][3];
    const uint32_t steps = dp::read_strip_start(br, es.fmt, h, x);
    REQUIRE(steps > 0);
    const uint64_t at = br.pos + 1;
    const int word = es.fmt.reuse_code, wb = dp::code_word_bits(word);
    set_bits(es, at, wb, (uint64_t(1) << (word < 4 ? word : 4)) - 1);
    set_bits(es, at + uint64_t(wb), dp::HIST_BITS, dp::HIST_TRIS - 1);
    expect_invalid(es, "a reuse before the chunk");
    set_bits(es, at + uint64_t(wb), dp::HIST_BITS, 1);  // the first strip has pushed one triangle: 0 only
    expect_invalid(es, "a reuse of the second triangle back");
  }
}

// The encoder's index of the decoder's triangle history (host/encode_history.hpp): the attached
// start's geometry read off the decoder, and the edge index against a scan of every history
// triangle, edge and rotation by coordinates (what the encoder did before the index).
#include <catch2/catch.hpp>

#include <array>
#include <random>
#include <vector>

#include "host/encode_history.hpp"
#include "hw/datapath/decoder.hpp"

using namespace ptp;

namespace {
// An attached start's bits (the layout of docs/stream.md "Bit layout"), class 0 with residual d in
// format f (reuse_code 4: class 0 is the one-bit word 0).
std::vector<uint64_t> attached_start_bits(const dp::StreamFormat& f, uint32_t k, uint32_t e, uint32_t r, const int32_t d[3]) {
  std::vector<uint64_t> w(4, 0);
  uint64_t pos = 0;
  auto put = [&](uint64_t v, int n) {
    for (int i = 0; i < n; ++i, ++pos) w[pos >> 6] |= ((v >> i) & 1u) << (pos & 63);
  };
  put(0, 1);
  put(0, dp::STRIP_LEN_SHORT_BITS);
  put(dp::START_ATTACHED, dp::START_MODE_BITS);
  put(k, dp::HIST_BITS);
  put(e, dp::START_EDGE_BITS);
  put(r, dp::START_ROT_BITS);
  put(0, 1);  // class 0
  for (int q = 0; q < 3; ++q) put(uint64_t(d[q]) & ((1u << f.res_w[0]) - 1), f.res_w[0]);
  return w;
}
}  // namespace

TEST_CASE("encode history: the attached start's geometry is the decoder's on any triangle", "[stream][history]") {
  const host::AttachGeometry& g = host::AttachGeometry::get();
  std::mt19937 rng(7);
  std::uniform_int_distribution<int32_t> coord(-1000, 1000), small(-2, 1);
  dp::StreamFormat f;  // res_w[0] = 2: residual components -2..1
  for (int trial = 0; trial < 50; ++trial) {
    dp::TriHistory h;
    int32_t tri[5][3][3];
    for (auto& t : tri)
      for (auto& v : t)
        for (int32_t& c : v) c = coord(rng);
    for (auto& t : tri) h.push(t[0], t[1], t[2]);
    const uint32_t k = uint32_t(trial % 5);
    const int32_t(&ht)[3][3] = tri[4 - k];
    for (uint32_t e = 0; e < 3; ++e)
      for (uint32_t r = 0; r < 3; ++r) {
        const int32_t d[3] = {small(rng), small(rng), small(rng)};
        const std::vector<uint64_t> w = attached_start_bits(f, k, e, r, d);
        uint64_t pos = 0;
        int32_t x[3][3];
        dp::StartFields sf;
        (void)dp::read_strip_start(w.data(), pos, f, h, x, sf);
        for (int i = 0; i < 3; ++i)
          for (int q = 0; q < 3; ++q) {
            const uint8_t s = g.src[e][r][i];
            const int32_t want = s == host::AttachGeometry::NEW
                                     ? ht[g.from[e]][q] + ht[g.to[e]][q] - ht[g.opp[e]][q] + d[q]
                                     : ht[s][q];
            REQUIRE(x[i][q] == want);
          }
        // the start's edge: from[e] at the position rot_at names, to[e] after it
        int j = -1;
        for (int i = 0; i < 3; ++i)
          if (g.rot_at[e][i] == r) j = i;
        REQUIRE(j >= 0);
        CHECK(g.src[e][r][j] == g.from[e]);
        CHECK(g.src[e][r][(j + 1) % 3] == g.to[e]);
        CHECK(g.src[e][r][(j + 2) % 3] == host::AttachGeometry::NEW);
      }
  }
  // and the layout docs/stream.md states: edge (p, q) = (h[e], h[e+1]); the start is (q, p, n)
  // rotated by r: x[j] = (q, p, n)[(j + r) mod 3]
  for (uint32_t e = 0; e < 3; ++e) {
    CHECK(g.from[e] == (e + 1) % 3);
    CHECK(g.to[e] == e);
    for (uint32_t r = 0; r < 3; ++r) CHECK(g.rot_at[e][(3 - r) % 3] == r);
  }
}

TEST_CASE("encode history: the edge index finds what a scan by coordinates finds, in its order", "[stream][history]") {
  std::mt19937 rng(11);
  // 40 vertex numbers on 12 grid points: most have coordinate twins
  std::vector<std::array<int32_t, 3>> pts(12);
  for (auto& p : pts) p = {int32_t(rng() % 5), int32_t(rng() % 5), int32_t(rng() % 3)};
  host::GridVertices v(40);  // (every entry written below)
  for (auto& p : v) p = pts[rng() % pts.size()];
  auto same = [&](uint32_t a, uint32_t b) { return v[a] == v[b]; };
  host::HistoryIndex index(v);
  uint32_t hist[dp::HIST_TRIS][3] = {};
  uint32_t head = 0;
  uint64_t count = 0;
  std::vector<host::HistoryIndex::Candidate> got(host::HistoryIndex::MAX_CANDIDATES);
  std::size_t total = 0;
  for (int step = 0; step < 3000; ++step) {
    const uint32_t op = rng() % 100;
    if (op < 2) {  // a new chunk
      index.clear();
      head = 0;
      count = 0;
      continue;
    }
    if (op < 70) {  // a push (several between queries, sometimes more than the ring holds)
      const int n = int(rng() % 3 == 0 ? rng() % 150 : 1);
      for (int i = 0; i < n; ++i) {
        for (int q = 0; q < 3; ++q) hist[head][q] = uint32_t(rng() % v.size());
        head = (head + 1) & uint32_t(dp::HIST_TRIS - 1);
        ++count;
      }
      continue;
    }
    const uint32_t x[3] = {uint32_t(rng() % v.size()), uint32_t(rng() % v.size()), uint32_t(rng() % v.size())};
    index.sync(hist, head, count);
    const int n = index.find(x, hist, head, got.data());
    // the scan: newest first, each edge (p, q) = (h[e], h[e+1]), the start's edge x[j] -> x[j+1]
    // running it the other way
    std::vector<host::HistoryIndex::Candidate> want;
    const uint64_t avail = count < uint64_t(dp::HIST_TRIS) ? count : uint64_t(dp::HIST_TRIS);
    for (uint32_t k = 0; k < avail; ++k) {
      const uint32_t* h = hist[(head - 1u - k) & uint32_t(dp::HIST_TRIS - 1)];
      for (uint32_t e = 0; e < 3; ++e)
        for (uint32_t j = 0; j < 3; ++j)
          if (same(x[j], h[(e + 1) % 3]) && same(x[(j + 1) % 3], h[e]))
            want.push_back({k, e, (3 - j) % 3, h[(e + 1) % 3], h[e], h[(e + 2) % 3], j});
    }
    REQUIRE(std::size_t(n) == want.size());
    for (int i = 0; i < n; ++i) {
      INFO("candidate " << i);
      CHECK(got[std::size_t(i)].k == want[std::size_t(i)].k);
      CHECK(got[std::size_t(i)].e == want[std::size_t(i)].e);
      CHECK(got[std::size_t(i)].r == want[std::size_t(i)].r);
      CHECK(got[std::size_t(i)].j == want[std::size_t(i)].j);
      CHECK(got[std::size_t(i)].a == want[std::size_t(i)].a);
      CHECK(got[std::size_t(i)].b == want[std::size_t(i)].b);
      CHECK(got[std::size_t(i)].o == want[std::size_t(i)].o);
    }
    total += want.size();
  }
  CHECK(total > 500);  // the queries did meet attached edges, twins among them
}

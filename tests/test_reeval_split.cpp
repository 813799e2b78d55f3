// A moving frame's local split written in place (host/encode.hpp SplitChildren): the children of
// the skipped triangles go into their parents' chunks, the strips running on into them, instead of
// ending at every skipped triangle and sending the children in chunks of their own.
#include <catch2/catch.hpp>

#include <algorithm>
#include <array>
#include <vector>

#include "host/encode.hpp"

using namespace ptp;

namespace {
using Tri = std::array<std::array<int32_t, 3>, 3>;

Tri rotated_least(Tri t) {  // the rotation of least order: one name per wound triangle
  Tri best = t;
  for (int m = 1; m < 3; ++m) best = std::min(best, Tri{t[m], t[(m + 1) % 3], t[(m + 2) % 3]});
  return best;
}

std::vector<Tri> sorted_triangles(const std::vector<Tri>& in) {
  std::vector<Tri> out;
  for (const Tri& t : in) out.push_back(rotated_least(t));
  std::sort(out.begin(), out.end());
  return out;
}

// n x n quads of side 8 on a gently curved sheet, two triangles each: quad (i, j) gives triangles
// 2q = (p00, p10, p01) and 2q + 1 = (p10, p11, p01), q = j n + i, sharing the diagonal p10-p01.
host::GridMesh sheet(int n) {
  host::GridMesh gm;
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) gm.v.push_back({8 * i, 8 * j, ((i - n / 2) * (i - n / 2) + (j - n / 2) * (j - n / 2)) / 4});
  const auto id = [n](int i, int j) { return uint32_t(j * (n + 1) + i); };
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      gm.tri.push_back({id(i, j), id(i + 1, j), id(i, j + 1)});
      gm.tri.push_back({id(i + 1, j), id(i + 1, j + 1), id(i, j + 1)});
    }
  return gm;
}

// The sheet's encoding options: its walk recorded in plan, in chunks of at most 256 triangles.
host::EncodeOptions planned_in_chunks(host::StripPlan* plan) {
  host::EncodeOptions eo;
  eo.plan = plan;
  eo.chunk_triangles = 256;
  eo.chunk_min_triangles = 64;
  return eo;
}

// Splits the diagonal of every `every`-th quad of a sheet at its midpoint (as a stretched pair
// would be): the two triangles are flagged in skip and four children take their place in ch.
void split_quads(host::GridMesh& gm, std::size_t every, std::vector<char>& skip, host::SplitChildren& ch) {
  const std::size_t nt = gm.tri.size();
  skip.assign(nt, 0);
  auto P = [&](uint32_t v) { return gm.v[v]; };
  for (std::size_t q = 0; q < nt / 2; q += every) {
    const auto a = gm.tri[2 * q], b = gm.tri[2 * q + 1];  // (p00, p10, p01), (p10, p11, p01)
    const uint32_t m = uint32_t(gm.v.size());
    gm.v.push_back({(P(a[1])[0] + P(a[2])[0]) / 2, (P(a[1])[1] + P(a[2])[1]) / 2, (P(a[1])[2] + P(a[2])[2]) / 2});
    skip[2 * q] = skip[2 * q + 1] = 1;
    ch.roots.push_back(uint32_t(2 * q));
    ch.tri.push_back({a[0], a[1], m});
    ch.tri.push_back({a[0], m, a[2]});
    ch.end.push_back(uint32_t(ch.tri.size()));
    ch.roots.push_back(uint32_t(2 * q + 1));
    ch.tri.push_back({b[0], b[1], m});
    ch.tri.push_back({m, b[1], b[2]});
    ch.end.push_back(uint32_t(ch.tri.size()));
  }
}
}  // namespace

TEST_CASE("a moving frame's split children are written in their parents' places", "[reeval][stream]") {
  const int n = 24;
  host::GridMesh gm = sheet(n);
  host::StripPlan plan;
  const host::EncodeOptions eo = planned_in_chunks(&plan);
  const host::EncodedStream before = host::encode(gm, eo);
  REQUIRE(plan.chunk_end.size() > 2);
  // Split the diagonal of every 7th quad at its midpoint: the two triangles are skipped and four
  // children take their place.
  const std::size_t nt = gm.tri.size();
  std::vector<char> skip;
  host::SplitChildren ch;
  split_quads(gm, 7, skip, ch);
  std::vector<Tri> want;
  auto P = [&](uint32_t v) { return gm.v[v]; };
  for (std::size_t t = 0; t < nt; ++t)
    if (!skip[t]) want.push_back({P(gm.tri[t][0]), P(gm.tri[t][1]), P(gm.tri[t][2])});
  for (const auto& t : ch.tri) want.push_back({P(t[0]), P(t[1]), P(t[2])});
  const dp::StreamFormat fmt = host::plan_format(gm, plan, eo.n_off);

  for (unsigned threads : {1u, 2u}) {
    INFO("threads " << threads);
    const host::EncodedStream in_place = host::encode_plan(gm, plan, fmt, &skip, threads, nullptr, &ch);
    REQUIRE_NOTHROW(host::validate_stream(in_place.view(), in_place.stats.strips, in_place.stats.triangles));
    // the same triangles, wound the same way
    CHECK(sorted_triangles(host::decode_triangles(in_place.view())) == sorted_triangles(want));
    CHECK(in_place.stats.triangles == want.size());
    // in the plan's chunks, with the bounds a decode gives
    CHECK(in_place.chunks.size() == plan.chunk_end.size());
    CHECK(host::chunk_bounds(in_place.view()) == in_place.bounds);

    // Against the skipped strips plus the children in chunks of their own: fewer strip starts and
    // fewer bits.
    const host::EncodedStream skipped = host::encode_plan(gm, plan, fmt, &skip, threads);
    host::GridMesh part;
    part.xf = gm.xf;
    std::vector<uint32_t> local(gm.v.size(), UINT32_MAX);
    for (const auto& t : ch.tri) {
      std::array<uint32_t, 3> lt;
      for (int k = 0; k < 3; ++k) {
        if (local[t[k]] == UINT32_MAX) {
          local[t[k]] = uint32_t(part.v.size());
          part.v.push_back(gm.v[t[k]]);
        }
        lt[k] = local[t[k]];
      }
      part.tri.push_back(lt);
    }
    host::EncodeOptions po;
    po.format = &fmt;
    const host::EncodedStream own = host::encode(part, po);
    const uint64_t strips_old = skipped.stats.strips + own.stats.strips;
    INFO("strips: in place " << in_place.stats.strips << ", skipped + own chunks " << strips_old << "; bits "
                             << in_place.stats.bits << " vs " << skipped.stats.bits + own.stats.bits);
    CHECK(in_place.stats.strips < strips_old);
    CHECK(in_place.stats.bits < skipped.stats.bits + own.stats.bits);
    CHECK(skipped.stats.triangles + own.stats.triangles == in_place.stats.triangles);
  }
  // Nothing skipped: the plan's stream as before, bit for bit.
  std::vector<char> none(nt, 0);
  const host::EncodedStream same = host::encode_plan(gm, plan, fmt, &none, 2, nullptr, &ch);
  const host::EncodedStream plain = host::encode_plan(gm, plan, fmt, nullptr, 2);
  CHECK(same.words == plain.words);
}

TEST_CASE("a moving frame's residual widths guessed: the histograms taken while encoding", "[reeval][stream]") {
  host::GridMesh gm = sheet(24);
  host::StripPlan plan;
  const host::EncodeOptions eo = planned_in_chunks(&plan);
  (void)host::encode(gm, eo);  // the plan, on the sheet before it moves
  REQUIRE(plan.chunk_end.size() > 2);
  // The vertices move (a frame later): a bump that changes the residuals' widths.
  for (std::size_t v = 0; v < gm.v.size(); ++v) gm.v[v][2] += int32_t((v * 2654435761u >> 7) % 9) * int32_t(v % 3);
  // Every 5th quad split at its diagonal's midpoint, as in the test above.
  std::vector<char> skip;
  host::SplitChildren ch;
  split_quads(gm, 5, skip, ch);
  const host::PlanHistogram want = host::plan_histogram(gm, plan);
  const dp::StreamFormat fmt = host::plan_format(gm, plan, eo.n_off);
  dp::StreamFormat wrong = fmt;
  wrong.res_w[0] = wrong.res_w[0] == 1 ? 2 : 1;  // a guess plan_format would not choose
  for (bool split : {false, true})
    for (unsigned threads : {1u, 2u}) {
      INFO("split " << split << ", threads " << threads);
      const std::vector<char>* sk = split ? &skip : nullptr;
      const host::SplitChildren* c = split ? &ch : nullptr;
      // the histograms taken while encoding (whatever the format) are plan_histogram's
      host::PlanHistogram got;
      (void)host::encode_plan(gm, plan, wrong, sk, threads, nullptr, c, &got);
      for (int w = 0; w < dp::N_RES_MAX + 2; ++w) {
        INFO("width " << w);
        CHECK(got.hist[w] == want.hist[w]);
        CHECK(got.reusable[w] == want.reusable[w]);
      }
      const host::EncodedStream ref = host::encode_plan(gm, plan, fmt, sk, threads, nullptr, c);
      for (const dp::StreamFormat* guess : {&fmt, static_cast<const dp::StreamFormat*>(&wrong)}) {
        bool again = false;
        const host::EncodedStream es = host::encode_plan_guessed(gm, plan, eo.n_off, *guess, sk, threads, nullptr, c, &again);
        CHECK(again == (guess == &wrong));
        CHECK(es.words == ref.words);
        CHECK(es.stats.bits == ref.stats.bits);
        CHECK(es.bounds == ref.bounds);
        CHECK(std::equal(es.fmt.res_w, es.fmt.res_w + dp::RES_CLASSES, fmt.res_w));
        CHECK(es.fmt.reuse_code == fmt.reuse_code);
      }
    }
  // the moved sheet's histograms are not all in one width (the test means something)
  int widths = 0;
  for (int w = 0; w < dp::N_RES_MAX + 2; ++w) widths += want.hist[w] > 0;
  CHECK(widths >= 3);
  CHECK(want.reusable[1] + want.reusable[2] + want.reusable[3] + want.reusable[4] > 0);
}

namespace {
// Bits [b, b + n) of a stream's payload, from bit 0 of the result.
std::vector<uint64_t> payload_bits(const host::EncodedStream& es, uint64_t b, uint64_t n) {
  std::vector<uint64_t> out((n + 63) / 64, 0);
  for (uint64_t i = 0; i < n; ++i)
    if ((es.words[(b + i) >> 6] >> ((b + i) & 63)) & 1u) out[i >> 6] |= uint64_t(1) << (i & 63);
  return out;
}
}  // namespace

TEST_CASE("a moving frame's culled chunks are not encoded: the rest bit for bit", "[reeval][stream][cull]") {
  host::GridMesh gm = sheet(32);
  host::StripPlan plan;
  const host::EncodeOptions eo = planned_in_chunks(&plan);
  (void)host::encode(gm, eo);
  REQUIRE(plan.chunk_end.size() >= 6);
  const std::size_t nc = plan.chunk_end.size();
  for (std::size_t v = 0; v < gm.v.size(); ++v) gm.v[v][2] += int32_t((v * 2654435761u >> 7) % 9) * int32_t(v % 3);
  std::vector<char> skip;
  host::SplitChildren ch;
  split_quads(gm, 173, skip, ch);  // a few splits: chunks with and without skipped triangles
  const host::PlanHistogram want = host::plan_histogram(gm, plan);
  const dp::StreamFormat fmt = host::plan_format(gm, plan, eo.n_off);
  // A test of no geometric meaning (any decision must do): by where the chunk's box starts.
  host::ChunkFilter filter;
  filter.test = [](const host::ChunkBounds& b) { return int(uint32_t(b.lo[0] / 8 + b.lo[1] / 8) % 3); };
  // guesses: none (every plain chunk walked first), all sent (every chunk encoded first), alternating
  std::vector<std::vector<char>> guesses = {{}, std::vector<char>(nc, 1), std::vector<char>(nc, 0)};
  for (std::size_t c = 0; c < nc; c += 2) guesses[2][c] = 1;
  for (bool split : {false, true})
    for (unsigned threads : {1u, 2u}) {
      INFO("split " << split << ", threads " << threads);
      const std::vector<char>* sk = split ? &skip : nullptr;
      const host::SplitChildren* c = split ? &ch : nullptr;
      const host::EncodedStream ref = host::encode_plan(gm, plan, fmt, sk, threads, nullptr, c);
      REQUIRE(ref.chunks.size() == nc);
      // the chunks the test sends are the unfiltered stream's bit for bit (and their bounds); the
      // others are counted, by reason, chunks with skipped triangles too
      std::vector<std::size_t> sent;
      host::DroppedChunks dropped;
      std::size_t with_skip = 0;
      for (std::size_t p = 0; p < nc; ++p) {
        bool plain = true;
        for (std::size_t q = p ? plan.chunk_tri_end[p - 1] : 0; sk && q < plan.chunk_tri_end[p]; ++q)
          plain = plain && !skip[plan.tri[q]];
        const int why = filter.test(ref.bounds[p]);
        with_skip += !plain && why;
        if (!why) {
          sent.push_back(p);
          continue;
        }
        ++dropped.chunks[why - 1];
        dropped.triangles[why - 1] += ref.chunks[p].triangles;
      }
      REQUIRE(!sent.empty());
      REQUIRE(sent.size() < nc);
      if (split) CHECK(with_skip > 0);  // a dropped chunk with a split in it
      std::vector<uint64_t> first_words;
      for (const std::vector<char>& guess : guesses) {
        INFO("guess " << guess.size() << (guess.empty() || guess[1] ? "" : " alternating"));
        filter.likely_sent = guess;
        host::PlanHistogram got;
        const host::EncodedStream es = host::encode_plan(gm, plan, fmt, sk, threads, nullptr, c, &got, &filter);
        for (int w = 0; w < dp::N_RES_MAX + 2; ++w) {  // the histograms are the whole plan's
          CHECK(got.hist[w] == want.hist[w]);
          CHECK(got.reusable[w] == want.reusable[w]);
        }
        REQUIRE(es.chunks.size() == sent.size());
        for (std::size_t i = 0; i < sent.size(); ++i) {
          const dp::ChunkEntry &a = es.chunks[i], &b = ref.chunks[sent[i]];
          CHECK(a.strips == b.strips);
          CHECK(a.triangles == b.triangles);
          CHECK(es.bounds[i] == ref.bounds[sent[i]]);
          CHECK(payload_bits(es, a.bit, es.bounds[i].bits) == payload_bits(ref, b.bit, ref.bounds[sent[i]].bits));
        }
        for (int r = 0; r < 2; ++r) {
          CHECK(es.dropped.chunks[r] == dropped.chunks[r]);
          CHECK(es.dropped.triangles[r] == dropped.triangles[r]);
        }
        CHECK(es.stats.triangles + es.dropped.total_triangles() == ref.stats.triangles);
        CHECK(host::chunk_bounds(es.view()) == es.bounds);  // the stream decodes to what it says
        // the guess changes the work, not the stream
        if (first_words.empty()) first_words = es.words;
        CHECK(es.words == first_words);
        if (guess.size() == nc && guess[1]) CHECK(es.dropped.walked_sent == 0);
        if (guess.empty()) CHECK(es.dropped.rewound == with_skip);
      }
      // a wrong guess of the widths: encoded again, filtered the same
      dp::StreamFormat wrong = fmt;
      wrong.res_w[0] = wrong.res_w[0] == 1 ? 2 : 1;
      bool again = false;
      const host::EncodedStream guessed =
          host::encode_plan_guessed(gm, plan, eo.n_off, wrong, sk, threads, nullptr, c, &again, &filter);
      CHECK(again);
      CHECK(guessed.words == first_words);
    }
}

TEST_CASE("a moving frame re-uses the prepared strip starts: the same stream bit for bit", "[reeval][stream]") {
  // The prepared encoding records each chunk's strip starts and the history index's candidates
  // for them (StartTraces); a later encoding of the plan over moved vertices takes them while its
  // starts fall where they were. Against the same encoding without them: unmoved, moved a little
  // (the same restarts), moved far at a few vertices (restarts where there were none, and none
  // where there were), with split triangles, and with two vertices on one grid point.
  const int n = 24;
  host::GridMesh gm = sheet(n);
  host::StripPlan plan;
  host::StartTraces starts;
  host::EncodeOptions eo = planned_in_chunks(&plan);
  eo.starts = &starts;
  const host::EncodedStream prepared = host::encode(gm, eo);
  REQUIRE(starts.chunk.size() == plan.chunk_end.size());
  std::size_t recorded = 0, cands = 0;
  for (const host::ChunkStarts& c : starts.chunk) {
    CHECK(c.valid);
    REQUIRE(c.cand_end.size() == c.op.size());
    recorded += c.op.size();
    cands += c.cand.size();
    for (std::size_t s = 0; s < c.op.size(); ++s) {  // each at a plan start or a step
      REQUIRE(c.op[s] < plan.ops.size());
      if (s) CHECK(c.op[s] > c.op[s - 1]);
    }
  }
  CHECK(recorded == prepared.stats.strips);  // every start written, one per strip
  CHECK(cands > 0);                          // (attached starts had candidates)
  const std::size_t nv0 = gm.v.size();
  auto moved = [&](uint32_t seed, int32_t amp, std::size_t far_every) {
    host::GridMesh m = gm;
    uint32_t r = seed;
    for (std::size_t v = 0; v < nv0; ++v) {
      r = r * 1664525u + 1013904223u;
      m.v[v][2] += int32_t(r >> 28) % (amp + 1);
      if (far_every && v % far_every == 3) m.v[v][2] += 4000;
    }
    return m;
  };
  for (int kase = 0; kase < 5; ++kase) {
    INFO("case " << kase);
    host::GridMesh m = kase == 0 ? gm : kase == 1 ? moved(7, 1, 0) : moved(11, 3, 37);
    std::vector<char> skip;
    host::SplitChildren ch;
    if (kase == 3) split_quads(m, 9, skip, ch);
    if (kase == 4) m.v[40] = m.v[41];  // coordinate twins (neighbours on the sheet)
    const std::vector<char>* sk = kase == 3 ? &skip : nullptr;
    const host::SplitChildren* c = kase == 3 ? &ch : nullptr;
    dp::StreamFormat fmt = host::plan_format(m, plan, eo.n_off);
    // (the prepared residual widths, as a moving frame guesses them: the far moves do not fit)
    std::copy(prepared.fmt.res_w, prepared.fmt.res_w + dp::RES_CLASSES, fmt.res_w);
    fmt.reuse_code = prepared.fmt.reuse_code;
    for (unsigned threads : {1u, 2u}) {
      INFO("threads " << threads);
      const host::EncodedStream want = host::encode_plan(m, plan, fmt, sk, threads, nullptr, c);
      const host::EncodedStream got = host::encode_plan(m, plan, fmt, sk, threads, nullptr, c, nullptr, nullptr, &starts);
      if (kase == 2) CHECK(want.stats.restarts_offset > 0);
      REQUIRE(got.stats.bits == want.stats.bits);
      CHECK(got.words == want.words);
      REQUIRE(got.chunks.size() == want.chunks.size());
      for (std::size_t q = 0; q < got.chunks.size(); ++q) {
        CHECK(got.chunks[q].bit == want.chunks[q].bit);
        CHECK(got.bounds[q] == want.bounds[q]);
      }
      CHECK(got.stats.attached_starts == want.stats.attached_starts);
    }
  }
  // A recording with twins leaves their chunk out.
  host::GridMesh tw = gm;
  tw.v[40] = tw.v[41];
  host::StartTraces twinned;
  (void)host::encode_plan(tw, plan, host::plan_format(tw, plan, eo.n_off), nullptr, 1, nullptr, nullptr, nullptr, nullptr,
                          nullptr, &twinned);
  std::size_t invalid = 0;
  for (const host::ChunkStarts& c : twinned.chunk) invalid += !c.valid;
  CHECK(invalid >= 1);
  CHECK(invalid < twinned.chunk.size());
}

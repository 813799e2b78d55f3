#include "host/occlusion.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "models/util/error.hpp"

namespace ptp::host {

namespace {
double since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}
}  // namespace

uint64_t DepthPyramid::cells() const {
  uint64_t n = 0;
  for (const auto& l : t) n += l.size();
  return n;
}

DepthPyramid build_pyramid(const FrameBuffer& fb) {
  DepthPyramid p;
  p.t_shift = fb.t_shift;
  const int w0 = fb.ws(), h0 = fb.hs();
  if (w0 <= 0 || h0 <= 0) return p;
  p.w.push_back(w0);
  p.h.push_back(h0);
  p.t.emplace_back(std::size_t(w0) * std::size_t(h0));
  for (std::size_t i = 0; i < fb.key.size(); ++i) p.t[0][i] = dp::fb_key_t(fb.key[i]);
  while (p.w.back() > 1 || p.h.back() > 1) {
    const int pw = p.w.back(), ph = p.h.back();
    const int w = (pw + 1) / 2, h = (ph + 1) / 2;
    std::vector<uint32_t> next(std::size_t(w) * std::size_t(h));
    const std::vector<uint32_t>& prev = p.t.back();
    for (int r = 0; r < h; ++r)
      for (int c = 0; c < w; ++c) {
        uint32_t m = 0;
        for (int dr = 0; dr < 2; ++dr)
          for (int dc = 0; dc < 2; ++dc) {
            const int rr = 2 * r + dr, cc = 2 * c + dc;
            if (rr < ph && cc < pw) m = std::max(m, prev[std::size_t(rr) * pw + cc]);
          }
        next[std::size_t(r) * w + c] = m;
      }
    p.w.push_back(w);
    p.h.push_back(h);
    p.t.push_back(std::move(next));
  }
  return p;
}

namespace {
// Cells per side of a query rectangle (the level's cells are at least side / QUERY_CELLS): finer
// levels follow the occluders' outline more closely, at up to (QUERY_CELLS + 1)^2 reads per test.
// (Sibenik from outside, the previous frame's pyramid: 35.5 % of the triangles sent at 2 cells,
// 20.4 % at 32, 20.1 % with every sample read.)
constexpr int QUERY_CELLS = 32;
}  // namespace

uint32_t DepthPyramid::max_t(int c0, int r0, int c1, int r1) const {
  if (empty() || c1 < c0 || r1 < r0) return 0;
  const int side = std::max(c1 - c0 + 1, r1 - r0 + 1);
  // the finest level whose cells are at least half the side: the rectangle spans <= 3 cells per axis
  int lv = 0;
  while (lv + 1 < int(t.size()) && (QUERY_CELLS << lv) < side) ++lv;
  const int a0 = c0 >> lv, a1 = c1 >> lv, b0 = r0 >> lv, b1 = r1 >> lv;
  uint32_t m = 0;
  for (int r = b0; r <= b1; ++r)
    for (int c = a0; c <= a1; ++c) m = std::max(m, t[std::size_t(lv)][std::size_t(r) * w[std::size_t(lv)] + c]);
  return m;
}

ChunkFootprint chunk_footprint(const ChunkBounds& b, const dp::FrameRegs& g) {
  ChunkFootprint f;
  // Least |r|^2 over the box: r = V * 2^frac - h per axis, the interval's value nearest 0. Every
  // vertex the processor forms (strip vertices and the splitter's floor-interpolated children) has
  // r inside the box's intervals, so every t it writes is at least this one shifted.
  constexpr int64_t ONE = int64_t(1) << dp::R.frac_bits;
  for (int q = 0; q < 3; ++q) {
    const int64_t lo = int64_t(b.lo[q]) * ONE - g.h[q], hi = int64_t(b.hi[q]) * ONE - g.h[q];
    const int64_t near = lo > 0 ? lo : (hi < 0 ? -hi : 0);
    f.min_r2 += (unsigned __int128)(__int128(near) * __int128(near));
  }
  // Screen rectangle: the ray index N = ceil(d / l + 1/2) of every point the processor uses (strip
  // vertices, and the children's exact points of the parent's plane, whose d / l lies between the
  // vertices') lies between the box corners' extremes of d / l, as d / l is linear-fractional and
  // l > 0 over the box. The corners' d and l come from stage 1 itself. A corner with l below
  // 2^20 (or before the near limit) gives the whole screen.
  const int64_t l_min = std::max<int64_t>(g.l_near, int64_t(1) << 20);
  double zmin = 1e300, zmax = -1e300, ymin = 1e300, ymax = -1e300;
  bool whole = false;
  for (int i = 0; i < 8 && !whole; ++i) {
    const int32_t v[3] = {(i & 1) ? b.hi[0] : b.lo[0], (i & 2) ? b.hi[1] : b.lo[1], (i & 4) ? b.hi[2] : b.lo[2]};
    const dp::VertexState s = dp::stage1(g, v);
    if (s.l < l_min) {
      whole = true;
      break;
    }
    const double z = double(s.d_z) / double(s.l), y = double(s.d_y) / double(s.l);
    zmin = std::min(zmin, z);
    zmax = std::max(zmax, z);
    ymin = std::min(ymin, y);
    ymax = std::max(ymax, y);
  }
  const int ws = 2 * g.half_w, hs = 2 * g.half_h;
  if (whole) {
    f.on_screen = ws > 0 && hs > 0;
    f.c0 = 0, f.r0 = 0, f.c1 = ws - 1, f.r1 = hs - 1;
    return f;
  }
  constexpr double LIM = 1e7;  // far beyond any screen index; keeps the conversions defined
  // (the floor of l moves d / l by at most |d / l| / l < 2^15 * 2^-20 at a vertex and at a corner:
  // 1/8 of an index covers both and the double division)
  constexpr double SLACK = 0.125;
  auto index = [&](double x) { return int64_t(std::ceil(std::clamp(x, -LIM, LIM) + 0.5)); };
  // The written ray is the least index of a (child) triangle whose indices differ (eq. 7), so it
  // lies in [N(min), N(max) - 1] per axis; column = N_z - 1 + W_s/2, row = H_s/2 - N_y
  // (datapath's fb_address).
  const int64_t c0 = index(zmin - SLACK) - 1 + g.half_w, c1 = index(zmax + SLACK) - 2 + g.half_w;
  const int64_t r0 = int64_t(g.half_h) - (index(ymax + SLACK) - 1), r1 = int64_t(g.half_h) - index(ymin - SLACK);
  f.c0 = int(std::max<int64_t>(c0, 0));
  f.c1 = int(std::min<int64_t>(c1, ws - 1));
  f.r0 = int(std::max<int64_t>(r0, 0));
  f.r1 = int(std::min<int64_t>(r1, hs - 1));
  f.on_screen = f.c0 <= f.c1 && f.r0 <= f.r1;
  return f;
}

uint32_t chunk_t_lower(const ChunkFootprint& f, int t_shift) {
  const unsigned __int128 t = f.min_r2 >> (2 * dp::R.frac_bits + std::max(0, t_shift));
  return t > dp::T_MAX ? dp::T_MAX : uint32_t(t);
}

bool chunk_behind(const ChunkFootprint& f, int t_shift, const DepthPyramid& p) {
  if (!f.on_screen) return true;  // it reaches no sample
  if (p.empty()) return false;
  return chunk_t_lower(f, t_shift) > p.max_t(f.c0, f.r0, f.c1, f.r1);
}

const ChunkFootprint& TwoPassPlan::footprint(std::size_t i, uint32_t p) {
  if (!have_[i][p]) {
    fp_[i][p] = chunk_footprint(draws_[i].es->bounds[draws_[i].culled->index[p]], *draws_[i].regs);
    have_[i][p] = 1;
    ++stats_.footprints;
  }
  return fp_[i][p];
}

TwoPassPlan::TwoPassPlan(std::vector<OcclusionDraw> draws, const DepthPyramid* previous, const OcclusionOptions& opt)
    : draws_(std::move(draws)) {
  const auto t0 = std::chrono::steady_clock::now();
  const std::size_t n = draws_.size();
  fp_.resize(n);
  have_.resize(n);
  gfp_.resize(n);
  deferred_.resize(n);
  pass1_.resize(n);
  pass2_.resize(n);
  stats_.enabled = opt.enabled;
  // Per culled chunk: where it goes.
  enum : char { PASS1 = 0, DEFER = 1, NOWHERE = 2 };  // NOWHERE: reaches no sample
  std::vector<std::vector<char>> where(n);
  for (std::size_t i = 0; i < n; ++i) {
    const OcclusionDraw& d = draws_[i];
    if (d.culled->index.size() != d.culled->chunks.size()) throw Error("internal: culled stream without chunk indices");
    const uint32_t m = uint32_t(d.culled->chunks.size());
    where[i].assign(m, PASS1);
    if (!opt.enabled) continue;
    fp_[i].resize(m);
    have_[i].assign(m, 0);
    // Groups of GROUP consecutive chunks (the encoder grows chunks next to each other, so a group
    // is a compact piece of surface): the union of their boxes. A group's least t is at most each
    // member's and its rectangle holds each member's, so a group behind the pyramid has every
    // member behind it; only the members of the other groups are tested one by one.
    for (uint32_t g = 0; g * GROUP < m; ++g) {
      ChunkBounds u = d.es->bounds[d.culled->index[g * GROUP]];
      for (uint32_t p = g * GROUP + 1; p < std::min(m, (g + 1) * GROUP); ++p) {
        const ChunkBounds& b = d.es->bounds[d.culled->index[p]];
        for (int q = 0; q < 3; ++q) {
          u.lo[q] = std::min(u.lo[q], b.lo[q]);
          u.hi[q] = std::max(u.hi[q], b.hi[q]);
        }
      }
      gfp_[i].push_back(chunk_footprint(u, *d.regs));
      ++stats_.footprints;
    }
  }
  auto bits_of = [&](std::size_t i, uint32_t p) { return draws_[i].es->bounds[draws_[i].culled->index[p]].bits; };
  if (opt.enabled) {
    const bool prev = previous && !previous->empty() && !draws_.empty() &&
                      previous->w[0] == 2 * draws_[0].regs->half_w && previous->h[0] == 2 * draws_[0].regs->half_h;
    stats_.previous = prev;
    if (prev) {
      // The previous frame's t is in its own scale; bring the draw's shift to it (pass 1 is a guess:
      // pass 2 corrects it).
      int shift0 = 0;
      for (const OcclusionDraw& d : draws_) shift0 = std::max(shift0, d.regs->t_shift);
      for (std::size_t i = 0; i < n; ++i) {
        const int sh = draws_[i].regs->t_shift + (previous->t_shift - shift0);
        const uint32_t m = uint32_t(where[i].size());
        for (uint32_t g = 0; g < gfp_[i].size(); ++g) {
          const uint32_t p0 = g * GROUP, p1 = std::min(m, p0 + GROUP);
          ++stats_.chunk_tests;
          if (chunk_behind(gfp_[i][g], sh, *previous)) {
            for (uint32_t p = p0; p < p1; ++p) where[i][p] = DEFER;
            continue;
          }
          for (uint32_t p = p0; p < p1; ++p) {
            const ChunkFootprint& f = footprint(i, p);
            if (!f.on_screen) {
              where[i][p] = NOWHERE;
              continue;
            }
            ++stats_.chunk_tests;
            if (chunk_behind(f, sh, *previous)) where[i][p] = DEFER;
          }
        }
      }
    } else {
      // First frame or cut: the nearest groups of chunks (least |r|^2 over the box) up to
      // first_pass_share of the triangles.
      std::vector<std::pair<unsigned __int128, std::pair<std::size_t, uint32_t>>> order;
      uint64_t total = 0;
      for (std::size_t i = 0; i < n; ++i) {
        for (const dp::ChunkEntry& ch : draws_[i].culled->chunks) total += ch.triangles;
        for (uint32_t g = 0; g < gfp_[i].size(); ++g)
          if (gfp_[i][g].on_screen) order.push_back({gfp_[i][g].min_r2, {i, g}});
        for (char& w : where[i]) w = DEFER;
      }
      std::sort(order.begin(), order.end());
      const double budget = opt.first_pass_share * double(total);
      uint64_t acc = 0;
      for (const auto& e : order) {
        const std::size_t i = e.second.first;
        const uint32_t g = e.second.second, m = uint32_t(where[i].size());
        uint64_t tri = 0;
        for (uint32_t p = g * GROUP; p < std::min(m, (g + 1) * GROUP); ++p) tri += draws_[i].culled->chunks[p].triangles;
        if (acc > 0 && double(acc + tri) > budget) break;
        acc += tri;
        for (uint32_t p = g * GROUP; p < std::min(m, (g + 1) * GROUP); ++p)
          where[i][p] = footprint(i, p).on_screen ? PASS1 : NOWHERE;
      }
    }
    // A second pass costs a read-back of the frame buffer and a wait for it: defer only when the
    // deferred chunks' bytes are at least readback_factor times that read-back.
    uint64_t deferred_bits = 0;
    for (std::size_t i = 0; i < n; ++i)
      for (uint32_t p = 0; p < where[i].size(); ++p)
        if (where[i][p] == DEFER) deferred_bits += bits_of(i, p);
    if (double(deferred_bits) / 8.0 < opt.readback_factor * double(opt.readback_bytes)) {
      stats_.second_pass_declined = deferred_bits > 0;
      for (auto& w : where)
        for (char& x : w) x = x == DEFER ? char(PASS1) : x;
    }
  }
  for (std::size_t i = 0; i < n; ++i) {  // stream order within each pass
    const CulledStream& cs = *draws_[i].culled;
    for (uint32_t p = 0; p < where[i].size(); ++p) {
      const dp::ChunkEntry& ch = cs.chunks[p];
      if (where[i][p] == PASS1) {
        pass1_[i].push_back(ch);
        ++stats_.chunks_pass1;
        stats_.triangles_pass1 += ch.triangles;
        stats_.strips_pass1 += ch.strips;
        stats_.bits_pass1 += bits_of(i, p);
      } else if (where[i][p] == DEFER) {
        deferred_[i].push_back(p);
        ++stats_.chunks_deferred;
      } else {
        ++stats_.chunks_occluded;
        stats_.triangles_occluded += ch.triangles;
        stats_.bits_occluded += bits_of(i, p);
      }
    }
  }
  stats_.host_seconds += since(t0);
}

void TwoPassPlan::plan_second_pass(const FrameBuffer& after_pass1) {
  if (!needs_second_pass()) return;
  const auto t0 = std::chrono::steady_clock::now();
  const DepthPyramid pyr = build_pyramid(after_pass1);
  stats_.pyramid_cells = pyr.cells();
  stats_.second_pass = true;
  for (std::size_t i = 0; i < draws_.size(); ++i) {
    const OcclusionDraw& d = draws_[i];
    const std::vector<uint32_t>& def = deferred_[i];
    for (std::size_t k = 0; k < def.size();) {
      // the deferred members of one group (deferred_ is in stream order)
      const uint32_t g = def[k] / GROUP;
      std::size_t e = k;
      while (e < def.size() && def[e] / GROUP == g) ++e;
      ++stats_.chunk_tests;
      const bool group_behind = chunk_behind(gfp_[i][g], d.regs->t_shift, pyr);
      for (; k < e; ++k) {
        const uint32_t p = def[k];
        const dp::ChunkEntry& ch = d.culled->chunks[p];
        const uint64_t bits = d.es->bounds[d.culled->index[p]].bits;
        bool behind = group_behind;
        if (!behind) {
          ++stats_.chunk_tests;
          behind = chunk_behind(footprint(i, p), d.regs->t_shift, pyr);
        }
        if (behind) {
          ++stats_.chunks_occluded;
          stats_.triangles_occluded += ch.triangles;
          stats_.bits_occluded += bits;
        } else {
          pass2_[i].push_back(ch);
          ++stats_.chunks_pass2;
          stats_.triangles_pass2 += ch.triangles;
          stats_.strips_pass2 += ch.strips;
          stats_.bits_pass2 += bits;
        }
      }
    }
  }
  stats_.host_seconds += since(t0);
}

double modelled_host_seconds(const OcclusionStats& s, uint64_t samples, uint64_t merges) {
  if (!s.enabled) return 0.0;
  // One core of this machine (perf, sibenik from outside at 1024x768: about 50 ms of CPU a frame
  // for 21k groups, ~0.1 M footprints and tests and three 1 M-cell pyramids).
  constexpr double NS_FOOTPRINT = 200.0, NS_TEST = 100.0, NS_CELL = 4.0, NS_MERGE = 1.0;
  const double cells = double(s.pyramid_cells) + 4.0 / 3.0 * double(samples);  // + the next frame's
  return 1e-9 * (NS_FOOTPRINT * double(s.footprints) + NS_TEST * double(s.chunk_tests) + NS_CELL * cells +
                 NS_MERGE * double(samples) * double(merges > 0 ? merges - 1 : 0));
}

dp::StreamView TwoPassPlan::view(std::size_t i, int pass) const {
  const EncodedStream& es = *draws_[i].es;
  const std::vector<dp::ChunkEntry>& c = pass == 1 ? pass1_[i] : pass2_[i];
  return {es.words.data(), es.stats.bits, es.fmt, c.data(), uint64_t(c.size())};
}

}  // namespace ptp::host

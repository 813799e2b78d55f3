#include "host/cull.hpp"

#include <algorithm>
#include <cmath>

#include <glm/geometric.hpp>

#include "models/util/error.hpp"

namespace ptp::host {

CullStats& CullStats::operator+=(const CullStats& o) {
  chunks += o.chunks;
  chunks_sent += o.chunks_sent;
  chunks_frustum += o.chunks_frustum;
  chunks_backface += o.chunks_backface;
  triangles += o.triangles;
  triangles_sent += o.triangles_sent;
  triangles_frustum += o.triangles_frustum;
  triangles_backface += o.triangles_backface;
  strips_sent += o.strips_sent;
  chunks_unencoded += o.chunks_unencoded;
  triangles_unencoded += o.triangles_unencoded;
  bits += o.bits;
  bits_sent += o.bits_sent;
  backface_applied = backface_applied || o.backface_applied;
  return *this;
}

namespace {
// Margin of the side planes in sub-samples: far more than the fixed-point error of a vertex's
// screen position (docs/conventions.md), so no triangle that reaches a ray is dropped.
constexpr double SIDE_MARGIN = 2.0;
}  // namespace

bool chunk_outside_frustum(const ChunkBounds& b, const Frame& fr, double near_grid) {
  // Corners of the box relative to h, in grid units.
  glm::dvec3 r[8];
  for (int i = 0; i < 8; ++i)
    for (int q = 0; q < 3; ++q) r[i][q] = double((i >> q) & 1 ? b.hi[q] : b.lo[q]) - fr.h_o[q];
  const double az = (0.5 * fr.ws + SIDE_MARGIN) * fr.p_sub, ay = (0.5 * fr.hs + SIDE_MARGIN) * fr.p_sub;
  // Half-spaces that hold no ray of the grid: beyond a side plane, or before the near plane. The box
  // is convex, so all corners in one half-space put every vertex of the chunk there.
  auto all = [&](auto&& outside) {
    for (const glm::dvec3& p : r)
      if (!outside(p)) return false;
    return true;
  };
  if (all([&](const glm::dvec3& p) { return glm::dot(p, fr.f_o) < near_grid; })) return true;
  if (all([&](const glm::dvec3& p) { return glm::dot(p, fr.z_o) - az * glm::dot(p, fr.f_o) > 0.0; })) return true;
  if (all([&](const glm::dvec3& p) { return -glm::dot(p, fr.z_o) - az * glm::dot(p, fr.f_o) > 0.0; })) return true;
  if (all([&](const glm::dvec3& p) { return glm::dot(p, fr.y_o) - ay * glm::dot(p, fr.f_o) > 0.0; })) return true;
  if (all([&](const glm::dvec3& p) { return -glm::dot(p, fr.y_o) - ay * glm::dot(p, fr.f_o) > 0.0; })) return true;
  return false;
}

bool chunk_faces_away(const ChunkBounds& b, const Frame& fr, int orientation) {
  if (orientation == 0 || b.cos_half <= -1.f) return false;
  glm::dvec3 a(b.axis[0], b.axis[1], b.axis[2]);
  const double al = glm::length(a);
  if (!(al > 0.0)) return false;
  a *= double(orientation) / al;
  const double theta = std::acos(std::clamp(double(b.cos_half), -1.0, 1.0));
  // g(p) = min over the cone's normals n of (p - h).n is a minimum of linear functions of p, hence
  // concave, so its minimum over the box is at a corner: the chunk faces away from h everywhere iff
  // at every corner the angle between (p - h) and the axis plus the half angle stays below 90°.
  // A small angular margin covers the rounding of the stored cone.
  constexpr double MARGIN = 1e-4;  // radians
  for (int i = 0; i < 8; ++i) {
    glm::dvec3 p;
    for (int q = 0; q < 3; ++q) p[q] = double((i >> q) & 1 ? b.hi[q] : b.lo[q]) - fr.h_o[q];
    const double pl = glm::length(p);
    if (!(pl > 0.0)) return false;
    const double phi = std::acos(std::clamp(glm::dot(p, a) / pl, -1.0, 1.0));
    if (!(phi + theta + MARGIN < 0.5 * M_PI)) return false;
  }
  return true;
}

ChunkCull::ChunkCull(const Frame& f, double near_world, const CullOptions& opt, bool closed, int orient)
    : fr(f), near_grid(near_world / f.xf.delta_l), frustum(opt.frustum), facing(opt.backface && closed && orient != 0),
      orientation(orient) {}

int ChunkCull::test(const ChunkBounds& b) const {
  if (frustum && chunk_outside_frustum(b, fr, near_grid)) return DroppedChunks::FRUSTUM;
  if (facing && chunk_faces_away(b, fr, orientation)) return DroppedChunks::FACING;
  return 0;
}

CulledStream cull_chunks(const EncodedStream& es, const Frame& fr, double near_world, const CullOptions& opt) {
  if (es.bounds.size() != es.chunks.size()) throw Error("internal: stream without chunk bounds");
  CulledStream out;
  CullStats& s = out.stats;
  const ChunkCull cull(fr, near_world, opt, es.closed, es.orientation);
  s.backface_applied = cull.facing;
  s.chunks = es.chunks.size() + es.dropped.total_chunks();
  s.bits = es.stats.bits;
  s.chunks_frustum = es.dropped.chunks[0];
  s.chunks_backface = es.dropped.chunks[1];
  s.triangles = s.triangles_frustum = es.dropped.triangles[0];
  s.triangles += s.triangles_backface = es.dropped.triangles[1];
  s.chunks_unencoded = es.dropped.total_chunks();
  s.triangles_unencoded = es.dropped.total_triangles();
  out.chunks.reserve(es.chunks.size());
  for (std::size_t c = 0; c < es.chunks.size(); ++c) {
    const dp::ChunkEntry& ch = es.chunks[c];
    const ChunkBounds& b = es.bounds[c];
    s.triangles += ch.triangles;
    const int why = cull.test(b);
    if (why == DroppedChunks::FRUSTUM) {
      ++s.chunks_frustum;
      s.triangles_frustum += ch.triangles;
      continue;
    }
    if (why == DroppedChunks::FACING) {
      ++s.chunks_backface;
      s.triangles_backface += ch.triangles;
      continue;
    }
    out.chunks.push_back(ch);
    out.index.push_back(uint32_t(c));
    ++s.chunks_sent;
    s.triangles_sent += ch.triangles;
    s.strips_sent += ch.strips;
    s.bits_sent += b.bits;
  }
  return out;
}

}  // namespace ptp::host

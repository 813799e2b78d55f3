#pragma once
// Skipping what a frame does not need, on the host, before the bus (issue 8): whole chunks of the
// encoded stream are left out when no triangle in them can write a sample. Two tests, each
// conservative in its own sense (docs/stream.md "Culling"):
//  - frustum: the chunk's grid bounding box lies entirely outside one side plane of the ray grid
//    (widened by two sub-samples) or entirely before the near plane. Every triangle of such a chunk
//    is off screen or culled by the processor's near test anyway, so the frame buffer is the same.
//  - facing: on a closed, consistently wound surface, every normal in the chunk's cone faces away
//    from h at every point of the chunk's bounding sphere. Such triangles are hidden behind the
//    front of the surface, but the processor's bounding-box test (eq. 7) may let a back face claim
//    a silhouette sample, so this test can change samples at silhouettes (counted, measured).
#include <cstdint>
#include <vector>

#include "host/camera.hpp"
#include "host/encode.hpp"

namespace ptp::host {

struct CullOptions {
  bool frustum = true;
  bool backface = true;  // applied only to closed streams with a known orientation
};

struct CullStats {
  uint64_t chunks = 0, chunks_sent = 0, chunks_frustum = 0, chunks_backface = 0;
  uint64_t triangles = 0, triangles_sent = 0, triangles_frustum = 0, triangles_backface = 0;
  // Of the culled: those the host left out before encoding them (EncodedStream::dropped; their bits
  // are in neither `bits` nor `bits_sent`).
  uint64_t chunks_unencoded = 0, triangles_unencoded = 0;
  uint64_t strips_sent = 0;
  uint64_t bits = 0, bits_sent = 0;
  bool backface_applied = false;  // the stream is closed and oriented, and facing culling was on
  uint64_t bytes() const { return (bits + 7) / 8; }
  uint64_t bytes_sent() const { return (bits_sent + 7) / 8; }
  CullStats& operator+=(const CullStats& o);
};

// The chunks of a stream that a frame needs, in stream order.
struct CulledStream {
  std::vector<dp::ChunkEntry> chunks;
  std::vector<uint32_t> index;  // each sent chunk's position in the stream (its ChunkBounds)
  CullStats stats;
  dp::StreamView view(const EncodedStream& es) const {
    return {es.words.data(), es.stats.bits, es.fmt, chunks.data(), uint64_t(chunks.size())};
  }
};

// The two tests of one frame on one stream's chunks (cull_chunks; and a moving surface's frame before
// it encodes a chunk, host/uts_reeval.hpp). near_world: the frame's near distance
// (FrameOptions::near), world units; closed, orientation: the stream's (facing only when closed and
// oriented).
struct ChunkCull {
  ChunkCull(const Frame& fr, double near_world, const CullOptions& opt, bool closed, int orientation);
  // 0: sent; DroppedChunks::FRUSTUM or FACING: culled, and by which test.
  int test(const ChunkBounds& b) const;
  Frame fr;
  double near_grid = 0.0;
  bool frustum = true, facing = false;
  int orientation = 0;
};

// The stream's chunks the frame needs; the chunks the stream's encoder dropped already (es.dropped)
// are counted as culled by their test.
CulledStream cull_chunks(const EncodedStream& es, const Frame& fr, double near_world, const CullOptions& opt);

// The individual tests, for tests and tools: true when the chunk cannot write a sample / faces
// away from h everywhere.
bool chunk_outside_frustum(const ChunkBounds& b, const Frame& fr, double near_grid);
bool chunk_faces_away(const ChunkBounds& b, const Frame& fr, int orientation);

}  // namespace ptp::host

#pragma once
// From a refined mesh to the processor's input: quantisation to the object grid (eq. 17),
// generalized triangle strips over the mesh's connectivity, and the offset encoding of eq. (2)
// (bit layout: docs/stream.md). The host keeps and streams only the encoded form.
#include <array>
#include <cstdint>
#include <vector>

#include "host/camera.hpp"
#include "host/mesh.hpp"
#include "hw/datapath/decoder.hpp"

namespace ptp::host {

// The mesh on the object grid: integer vertices, triangles in the mesh's winding.
struct GridMesh {
  std::vector<std::array<int32_t, 3>> v;
  std::vector<std::array<uint32_t, 3>> tri;
  ObjectTransform xf;                // grid → world
  double quant_max_error = 0.0;      // max vertex displacement, world units
  double quant_rms_error = 0.0;
  double radius = 0.0;               // world radius about xf.origin holding every vertex
};

// Quantises about the mesh's bounding-box centre with grid step delta_l. Throws ptp::Error when a
// coordinate does not fit the 24-bit vertex format.
GridMesh quantize_mesh(const Mesh& mesh, double delta_l);

struct EncodeStats {
  uint64_t strips = 0;
  uint64_t triangles = 0;
  uint64_t steps = 0;              // triangles sent as one offset (all but the strip starts)
  uint64_t long_starts = 0;        // strip starts whose second and third vertex are absolute
  uint64_t restarts_offset = 0;    // strips cut because an offset did not fit n_off bits
  uint64_t restarts_length = 0;    // strips cut at STRIP_MAX_STEPS
  uint64_t bits = 0;               // payload bits
  double bits_per_triangle() const { return triangles ? double(bits) / double(triangles) : 0.0; }
  double mean_strip_triangles() const { return strips ? double(triangles) / double(strips) : 0.0; }
};

struct EncodedStream {
  dp::StreamFormat fmt;
  std::vector<uint64_t> words;            // payload + one zero padding word
  std::vector<dp::ChunkEntry> chunks;
  EncodeStats stats;
  ObjectTransform xf;
  double radius = 0.0;
  dp::StreamView view() const {
    return {words.data(), stats.bits, fmt, chunks.data(), uint64_t(chunks.size())};
  }
  std::size_t bytes() const { return words.size() * 8 + chunks.size() * sizeof(dp::ChunkEntry); }
};

// Generalized strips over consistently oriented manifold edges (non-manifold and inconsistently
// wound edges end a strip) and their encoding with n_off-bit offsets.
EncodedStream encode(const GridMesh& gm, int n_off);

// Every triangle of the stream in order, as grid vertices in winding order (for round trips,
// --dump-uts and the reference renderer). Throws ptp::Error on a malformed stream.
std::vector<std::array<std::array<int32_t, 3>, 3>> decode_triangles(const dp::StreamView& s);

// Walks the whole stream checking structure, counts and ranges: the chunk table against the
// strips, every decoded vertex inside the 24-bit vertex format, the payload length. Throws
// ptp::Error naming the first problem. (What the .uts reader runs on a file before use.)
void validate_stream(const dp::StreamView& s, uint64_t strips, uint64_t triangles);

// Writes the triangles in world coordinates as a binary PLY (double-precision vertices, shared
// vertices merged), atomically.
void dump_uts_ply(const dp::StreamView& s, const ObjectTransform& xf, const std::string& path);

}  // namespace ptp::host

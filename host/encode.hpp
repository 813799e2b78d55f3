#pragma once
// From a refined mesh to the processor's input: quantisation to the object grid (eq. 17),
// generalized triangle strips over the mesh's connectivity, and the offset encoding of eq. (2)
// (bit layout: docs/stream.md). The host keeps and streams only the encoded form.
#include <array>
#include <cstdint>
#include <functional>
#include <vector>

#include "host/camera.hpp"
#include "host/encode_history.hpp"
#include "host/mesh.hpp"
#include "host/parallel.hpp"
#include "hw/datapath/decoder.hpp"

namespace ptp::host {

// The mesh on the object grid: integer vertices, triangles in the mesh's winding.
// (Both arrays UninitVector, as Mesh's: quantize_mesh writes every vertex on both cores.)
struct GridMesh {
  GridVertices v;
  Triangles tri;
  ObjectTransform xf;                // grid → world
  double quant_max_error = 0.0;      // max vertex displacement, world units
  double quant_rms_error = 0.0;
  double radius = 0.0;               // world radius about xf.origin holding every vertex
};

// Quantises about the mesh's bounding-box centre with grid step delta_l. Throws ptp::Error when a
// coordinate does not fit the 24-bit vertex format.
GridMesh quantize_mesh(const Mesh& mesh, double delta_l);

// The unit face normals of a mesh's triangles, one per triangle (encode's chunking computes them
// and hands them to encode_planned): UninitVector, so the loop that computes them on both cores
// touches their fresh pages first instead of one core writing zeros (24 B per UTS triangle).
using FaceNormals = UninitVector<glm::dvec3>;

struct EncodeStats {
  uint64_t strips = 0;
  uint64_t triangles = 0;
  uint64_t steps = 0;              // triangles sent as one offset (all but the strip starts)
  uint64_t long_starts = 0;        // strip starts whose second and third vertex are absolute
  uint64_t attached_starts = 0;    // strip starts across an edge of a recent triangle (dp::START_ATTACHED)
  uint64_t restarts_offset = 0;    // strips cut because a residual fit no class of the format
  uint64_t restarts_length = 0;    // strips cut at STRIP_MAX_STEPS
  uint64_t class_steps[dp::RES_CLASSES] = {};  // steps sent in each residual class
  uint64_t reuse_steps = 0;        // steps whose new vertex is a vertex of the decoder's history
  uint64_t bits = 0;               // payload bits
  double bits_per_triangle() const { return triangles ? double(bits) / double(triangles) : 0.0; }
  double mean_strip_triangles() const { return strips ? double(triangles) / double(strips) : 0.0; }
};

// What the host knows of a chunk to decide, before the bus, whether it can matter to the frame
// (issue 8, docs/stream.md "Chunks"): the grid bounding box of its vertices, a cone holding the
// unit face normals of its non-degenerate triangles (axis, cosine of the half angle; cos = -1 when
// the chunk has no usable normal), and its payload length.
struct ChunkBounds {
  int32_t lo[3] = {0, 0, 0}, hi[3] = {0, 0, 0};
  float axis[3] = {0.f, 0.f, 0.f};
  float cos_half = -1.f;
  uint64_t bits = 0;
  bool operator==(const ChunkBounds& o) const;
};

// How the encoder cuts the surface into chunks: connected patches grown from a seed triangle over
// manifold edges while every face normal stays within `cone_deg` of the seed's, up to
// `chunk_triangles` triangles. Strips never cross a chunk boundary.
struct StripPlan;
struct StartTraces;
struct EncodeOptions {
  int n_off = 6;
  uint32_t chunk_triangles = 4096;
  double cone_deg = 15.0;
  // A patch smaller than this keeps growing past the cone (tiny chunks on detailed surfaces cost a
  // whole absolute strip start each).
  uint32_t chunk_min_triangles = 256;
  StripPlan* plan = nullptr;  // when given, encode() records its strip walk there
  StartTraces* starts = nullptr;  // when given (with plan), encode() records its strip starts' candidates there
  // When given (3 per triangle), triangle_neighbours of gm's triangles, known already (the edge
  // refinement carries it through: refine_to_edge_length's `neighbours`); else encode() builds it.
  const Adjacency* neighbours = nullptr;
  // When given, the stream's format (base, n_v) instead of one from gm's bounds: for a part of a
  // surface whose stream is joined to another's (every vertex must lie inside it).
  const dp::StreamFormat* format = nullptr;
};

// The strip walk encode() chose, to encode the same connectivity again after its vertices moved
// (encode_planned, host/uts_reeval.hpp). ops: per chunk in order, a strip start (START | a, b, c:
// three words) or a step (swap << 30 | n: one word); tri: the mesh triangle each start or step
// emits; chunk_end: where each chunk's ops end. Restarts for offsets that did not fit are steps
// here (the next encoding decides again).
struct StripPlan {
  static constexpr uint32_t START = 1u << 31;
  std::vector<uint32_t> ops, tri;
  std::vector<std::size_t> chunk_end, chunk_tri_end;
  bool closed = false;
  int orientation = 0;
  std::size_t bytes() const { return (ops.size() + tri.size()) * 4 + 2 * chunk_end.size() * sizeof(std::size_t); }
};

// A frame's decision whether a chunk is sent, so that encode_planned leaves out the chunks it drops
// (a moving surface's frame: host/cull.hpp ChunkCull::test). test: 0 to send the chunk, else why not
// (DroppedChunks::FRUSTUM or FACING), from the bounds its triangles give (the ChunkBounds
// encode_planned stores, bit for bit). likely_sent (optional, one per plan chunk): a guess of the
// test's answer, which decides only how much work a chunk costs, never the stream: a chunk guessed
// sent (or with a skipped triangle) is encoded with its bounds taken as it is written and taken out
// again when the test drops it; any other is first walked for its bounds alone and encoded only when
// the test sends it.
struct ChunkFilter {
  std::function<int(const ChunkBounds&)> test;
  std::vector<char> likely_sent;
};
// The chunks of the plan a ChunkFilter left out: never encoded, so neither sent nor counted in the
// stream's bits; per reason, chunks and the triangles they hold.
struct DroppedChunks {
  enum Reason { FRUSTUM = 1, FACING = 2 };
  uint64_t chunks[2] = {0, 0}, triangles[2] = {0, 0};  // [reason - 1]
  // where ChunkFilter::likely_sent guessed wrong: chunks encoded and taken out again; chunks walked
  // for their bounds, then encoded
  uint64_t rewound = 0, walked_sent = 0;
  uint64_t total_chunks() const { return chunks[0] + chunks[1]; }
  uint64_t total_triangles() const { return triangles[0] + triangles[1]; }
};

struct EncodedStream {
  dp::StreamFormat fmt;
  std::vector<uint64_t> words;            // payload + one zero padding word
  std::vector<dp::ChunkEntry> chunks;
  std::vector<ChunkBounds> bounds;        // one per chunk
  bool closed = false;      // every edge manifold and consistently wound (no boundary)
  int orientation = 0;      // closed only: +1 normals point out (positive volume), -1 in, 0 unknown
  EncodeStats stats;
  DroppedChunks dropped;    // chunks of the plan left out before encoding (encode_planned's filter)
  ObjectTransform xf;
  double radius = 0.0;
  dp::StreamView view() const {
    return {words.data(), stats.bits, fmt, chunks.data(), uint64_t(chunks.size())};
  }
  std::size_t bytes() const {
    return words.size() * 8 + chunks.size() * (sizeof(dp::ChunkEntry) + sizeof(ChunkBounds));
  }
};

// Generalized strips over consistently oriented manifold edges (non-manifold and inconsistently
// wound edges end a strip) and their encoding (n_off-bit offsets in strip starts, parallelogram
// residuals in steps): the strip walk as a plan, then encode_plan in plan_format(gm, plan, n_off)
// (or opt.format's, when given).
EncodedStream encode(const GridMesh& gm, int n_off);
EncodedStream encode(const GridMesh& gm, const EncodeOptions& opt);

// The stream format for gm's vertices and a plan's steps: base and n_v from the grid bounds, and
// the four residual widths and the reuse's code word of least total step bits over the histograms
// of the plan's residuals (all steps, and those whose vertex the history will hold).
dp::StreamFormat plan_format(const GridMesh& gm, const StripPlan& plan, int n_off);
// The residual-width histograms plan_format chooses the widths from (hist[w]: the plan's steps
// whose residual needs w bits, N_RES_MAX + 1 for wider; reusable[w]: of those, the steps whose new
// vertex the decoder's history holds): from a walk of the plan alone, or taken by encode_planned
// while it encodes.
struct PlanHistogram {
  uint64_t hist[dp::N_RES_MAX + 2] = {}, reusable[dp::N_RES_MAX + 2] = {};
  PlanHistogram& operator+=(const PlanHistogram& o);
};
PlanHistogram plan_histogram(const GridMesh& gm, const StripPlan& plan);
// The residual widths of least step bits for a histogram of residual widths (hist[w]: steps whose
// residual needs w bits, w = 1..N_RES_MAX; hist[N_RES_MAX + 1]: wider, sent as strip restarts).
void choose_residual_widths(const uint64_t hist[dp::N_RES_MAX + 2], dp::StreamFormat& f);
// The same with reusable[w] of those steps able to reuse a vertex of the decoder's history instead
// (dp::VCODE_REUSE): the four widths (in any order) and the reuse's code word (reuse_code).
void choose_residual_widths(const uint64_t hist[dp::N_RES_MAX + 2], const uint64_t reusable[dp::N_RES_MAX + 2],
                            dp::StreamFormat& f);

// What the encoder found for the strip starts of a plan's chunks, so that a later encoding of the
// same plan over moved vertices need not search the history again (a moving surface's frames,
// host/uts_reeval.hpp): per chunk, each start it wrote in order (the plan op it was written at:
// a plan start, or a step that restarted its strip) and the attached-start candidates the history
// index gave it (HistoryIndex::find). Without skipped triangles the triangles pushed before a start
// follow from where the strips started, so while a frame's starts fall on the recorded ops, each
// start's history is the recorded one and so are its candidates — by vertex number; by coordinates
// only when no two distinct vertices of the chunk share a grid point (coordinate twins), so a chunk
// is recorded only without twins and re-used only in a frame without twins among its vertices.
// From the first start elsewhere, or the first skipped triangle, the chunk searches as before.
struct ChunkStarts {
  std::vector<uint32_t> op;        // plan op (index into StripPlan::ops) of each start
  std::vector<uint32_t> cand_end;  // the candidates of start s: cand[s ? cand_end[s - 1] : 0 .. cand_end[s])
  std::vector<HistoryIndex::Candidate> cand;
  bool valid = false;              // recorded whole, without coordinate twins
};
struct StartTraces {
  std::vector<ChunkStarts> chunk;  // one per plan chunk
  std::size_t bytes() const;
};

// The triangles that take the place of skipped ones (a moving frame's local split,
// host/uts_reeval.hpp): the children of roots[i] are tri[i ? end[i - 1] : 0 .. end[i]) (gm's
// vertex numbers); roots in increasing order.
struct SplitChildren {
  std::vector<uint32_t> roots, end;
  Triangles tri;
};

// The same walk as `plan` over gm's (moved) vertices, in format fmt: strips restart where a
// residual no longer fits fmt's widest class; triangles with skip[t] set are left out (their
// strips end there and resume after them). gm.tri is not used. closed and orientation are the
// plan's (the connectivity is the same). The chunk bounds are computed as the triangles are
// written (what chunk_bounds would give). Chunks [chunk_begin, chunk_end) of the plan only
// (chunk_end 0: to the last); their bit offsets start at 0. face_normals: when given, the unit
// face normal of every triangle of gm (as encode's chunking computed them: the same values the
// bounds would compute again), else each is computed as it is written. children: when given, a
// skipped triangle's children are written where it was, in its chunk: the strip goes on into them
// across the edge it would have crossed, walks them, and goes on to the plan's next triangle when
// that is the triple a step gives (else new strips start, attached to the history where they can).
// plan_hist: when given, the plan's histograms over these chunks are added to it (what
// plan_histogram counts, whatever skip and children do to the strips). filter: when given, the
// chunks its test drops are left out (counted in `dropped`; ChunkFilter says at what cost). The
// chunks sent are the bits they are without a filter (each chunk's history starts empty), so the
// stream is the unfiltered one less those chunks, and plan_hist still counts every chunk.
EncodedStream encode_planned(const GridMesh& gm, const StripPlan& plan, const dp::StreamFormat& fmt,
                             const std::vector<char>* skip = nullptr, std::size_t chunk_begin = 0,
                             std::size_t chunk_end = 0, const FaceNormals* face_normals = nullptr,
                             const SplitChildren* children = nullptr, PlanHistogram* plan_hist = nullptr,
                             const ChunkFilter* filter = nullptr, const StartTraces* starts = nullptr,
                             StartTraces* record = nullptr);
// starts: when given, the strip starts recorded for this plan (StartTraces), re-used where they
// hold: the same stream as without. record: when given (and neither skip, children nor filter),
// the strip starts of this encoding are recorded there (record->chunk sized to the plan's chunks).
// encode_planned over all the plan's chunks, the two halves (by triangles) on two threads when
// threads > 1, joined by append_stream: the same stream as one call.
EncodedStream encode_plan(const GridMesh& gm, const StripPlan& plan, const dp::StreamFormat& fmt,
                          const std::vector<char>* skip, unsigned threads,
                          const FaceNormals* face_normals = nullptr, const SplitChildren* children = nullptr,
                          PlanHistogram* plan_hist = nullptr, const ChunkFilter* filter = nullptr,
                          const StartTraces* starts = nullptr, StartTraces* record = nullptr);
// The stream encode_plan(gm, plan, plan_format(gm, plan, n_off), skip, threads, face_normals,
// children) gives, bit for bit, in one walk when `guess`'s residual widths and reuse code are the
// ones plan_format chooses (a moving frame's usually are the previous frame's): the plan's
// histograms are taken while encoding in the guessed format, the format chosen from them, and the
// plan encoded again only when that differs from the guess (*reencoded says whether it did).
EncodedStream encode_plan_guessed(const GridMesh& gm, const StripPlan& plan, int n_off, const dp::StreamFormat& guess,
                                  const std::vector<char>* skip, unsigned threads,
                                  const FaceNormals* face_normals = nullptr,
                                  const SplitChildren* children = nullptr, bool* reencoded = nullptr,
                                  const ChunkFilter* filter = nullptr, const StartTraces* starts = nullptr);
// Appends stream b (same format: the same grid vertices) after a's payload: b's chunks move by
// a's length in bits.
void append_stream(EncodedStream& a, const EncodedStream& b);

// The bounds of every chunk, from the decoded stream (what the encoder stores and what the .uts
// reader checks the stored table against). Throws ptp::Error on a malformed stream.
std::vector<ChunkBounds> chunk_bounds(const dp::StreamView& s);

// Where a stream's payload bits go (docs/stream.md "Where the bits go"), from a decode.
struct StreamBitCounts {
  uint64_t strip_header = 0;   // length fields and long-start flags
  uint64_t first_vertex = 0;   // V1 of each strip start (absolute)
  uint64_t start_rest = 0;     // V2, V3 of each strip start (offsets or absolute)
  uint64_t attached = 0;       // the fields of the attached starts after their headers
  uint64_t attached_starts = 0;
  uint64_t swap = 0;           // one per step
  uint64_t class_code = 0;     // the residual class codes
  uint64_t residual[dp::RES_CLASSES] = {};  // residual bits per class
  uint64_t steps[dp::RES_CLASSES] = {};     // steps per class
  uint64_t reuse = 0, reuse_steps = 0;      // the reuse steps' history fields, and their number
  StreamBitCounts& operator+=(const StreamBitCounts& o);
};
StreamBitCounts stream_bit_counts(const dp::StreamView& s);  // (the chunks on both cores)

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

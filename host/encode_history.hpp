#pragma once
// The encoder's view of the decoder's triangle history for attached strip starts
// (dp::START_ATTACHED, docs/stream.md "Bit layout"): which history triangle, edge and rotation give
// a start triangle, found through an index of the history's edges by the coordinates of their
// ends instead of a scan of all HIST_TRIS triangles x 9 edge pairs per start.
#include <array>
#include <cstdint>
#include <vector>

#include "host/mesh.hpp"
#include "hw/datapath/decoder.hpp"

namespace ptp::host {

// What an attached start's fields mean, read off the decoder (dp::read_strip_start) once, not
// restated: for edge field e and rotation field r, at each position i of the start triangle, the
// vertex of the named history triangle there (0..2) or NEW (the coded vertex, predicted as the
// parallelogram over the two history vertices with `opp[e]` the vertex left behind).
struct AttachGeometry {
  static constexpr uint8_t NEW = 3;
  uint8_t src[3][3][3];  // [e][r][i]
  // Per edge field e: the start's directed edge runs from history vertex from[e] to to[e] (the same
  // for every rotation); opp[e] the history vertex off it. Per start position j of from[e]: the
  // rotation field that puts it there.
  uint8_t from[3], to[3], opp[3], rot_at[3][3];  // rot_at[e][j]
  static const AttachGeometry& get();

 private:
  AttachGeometry();
};

// The history of one encoder (its vertex numbers in a ring of dp::HIST_TRIS triangles) indexed by
// directed edge: an edge (u -> v) of a history triangle that a start could run along is filed
// under the coordinates of u and v, so coordinate twins (distinct vertex numbers on one grid
// point) are found as the scan by coordinates found them. Kept up to date lazily: sync() files
// the triangles pushed since the last call (at most the ring's size). Nothing is unlinked: the
// ring overwrites its oldest triangle, whose entries are the oldest filed, so a re-filed entry
// is where every bucket chain (newest first) ends; a chain is read while each entry is still
// filed in that bucket and older than the one before it.
class HistoryIndex {
 public:
  explicit HistoryIndex(const GridVertices& v) : v_(v) { clear(); }
  // A new chunk: the history is empty.
  void clear();
  // The ring hist (vertex numbers; the next triangle goes to slot head) after `count` pushes since
  // the last clear().
  void sync(const uint32_t (*hist)[3], uint32_t head, uint64_t count);
  struct Candidate {
    uint32_t k;     // history triangle (0 = newest)
    uint32_t e, r;  // the start's edge and rotation fields
    uint32_t a, b, o;  // vertex numbers: the history's two on the edge and the one left behind
    uint32_t j;     // the start position of a (x[j], x[j+1] the edge; x[(j+2) % 3] the new vertex)
  };
  // Every (k, e, r) that gives the start triangle x (vertex numbers, winding order) by
  // coordinates, ordered by k, then e, then j (the order of the scan it replaces); returns how
  // many, at most MAX_CANDIDATES written to out.
  static constexpr int MAX_CANDIDATES = 9 * dp::HIST_TRIS;
  int find(const uint32_t x[3], const uint32_t (*hist)[3], uint32_t head, Candidate* out) const;

 private:
  static constexpr int BUCKET_BITS = 9, BUCKETS = 1 << BUCKET_BITS, ENTRIES = 3 * dp::HIST_TRIS;
  uint32_t vhash(uint32_t u) const {
    const int32_t* p = v_[u].data();
    return uint32_t(p[0]) * 0x9E3779B1u ^ uint32_t(p[1]) * 0x85EBCA77u ^ uint32_t(p[2]) * 0xC2B2AE3Du;
  }
  static uint32_t ekey(uint32_t hu, uint32_t hv) { return (hu ^ (hv * 0x27D4EB2Fu + 0x165667B1u)) * 0x9E3779B1u; }
  bool same(uint32_t u, uint32_t w) const {
    return u == w || (v_[u][0] == v_[w][0] && v_[u][1] == v_[w][1] && v_[u][2] == v_[w][2]);
  }
  static int bucket(uint32_t key) { return int(key >> (32 - BUCKET_BITS)); }
  const GridVertices& v_;
  int16_t head_[BUCKETS];  // the newest entry filed in the bucket (-1: none since the clear)
  int16_t next_[ENTRIES];  // the bucket's head when the entry was filed
  uint32_t key_[ENTRIES] = {};
  uint64_t filed_[ENTRIES] = {};  // when the entry was last filed (filings_ then)
  uint64_t filings_ = 0;          // never reset: chains stay ordered across clears
  uint64_t synced_ = 0;           // pushes filed since the last clear
};

}  // namespace ptp::host

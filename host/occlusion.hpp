#pragma once
// Occlusion culling of chunks on the host, before the bus (issue 16; docs/stream.md "Occlusion
// culling"). Two passes per frame, as Nanite-style renderers do:
//   pass 1 sends the chunks that the previous frame's read-back (a max-t pyramid) does not show
//          to be hidden; on a first frame or a cut, a cheap occluder set (the nearest groups of
//          chunks, up to a share of the triangles);
//   pass 2 sends the chunks skipped in pass 1 that the pyramid of pass 1's own result does not
//          show to be hidden.
// A chunk skipped by both is entirely behind depth already in the frame buffer: every t it could
// write at every sample it could reach is strictly larger than the t stored there after pass 1,
// hence than the final one. The frame buffer keeps the minimum key (t << 32 | normal code), so
// such a chunk cannot change a sample, and the picture equals the one without occlusion culling
// bit for bit whatever the previous frame was (tests/test_occlusion.cpp).
#include <cstdint>
#include <vector>

#include "host/cull.hpp"
#include "host/encode.hpp"
#include "hw/datapath/datapath.hpp"
#include "models/fb/framebuffer.hpp"

namespace ptp::host {

// The read-back reduced for the host's tests: level 0 holds the t of every sample (FB_EMPTY's t,
// 0xFFFFFFFF, above every t a triangle can write), level k+1 the maximum of 2x2 cells of level k.
struct DepthPyramid {
  int t_shift = 0;                           // the frame buffer's t scale
  std::vector<int> w, h;                     // cells per level
  std::vector<std::vector<uint32_t>> t;      // t[level][row * w + col]
  bool empty() const { return t.empty(); }
  uint64_t cells() const;                    // all levels (the host's work to build it)
  // Max t over the inclusive sample rectangle (already clipped to the screen): at most 3x3 cells
  // of the level whose cells are at least half the rectangle's larger side.
  uint32_t max_t(int c0, int r0, int c1, int r1) const;
};
DepthPyramid build_pyramid(const FrameBuffer& fb);

// What a chunk can do to a frame: the samples it can reach (an inclusive rectangle, conservative
// over the datapath's ray indices) and the least |r|^2 of any point of its grid box (format R
// squared, so every t it writes is at least min_r2 >> (2 R.frac_bits + t_shift)).
struct ChunkFootprint {
  bool on_screen = false;
  int c0 = 0, r0 = 0, c1 = -1, r1 = -1;
  unsigned __int128 min_r2 = 0;
  uint64_t area() const { return on_screen ? uint64_t(c1 - c0 + 1) * uint64_t(r1 - r0 + 1) : 0; }
};
ChunkFootprint chunk_footprint(const ChunkBounds& b, const dp::FrameRegs& g);
// The least t the chunk can write with the given t register shift (saturated like t_param).
uint32_t chunk_t_lower(const ChunkFootprint& f, int t_shift);
// True when the chunk cannot change the frame buffer the pyramid was read from: it reaches no
// sample, or its least t (at the draw's t_shift) is strictly above the largest t over its rectangle.
// Equal t is not enough: an equal t with a smaller normal code would win the sample.
bool chunk_behind(const ChunkFootprint& f, int t_shift, const DepthPyramid& p);

struct OcclusionOptions {
  bool enabled = true;
  // First frame or cut: pass 1 takes the nearest groups of chunks up to this share of the triangles.
  double first_pass_share = 0.2;
  // A second pass waits for a read-back of readback_bytes (the frame buffer): chunks are deferred
  // to it only when their bytes are at least readback_factor times that (else all go in pass 1).
  uint64_t readback_bytes = 0;
  double readback_factor = 4.0;
};

struct OcclusionStats {
  bool enabled = false;
  bool previous = false;           // pass 1 was chosen by the previous frame's pyramid
  bool second_pass = false;        // a second pass (and its read-back) was needed
  bool second_pass_declined = false;  // chunks were hidden by pass 1's test, but too few bytes to pay
                                      // for the read-back: all sent in pass 1
  uint64_t chunks_pass1 = 0, chunks_pass2 = 0, chunks_occluded = 0;
  uint64_t triangles_pass1 = 0, triangles_pass2 = 0, triangles_occluded = 0;
  uint64_t strips_pass1 = 0, strips_pass2 = 0;
  uint64_t bits_pass1 = 0, bits_pass2 = 0, bits_occluded = 0;
  uint64_t chunks_deferred = 0;    // skipped in pass 1 (then sent in pass 2 or occluded)
  uint64_t pyramid_cells = 0;      // cells the host built this frame (pass 1's pyramid)
  uint64_t chunk_tests = 0;        // footprint tests against a pyramid
  uint64_t footprints = 0;         // chunk footprints computed
  double host_seconds = 0.0;       // measured: footprints, pyramid, tests (this host)
};

// The host's work for a frame's occlusion, modelled (deterministic; the constants are this host's,
// measured in docs/stream.md): the chunks' footprints and tests, the pyramids it builds (pass 1's
// and, for the next frame, the final read-back's: `samples` each), and `merges` read-backs merged
// into the frame (the cycle model's runs after the first). 0 when occlusion is off.
double modelled_host_seconds(const OcclusionStats& s, uint64_t samples, uint64_t merges);

// One draw of a frame as the occlusion passes see it: its stream, its registers and the chunks
// that survived frustum and facing culling (with their indices into the stream).
struct OcclusionDraw {
  const EncodedStream* es = nullptr;
  const dp::FrameRegs* regs = nullptr;
  const CulledStream* culled = nullptr;
};

// The two passes of one frame over all its draws.
class TwoPassPlan {
 public:
  // previous: the last frame's pyramid (null or empty: a first frame or a cut).
  TwoPassPlan(std::vector<OcclusionDraw> draws, const DepthPyramid* previous, const OcclusionOptions& opt);
  // Chunks of draw i in pass 1 (all of them when occlusion is off).
  const std::vector<dp::ChunkEntry>& pass1(std::size_t i) const { return pass1_[i]; }
  bool needs_second_pass() const { return stats_.chunks_deferred > 0; }
  // Decides pass 2 from the frame buffer after pass 1 (the mid-frame read-back).
  void plan_second_pass(const FrameBuffer& after_pass1);
  const std::vector<dp::ChunkEntry>& pass2(std::size_t i) const { return pass2_[i]; }
  const OcclusionStats& stats() const { return stats_; }
  // A view of one pass's chunks of draw i.
  dp::StreamView view(std::size_t i, int pass) const;

 private:
  static constexpr uint32_t GROUP = 32;              // chunks per group (one test for all when hidden)
  const ChunkFootprint& footprint(std::size_t i, uint32_t p);  // computed on first use
  std::vector<OcclusionDraw> draws_;
  std::vector<std::vector<ChunkFootprint>> fp_;       // per culled chunk, where have_
  std::vector<std::vector<char>> have_;
  std::vector<std::vector<ChunkFootprint>> gfp_;      // per group of GROUP consecutive culled chunks
  std::vector<std::vector<uint32_t>> deferred_;       // positions in culled->chunks
  std::vector<std::vector<dp::ChunkEntry>> pass1_, pass2_;
  OcclusionStats stats_;
};

}  // namespace ptp::host

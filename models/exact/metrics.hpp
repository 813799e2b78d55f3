#pragma once
// Error metrics between two sample buffers A (the model under test) and B (the reference) of the
// same frame (docs/accuracy.md gives the definitions and the measured numbers).
#include <cstddef>
#include <vector>

#include <nlohmann/json.hpp>

#include "models/exact/exact.hpp"

namespace ptp::exact {

struct Stat {
  std::size_t n = 0;
  double mean = 0.0, p99 = 0.0, max = 0.0;
};
// Mean, 99th percentile (nearest rank) and maximum of v (v is reordered).
Stat stat_of(std::vector<double>& v);

struct Metrics {
  std::size_t samples = 0;
  std::size_t hit_a = 0, hit_b = 0, both = 0;
  std::size_t only_a = 0;   // hit by A, missed by B (coverage A adds)
  std::size_t only_b = 0;   // hit by B, missed by A (coverage A loses)
  // Holes inside the surface: only_b samples whose 8 neighbours (inside the frame) B also hits —
  // a sample A leaves empty in the middle of B's surface, not at a silhouette (issue 13).
  std::size_t holes_inside = 0;
  double mismatch_fraction() const { return samples ? double(only_a + only_b) / double(samples) : 0.0; }
  // Depth: |dist_A - dist_B| / dist_B over samples both hit; and the signed mean (A farther > 0).
  Stat depth_rel;
  double depth_rel_signed_mean = 0.0;
  // |dist_A - dist_B| > l_max (world units, the UTS's L_max; 0: not computed) over samples both hit.
  double l_max = 0.0;
  std::size_t depth_beyond_lmax = 0;
  double depth_beyond_lmax_fraction() const { return both ? double(depth_beyond_lmax) / double(both) : 0.0; }
  // Displayed normals (SampleBuffer::normal): angle in degrees over samples both hit; oriented
  // (a flipped normal is 180) and two-sided (min(θ, 180 - θ): what two-sided shading shows).
  Stat normal_deg, normal_two_sided_deg;
  // Silhouettes: an edge sample is a hit sample with a 4-neighbour (inside the frame) that is a
  // miss. a_to_b: for each edge sample of A, the distance to the nearest edge sample of B, in
  // pixels (sample distance / S); b_to_a the other way. Empty when either has no edge.
  Stat silhouette_a_to_b, silhouette_b_to_a;
  std::size_t edge_a = 0, edge_b = 0;
};

// Throws ptp::Error when the two buffers are not the same frame (size, S).
// l_max > 0: also count the samples whose depth differs by more than l_max (world units).
Metrics compare(const SampleBuffer& a, const SampleBuffer& b, double l_max = 0.0);
nlohmann::json to_json(const Metrics& m);

// Per-sample fields for difference images (same layout as the buffers): coverage class
// (0 neither, 1 both, 2 only A, 3 only B), relative depth error and normal error (degrees;
// NaN where not both hit).
struct DiffFields {
  int ws = 0, hs = 0, S = 1;
  std::vector<uint8_t> coverage;
  std::vector<float> depth_rel, normal_deg;
};
DiffFields diff_fields(const SampleBuffer& a, const SampleBuffer& b);

// Squared Euclidean distance (in samples) from every cell to the nearest set cell of `mask`
// (w x h, row-major); +inf where the mask is empty. Exact (Felzenszwalb-Huttenlocher).
std::vector<double> distance_transform_sq(const std::vector<uint8_t>& mask, int w, int h);
// Edge samples of a coverage mask (see Metrics).
std::vector<uint8_t> coverage_edges(const std::vector<uint8_t>& hit, int w, int h);

}  // namespace ptp::exact

#pragma once
// The same algorithm as hw/datapath (eqs. 4, 6, 7, 8, 9, 10, 13, 14) in double precision, on
// world coordinates, with no fixed-point formats: the yardstick for quantisation error. Integer
// decisions that do not depend on precision (eq. 7's comparisons, eq. 8's minimum, addressing)
// reuse the datapath's functions; every quantity with a precision is computed here in double.
#include <array>
#include <cstdint>
#include <vector>

#include <glm/vec3.hpp>

namespace ptp::ref {

struct Config {
  glm::dvec3 eye{0.0};                   // h, world
  glm::dvec3 f{0.0}, z{0.0}, y{0.0};     // unit view axis, screen Z (right), screen Y (up)
  double p_sub = 0.0;                    // sub-pixel size at unit distance
  int ws = 0, hs = 0;                    // sub-sample grid
  double near = 0.0;                     // world near distance (vertices with e < near cull)
  int k_max = 6;
};

struct Write {
  uint32_t addr;   // sample address, as dp::fb_address
  double t;        // |h V_vm|^2, world units^2
  glm::dvec3 n;    // unit face normal (mesh winding)
};

struct Counters {
  uint64_t triangles_in = 0, culled_near = 0, culled_degenerate = 0, triangles_split = 0;
  uint64_t triangles_processed = 0, hits = 0, off_screen = 0;
};

// One triangle through the algorithm; appends its frame-buffer writes.
void triangle(const Config& c, const glm::dvec3& a, const glm::dvec3& b, const glm::dvec3& cc,
              std::vector<Write>& out, Counters& n);

// Frame buffer of the reference: per sample the nearest t (infinity when empty) and its normal.
struct FrameBuffer {
  int ws = 0, hs = 0;
  std::vector<double> t;
  std::vector<glm::vec3> n;
};

Counters render(const Config& c, const std::vector<glm::dvec3>& positions,
                const std::vector<std::array<uint32_t, 3>>& triangles, FrameBuffer& fb);

}  // namespace ptp::ref

// The bit-accurate datapath against the double-precision implementation of the same algorithm
// (models/reference), on random sub-pixel triangles seen by random cameras. Both see exactly the
// same grid geometry, so the differences are those of the fixed-point formats of h, the plane
// normals and the rounding of t.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdio>
#include <random>

#include <glm/geometric.hpp>

#include "host/camera.hpp"
#include "host/uts.hpp"
#include "hw/datapath/processor.hpp"
#include "models/reference/reference.hpp"
#include "property.hpp"

using namespace ptp;

using ptp::test::Agreement;
using ptp::test::run_trials;


TEST_CASE("fixed point agrees with double on 10^6 random sub-pixel triangles", "[fixed_vs_double]") {
  const Agreement ag = run_trials(20261214, 1000, 1000);
  const double rate = double(ag.disagree) / double(ag.triangles);
  std::printf("fixed vs double: %llu triangles, %llu disagree (rate %.3g), hits fixed %llu ref %llu, "
              "max relative t error %.3g, writes with t off by > 1e-5: %llu of %llu, max distance error %.3g L_max\n",
              (unsigned long long)ag.triangles, (unsigned long long)ag.disagree, rate,
              (unsigned long long)ag.hits_fixed, (unsigned long long)ag.hits_ref, ag.max_t_rel,
              (unsigned long long)ag.t_off, (unsigned long long)ag.writes, ag.max_dist_err);
  REQUIRE(ag.triangles == 1000000);
  // A decision flips only when a vertex lies within the fixed-point error of a ray line; the
  // error budget of docs/formats.md is < 2e-3 sub-pixels, i.e. a flip rate of at most about
  // 6 coordinates x 2 x 2e-3 = 2.4 %; the bound below leaves a factor of 2 to that worst case.
  CHECK(rate < 0.012);
  CHECK(ag.hits_fixed > 100000);  // the test must exercise hits, not only misses
  // t: with the same nearest vertex only h's quantisation (1/32 grid unit) and the truncation of
  // t's fraction remain, < 1e-5 relative at >= D_min (~10^4 grid units). When two vertices are
  // almost equally near the screen, the fixed l may pick the other one: then t is that of
  // another vertex of the same triangle, at most one edge (<= L_max) farther or nearer.
  CHECK(double(ag.t_off) < 0.01 * double(ag.writes));
  CHECK(ag.max_dist_err < 1.0);
}

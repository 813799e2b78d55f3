// The fixed-point formats leave no room for a silent wrap: the worst cases of every register and
// intermediate, computed in 128-bit arithmetic from the format constants, fit int64_t, and the
// datapath computes the extremes exactly.
#include <catch2/catch.hpp>

#include "hw/datapath/datapath.hpp"

using namespace ptp::dp;

namespace {
using i128 = __int128;
constexpr i128 I64_MAX = i128(INT64_MAX);
i128 maxraw(const Format& f) { return (i128(1) << (f.int_bits + f.frac_bits)) - 1; }
}  // namespace

TEST_CASE("format bounds: every intermediate fits 64 bits", "[formats]") {
  const i128 v = VERTEX_MAX;
  const i128 h = maxraw(H);
  const i128 r = (v << R.frac_bits) + h;  // |V - h|
  CHECK(r <= maxraw(R));
  const i128 d = 3 * r * maxraw(PLANE);  // |d_z|, |d_y|
  CHECK(d <= maxraw(D));
  const i128 e = 3 * r * maxraw(SCREEN);  // |r . f| before the shift
  CHECK(e < I64_MAX);
  const i128 l = e >> L_SHIFT;
  CHECK(2 * d + l < I64_MAX);                     // numerator of eqs. (4), (6)
  CHECK((i128(INDEX_SAT) + 3) * 2 * l < I64_MAX); // the exact fix-up's products
  CHECK(2 * l < (i128(1) << 47));                 // ceil_div_sat's precondition on b
  const i128 edge = 2 * v;                        // grid edge components
  CHECK(2 * edge * edge < I64_MAX);               // cross product terms
  CHECK(D_FRAC == R.frac_bits + PLANE.frac_bits);
  CHECK(L_SHIFT == R.frac_bits + SCREEN.frac_bits - D_FRAC);
}

TEST_CASE("stage 1 is exact at the corners of its formats", "[formats]") {
  FrameRegs g;
  const int64_t hmax = int64_t(maxraw(H)), pmax = int64_t(maxraw(PLANE)), smax = int64_t(maxraw(SCREEN));
  for (int sign = -1; sign <= 1; sign += 2) {
    for (int i = 0; i < 3; ++i) {
      g.h[i] = -sign * hmax;
      g.n_z[i] = pmax;
      g.n_y[i] = -pmax;
      g.f[i] = smax;
    }
    const int32_t v[3] = {sign * VERTEX_MAX, sign * VERTEX_MAX, sign * VERTEX_MAX};
    const VertexState s = stage1(g, v);
    i128 dz = 0, dy = 0, e = 0;
    for (int i = 0; i < 3; ++i) {
      const i128 ri = i128(v[i]) * (i128(1) << R.frac_bits) - g.h[i];  // (a multiply: << of a negative is UB)
      CHECK(i128(s.r[i]) == ri);
      dz += ri * g.n_z[i];
      dy += ri * g.n_y[i];
      e += ri * g.f[i];
    }
    CHECK(i128(s.d_z) == dz);
    CHECK(i128(s.d_y) == dy);
    CHECK(i128(s.l) == (e >> L_SHIFT));
  }
}

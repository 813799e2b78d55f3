#pragma once
// The encoded-stream loop as it was before the strip passes (one vertex decoded, evaluated and its
// triangle processed at a time, in a rotating triple): the reference that dp::process_encoded's
// three passes must reproduce call for call (tests/test_datapath.cpp "[strip_passes]").
#include "hw/datapath/processor.hpp"

namespace ptp::test {

template <class Sink>
void process_encoded_onepass(const dp::FrameRegs& g, const dp::StreamFormat& f, dp::BitReader& br, uint64_t strips,
                             dp::SplitScratch& scratch, dp::Counters& n, Sink& sink) {
  using namespace dp;
  TripleVertex buf[3];
  TriHistory hist;
  for (uint64_t st = 0; st < strips; ++st) {
    int32_t x[3][3];
    const uint32_t steps = read_strip_start(br, f, hist, x);
    TripleVertex* t[3] = {&buf[0], &buf[1], &buf[2]};
    for (int k = 0; k < 3; ++k) {
      for (int q = 0; q < 3; ++q) t[k]->v[q] = x[k][q];
      load_triple_vertex(g, *t[k]);
    }
    n.triangles_in += 1 + steps;
    n.vertices_stage1 += 3 + steps;
    hist.push(t[0]->v, t[1]->v, t[2]->v);
    process_tri(g, *t[0], *t[1], *t[2], scratch, n, sink);
    for (uint32_t i = 0; i < steps; ++i) {
      const Step s = read_step(br, f);
      const TripleVertex& a = *t[step_keep0(s.swap)];
      const TripleVertex& b = *t[step_keep1(s.swap)];
      const TripleVertex& c = *t[step_leaves(s.swap)];
      TripleVertex* const t0 = t[0];
      TripleVertex* const t1 = t[1];
      TripleVertex* const t2 = t[2];
      TripleVertex* fresh = s.swap ? t0 : t1;
      const int32_t nv0 = code_vertex(s.c, hist, a.v[0], b.v[0], c.v[0], 0);
      const int32_t nv1 = code_vertex(s.c, hist, a.v[1], b.v[1], c.v[1], 1);
      const int32_t nv2 = code_vertex(s.c, hist, a.v[2], b.v[2], c.v[2], 2);
      fresh->v[0] = nv0;
      fresh->v[1] = nv1;
      fresh->v[2] = nv2;
      load_triple_vertex(g, *fresh);
      t[0] = s.swap ? t2 : t0;  // swap 0: (x0, x2, n); swap 1: (x2, x1, n)
      t[1] = s.swap ? t1 : t2;
      t[2] = fresh;
      hist.push(t[0]->v, t[1]->v, t[2]->v);
      process_tri(g, *t[0], *t[1], *t[2], scratch, n, sink);
    }
  }
}

}  // namespace ptp::test

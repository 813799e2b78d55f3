#pragma once
// Fig. 3 block 2, the Sierpinski triangle-splitting block, with the strip's triangle assembly in
// front of it.
//
// Triangle assembly: the last three vertices of the strip are held in three slot registers; a
// start triangle is (x0, x1, x2) and a step vertex forms (x0, x2, new) or (x2, x1, new) by its swap
// bit (the rule of hw/datapath/decoder.hpp), so every triangle keeps the mesh's winding.
//
// Per triangle, in the order of dp::process_triangle (so the counters match the fast model):
//   near cull (l_vm < l_near) -> split depth k (eq. 13 with the issue-13 margin: dp::split_measure,
//   dp::split_depth_hw) -> face cross product
//   (the normal block's multiplier half, from the grid vertices, in parallel with stage 1);
//   k = 0: the triangle goes on as lane 0 of a bundle (its degenerate check comes in the
//          intersection-fact block, where processor.hpp makes it: only if eq. 7 holds);
//   k > 0: a zero cross product culls it as degenerate (nothing to split), otherwise the 4^k
//          children (eq. 14, dp::child_vertex composed k times, one floor, for r and V_vm) leave
//          LANES per clock, each lane with its three child vertices' indices and remainders from
//          the unrounded grid points (eqs. 4, 6, dp::child_index_hw).
// While children are issued the block takes no new vertex (one may wait in the skid buffer).
// The handshake is the shared stage wrapper (stage.hpp); the child-corner pattern, the child order
// and the swap rule are dp::child_corners, dp::next_child and dp::step_slots.
// The status registers and the split-in-progress flag are also an output port (`counts`, written
// when a triangle or a child is done): a synthesizer keeps a register only when a port reads it,
// and the host reads them (the RTL in --model rtl; the stage's idle count needs the flag).
#include <cstdint>
#include <ostream>
#include <string>

#include <systemc>

#include "hw/datapath/hw_forms.hpp"
#include "hw/modules/channels.hpp"
#include "hw/modules/stage.hpp"

namespace ptp::hw {

// The splitter's status registers as one flat record (the `counts` port), with busy: a split is in
// progress (its children still leaving).
struct SplitCounts {
  uint64_t triangles_in = 0, culled_near = 0, culled_degenerate = 0, triangles_split = 0, split_limited = 0;
  uint64_t split_children = 0, split_vertices = 0;
  int max_depth = 0;
  bool busy = false;
};
inline bool operator==(const SplitCounts& a, const SplitCounts& b) {
  return a.triangles_in == b.triangles_in && a.culled_near == b.culled_near &&
         a.culled_degenerate == b.culled_degenerate && a.triangles_split == b.triangles_split &&
         a.split_limited == b.split_limited && a.split_children == b.split_children &&
         a.split_vertices == b.split_vertices && a.max_depth == b.max_depth && a.busy == b.busy;
}
inline std::ostream& operator<<(std::ostream& o, const SplitCounts& x) {
  return o << "SplitCounts{" << x.triangles_in << (x.busy ? " busy" : "") << "}";
}
inline void sc_trace(sc_core::sc_trace_file* tf, const SplitCounts& x, const std::string& n) {
  sc_core::sc_trace(tf, x.triangles_in, n + ".triangles_in");
}

template <int LANES>
struct Splitter : Stage {
  static_assert(LANES >= 1 && LANES <= MAX_LANES, "1..MAX_LANES splitter lanes");

  sc_core::sc_in<StageVertex> in_data;
  sc_core::sc_out<SplitHeader> out_hdr;
  Lanes<sc_core::sc_out<TriLane>, LANES> out_lane;  // (one lane: a plain port, channels.hpp "a block's lanes")
  sc_core::sc_out<SplitCounts> counts;  // the status registers below and busy, as the host reads them

  // status registers
  uint64_t triangles_in = 0, culled_near = 0, culled_degenerate = 0, triangles_split = 0, split_limited = 0,
           split_children = 0, split_vertices = 0;
  int max_depth = 0;
  uint64_t child_cycles = 0;  // cycles spent issuing children (not on the port: the clocks after a
                              // split's first with the output free while busy, which the ports show)
  // registers exposed to the trace
  int r_k = 0;        // depth of the split in progress
  bool r_busy = false;

  explicit Splitter(sc_core::sc_module_name n) : Stage(n) {}

  // --- the stage wrapper's interface (stage.hpp) ------------------------------------------------
  void reset_block() override {
    triangles_in = 0;
    culled_near = 0;
    culled_degenerate = 0;
    triangles_split = 0;
    split_limited = 0;
    split_children = 0;
    split_vertices = 0;
    max_depth = 0;
    child_cycles = 0;
    r_k = 0;
    r_busy = false;
    slot0_ = 0;
    slot1_ = 1;
    slot2_ = 2;
    pos_ = 0;
    k_ = 0;
    n_ = 1;
    ci_ = 0;
    cj_ = 0;
    cdown_ = false;
    busy_ = false;
    SplitCounts k;  // (all zero; not from the registers just reset: ICSC's I12)
    counts.write(k);
  }
  void latch() override { hold_ = in_data.read(); }
  bool accept(bool from_skid) override {
    StageVertex x;  // (a local: wires)
    if (from_skid)  // (an if, not ?: — ICSC has no conditional operator on records)
      x = hold_;
    else
      x = in_data.read();
    return vertex(x, this->count_en.read());
  }
  bool busy() const override { return busy_; }
  bool resume(bool first) override {
    if (!first) ++child_cycles;  // (the clocks after the split's first: its first child leaves
                                 // in the clock that takes the triangle's last vertex)
    emit_children();
    return true;
  }

 private:
  StageVertex hold_;  // the skid register
  // triangle assembly: the three slot registers and which holds x0, x1, x2 (scalar registers, no
  // arrays: ICSC copies a register array as a whole, which Yosys rejects, finding I7)
  StageVertex reg0_, reg1_, reg2_;
  int slot0_ = 0, slot1_ = 1, slot2_ = 2;
  int pos_ = 0;
  // the split in progress: the parent's vertex states (flat StageVertex records: only their state
  // fields are used) and its face cross product
  StageVertex pa_, pb_, pc_;
  int64_t cross0_ = 0, cross1_ = 0, cross2_ = 0;
  int k_ = 0, n_ = 1, ci_ = 0, cj_ = 0;
  bool cdown_ = false, busy_ = false;
  bool fits_ = true;  // the unrounded grid points fit 64-bit words (dp::cover_fits64)

  // LANES children (or what is left) into the output register.
  // (The registers are copied into locals here, and in vertex(), before they go to a function by
  // reference: ICSC does not see an array field of a member record read through a reference
  // parameter, and makes the member a latch instead of a register.)
  void emit_children() {
    dp::VertexState pa, pb, pc;
    pa_.get_state(pa);
    pb_.get_state(pb);
    pc_.get_state(pc);
    SplitHeader h;
    h.cross0 = cross0_;
    h.cross1 = cross1_;
    h.cross2 = cross2_;
    for (int q = 0; q < LANES; ++q) {
      if (busy_) {
        int ci[3], cj[3];
        dp::child_corners(ci_, cj_, cdown_, ci, cj);
        TriLane lane;
        for (int c = 0; c < 3; ++c) {
          dp::VertexFrac f;
          dp::VertexState s;
          dp::child_vertex(pa, pb, pc, ci[c], cj[c], k_, s);
          lane.set_state(c, s);
          lane.set_index(c, dp::child_index_hw(pa, pb, pc, ci[c], cj[c], k_, fits_, f));
          lane.set_frac(c, f);
        }
        lane_write(out_lane, q, lane);
        h.mask |= 1u << q;
        busy_ = dp::next_child(ci_, cj_, cdown_, n_);  // in the order of dp::split_triangle
      }
    }
    out_hdr.write(h);
    r_busy = busy_;
    write_counts();
  }

  void write_counts() {
    SplitCounts k;
    k.triangles_in = triangles_in;
    k.culled_near = culled_near;
    k.culled_degenerate = culled_degenerate;
    k.triangles_split = triangles_split;
    k.split_limited = split_limited;
    k.split_children = split_children;
    k.split_vertices = split_vertices;
    k.max_depth = max_depth;
    k.busy = busy_;
    counts.write(k);
  }

  // One triangle (a, b, c) in winding order; returns whether it filled the output register.
  // (One return at the end, here and in vertex(): ICSC takes no code after a return.)
  bool triangle(const StageVertex& a, const StageVertex& b, const StageVertex& c, const dp::FrameRegs& g, bool cnt) {
    bool filled = false;
    if (cnt) ++triangles_in;
    dp::VertexState sa, sb, sc;
    a.get_state(sa);
    b.get_state(sb);
    c.get_state(sc);
    const dp::VertexIndex ia = a.index(), ib = b.index(), ic = c.index();
    const int64_t l_bc = dp::min64(b.l, c.l);
    const int64_t l_vm = dp::min64(a.l, l_bc);
    if (l_vm < g.l_near) {
      if (cnt) ++culled_near;
    } else {
      bool limited = false;
      const int64_t measure = dp::split_measure(sa, sb, sc, ia, ib, ic);
      const int k = dp::split_depth_hw(measure, l_vm, g.k_max, limited);
      int32_t va[3], vb[3], vc[3];
      a.get_v(va);
      b.get_v(vb);
      c.get_v(vc);
      dp::Cross cross;
      dp::face_cross(va, vb, vc, cross);
      if (k == 0) {
        TriLane lane;
        lane.set_state(0, sa);
        lane.set_state(1, sb);
        lane.set_state(2, sc);
        lane.set_index(0, ia);
        lane.set_index(1, ib);
        lane.set_index(2, ic);
        if (g.coverage_exact) {  // the index unit's remainders (here recomputed from d, l and N)
          lane.set_frac(0, dp::vertex_frac(sa, ia));
          lane.set_frac(1, dp::vertex_frac(sb, ib));
          lane.set_frac(2, dp::vertex_frac(sc, ic));
        }
        lane_write(out_lane, 0, lane);
        SplitHeader h;
        h.mask = 1;
        h.k0 = true;
        h.set_face(cross);
        out_hdr.write(h);
        filled = true;
      } else if (cross.zero()) {
        if (cnt) ++culled_degenerate;
      } else {
        if (cnt) {
          ++triangles_split;
          if (limited) ++split_limited;
          if (k > max_depth) max_depth = k;
          split_children += uint64_t(dp::child_count(k));
          split_vertices += uint64_t(dp::grid_vertex_count(k));
        }
        fits_ = dp::cover_fits64(sa, sb, sc, k);
        pa_.set_state(sa);
        pb_.set_state(sb);
        pc_.set_state(sc);
        cross0_ = cross.n[0];
        cross1_ = cross.n[1];
        cross2_ = cross.n[2];
        k_ = k;
        n_ = 1 << k;
        ci_ = 0;
        cj_ = 0;
        cdown_ = false;
        busy_ = true;
        r_k = k;
        // the children leave through resume(), called by the stage in this clock (one call site
        // of emit_children: ICSC inlines every call, docs/hw.md)
      }
    }
    write_counts();  // (a split writes them again with busy in resume(), in this clock)
    return filled;
  }

  // One vertex from the index unit; returns whether it filled the output register.
  bool vertex(const StageVertex& x, bool cnt) {
    bool filled = false;
    if (x.eop) {
      SplitHeader h;
      h.eop = true;
      out_hdr.write(h);
      filled = true;
    } else if (x.first) {
      slot0_ = 0;
      slot1_ = 1;
      slot2_ = 2;
      reg0_ = x;
      pos_ = 1;
    } else {
      bool complete = true;
      if (pos_ < 3) {  // the start triangle's second and third vertices
        set_reg(pos_ == 1 ? slot1_ : slot2_, x);
        ++pos_;
        complete = pos_ == 3;
      } else {
        int slot[3];
        slot[0] = slot0_;
        slot[1] = slot1_;
        slot[2] = slot2_;
        const int fresh = dp::step_slots(x.swap, slot);  // the swap rule of hw/datapath/decoder.hpp
        slot0_ = slot[0];
        slot1_ = slot[1];
        slot2_ = slot[2];
        set_reg(fresh, x);
      }
      if (complete) {
        StageVertex a, b, c;
        get_reg(slot0_, a);
        get_reg(slot1_, b);
        get_reg(slot2_, c);
        dp::FrameRegs g;
        this->frame_regs(g);
        filled = triangle(a, b, c, g, cnt);
      }
    }
    return filled;
  }

  // The slot registers by number.
  void set_reg(int i, const StageVertex& x) {
    if (i == 0)
      reg0_ = x;
    else if (i == 1)
      reg1_ = x;
    else
      reg2_ = x;
  }
  void get_reg(int i, StageVertex& x) const {
    if (i == 0)
      x = reg0_;
    else if (i == 1)
      x = reg1_;
    else
      x = reg2_;
  }
};

}  // namespace ptp::hw

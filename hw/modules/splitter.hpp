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
#include <systemc>

#include "hw/datapath/hw_forms.hpp"
#include "hw/modules/channels.hpp"
#include "hw/modules/stage.hpp"

namespace ptp::hw {

template <int LANES>
struct Splitter : Stage {
  static_assert(LANES >= 1 && LANES <= MAX_LANES, "1..MAX_LANES splitter lanes");

  sc_core::sc_in<StageVertex> in_data;
  sc_core::sc_out<SplitHeader> out_hdr;
  sc_core::sc_out<TriLane> out_lane[LANES];

  // status registers
  uint64_t triangles_in = 0, culled_near = 0, culled_degenerate = 0, triangles_split = 0, split_limited = 0,
           split_children = 0, split_vertices = 0;
  int max_depth = 0;
  uint64_t child_cycles = 0;  // cycles spent issuing children
  // registers exposed to the trace
  int r_k = 0;        // depth of the split in progress
  bool r_busy = false;

  explicit Splitter(sc_core::sc_module_name n) : Stage(n) {}

  // --- the stage wrapper's interface (stage.hpp) ------------------------------------------------
  void reset_block() override {
    triangles_in = culled_near = culled_degenerate = triangles_split = split_limited = split_children = 0;
    split_vertices = 0;
    max_depth = 0;
    child_cycles = 0;
    r_k = 0;
    r_busy = false;
    slot_[0] = 0;
    slot_[1] = 1;
    slot_[2] = 2;
    pos_ = 0;
    k_ = 0;
    n_ = 1;
    ci_ = cj_ = 0;
    cdown_ = busy_ = false;
  }
  void latch() override { hold_ = in_data.read(); }
  bool accept(bool from_skid) override { return vertex(from_skid ? hold_ : in_data.read(), this->count_en.read()); }
  bool busy() const override { return busy_; }
  bool resume() override {
    ++child_cycles;
    emit_children();
    return true;
  }

 private:
  StageVertex hold_;  // the skid register
  // triangle assembly: the three slot registers and which holds x0, x1, x2
  StageVertex reg_[3];
  int slot_[3] = {0, 1, 2};
  int pos_ = 0;
  // the split in progress
  dp::VertexState pa_{}, pb_{}, pc_{};
  dp::Cross cross_{{0, 0, 0}};
  int k_ = 0, n_ = 1, ci_ = 0, cj_ = 0;
  bool cdown_ = false, busy_ = false;
  bool fits_ = true;  // the unrounded grid points fit 64-bit words (dp::cover_fits64)

  // LANES children (or what is left) into the output register.
  void emit_children() {
    SplitHeader h;
    h.cross = cross_;
    for (int q = 0; q < LANES; ++q) {
      if (busy_) {
        int ci[3], cj[3];
        dp::child_corners(ci_, cj_, cdown_, ci, cj);
        TriLane lane;
        for (int c = 0; c < 3; ++c) {
          lane.s[c] = dp::child_vertex(pa_, pb_, pc_, ci[c], cj[c], k_);
          lane.idx[c] = dp::child_index_hw(pa_, pb_, pc_, ci[c], cj[c], k_, fits_, &lane.f[c]);
        }
        out_lane[q].write(lane);
        h.mask |= 1u << q;
        busy_ = dp::next_child(ci_, cj_, cdown_, n_);  // in the order of dp::split_triangle
      }
    }
    out_hdr.write(h);
    r_busy = busy_;
  }

  // One triangle (a, b, c) in winding order; returns whether it filled the output register.
  bool triangle(const StageVertex& a, const StageVertex& b, const StageVertex& c, const dp::FrameRegs& g, bool cnt) {
    if (cnt) ++triangles_in;
    const int64_t l_vm = dp::min64(a.s.l, dp::min64(b.s.l, c.s.l));
    if (l_vm < g.l_near) {
      if (cnt) ++culled_near;
      return false;
    }
    bool limited = false;
    const int k = dp::split_depth_hw(dp::split_measure(a.s, b.s, c.s, a.idx, b.idx, c.idx), l_vm, g.k_max, &limited);
    const dp::Cross cross = dp::face_cross(a.v, b.v, c.v);
    if (k == 0) {
      TriLane lane;
      lane.s[0] = a.s;
      lane.s[1] = b.s;
      lane.s[2] = c.s;
      lane.idx[0] = a.idx;
      lane.idx[1] = b.idx;
      lane.idx[2] = c.idx;
      if (g.coverage_exact) {  // the index unit's remainders (here recomputed from d, l and N)
        lane.f[0] = dp::vertex_frac(a.s, a.idx);
        lane.f[1] = dp::vertex_frac(b.s, b.idx);
        lane.f[2] = dp::vertex_frac(c.s, c.idx);
      }
      out_lane[0].write(lane);
      SplitHeader h;
      h.mask = 1;
      h.k0 = true;
      h.cross = cross;
      out_hdr.write(h);
      return true;
    }
    if (cross.zero()) {
      if (cnt) ++culled_degenerate;
      return false;
    }
    if (cnt) {
      ++triangles_split;
      if (limited) ++split_limited;
      if (k > max_depth) max_depth = k;
      split_children += uint64_t(dp::child_count(k));
      split_vertices += uint64_t(dp::grid_vertex_count(k));
    }
    fits_ = dp::cover_fits64(a.s, b.s, c.s, k);
    pa_ = a.s;
    pb_ = b.s;
    pc_ = c.s;
    cross_ = cross;
    k_ = k;
    n_ = 1 << k;
    ci_ = cj_ = 0;
    cdown_ = false;
    busy_ = true;
    r_k = k;
    emit_children();
    return true;
  }

  // One vertex from the index unit; returns whether it filled the output register.
  bool vertex(const StageVertex& x, bool cnt) {
    if (x.eop) {
      SplitHeader h;
      h.eop = true;
      out_hdr.write(h);
      return true;
    }
    if (x.first) {
      slot_[0] = 0;
      slot_[1] = 1;
      slot_[2] = 2;
      reg_[0] = x;
      pos_ = 1;
      return false;
    }
    if (pos_ < 3) {  // the start triangle's second and third vertices
      reg_[slot_[pos_]] = x;
      ++pos_;
      if (pos_ < 3) return false;
    } else {
      reg_[dp::step_slots(x.swap, slot_)] = x;  // the swap rule of hw/datapath/decoder.hpp
    }
    return triangle(reg_[slot_[0]], reg_[slot_[1]], reg_[slot_[2]], this->regs_, cnt);
  }
};

}  // namespace ptp::hw

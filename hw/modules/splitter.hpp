#pragma once
// Fig. 3 block 2, the Sierpinski triangle-splitting block, with the strip's triangle assembly in
// front of it.
//
// Triangle assembly: the last three vertices of the strip are held in three slot registers; a
// start triangle is (x0, x1, x2) and a step vertex forms (x0, x2, new) or (x2, x1, new) by its swap
// bit (the rule of hw/datapath/decoder.hpp), so every triangle keeps the mesh's winding.
//
// Per triangle, in the order of dp::process_triangle (so the counters match the fast model):
//   near cull (l_vm < l_near) -> split depth k (eq. 13, dp::split_depth_hw) -> face cross product
//   (the normal block's multiplier half, from the grid vertices, in parallel with stage 1);
//   k = 0: the triangle goes on as lane 0 of a bundle (its degenerate check comes in the
//          intersection-fact block, where processor.hpp makes it: only if eq. 7 holds);
//   k > 0: a zero cross product culls it as degenerate (nothing to split), otherwise the 4^k
//          children (eq. 14, dp::child_vertex composed k times, one floor) leave LANES per clock,
//          each lane with its three child vertices' indices (eqs. 4, 6, dp::ray_index_hw).
// While children are issued the block takes no new vertex (one may wait in the skid buffer).
#include <systemc>

#include "hw/datapath/hw_forms.hpp"
#include "hw/modules/channels.hpp"

namespace ptp::hw {

template <int LANES>
struct Splitter : sc_core::sc_module {
  static_assert(LANES >= 1 && LANES <= MAX_LANES, "1..MAX_LANES splitter lanes");

  sc_core::sc_in<bool> clk;
  sc_core::sc_in<bool> rst;
  sc_core::sc_in<FrameCfg> cfg;
  sc_core::sc_in<bool> count_en;

  sc_core::sc_in<bool> in_valid;
  sc_core::sc_in<StageVertex> in_data;
  sc_core::sc_out<bool> in_ready;

  sc_core::sc_out<bool> out_valid;
  sc_core::sc_out<SplitHeader> out_hdr;
  sc_core::sc_out<TriLane> out_lane[LANES];
  sc_core::sc_in<bool> out_ready;

  // status registers
  uint64_t triangles_in = 0, culled_near = 0, culled_degenerate = 0, triangles_split = 0, split_limited = 0,
           split_children = 0, split_vertices = 0;
  int max_depth = 0;
  StageActivity act;
  uint64_t child_cycles = 0;  // cycles spent issuing children
  // registers exposed to the trace
  int r_k = 0;        // depth of the split in progress
  bool r_busy = false;

  SC_HAS_PROCESS(Splitter);
  explicit Splitter(sc_core::sc_module_name n) : sc_core::sc_module(n) {
    SC_CTHREAD(run, clk.pos());
    reset_signal_is(rst, true);
  }

 private:
  dp::FrameRegs regs_;
  // triangle assembly
  StageVertex slot_[3];
  int i0_ = 0, i1_ = 1, i2_ = 2, pos_ = 0;
  // the split in progress
  dp::VertexState pa_{}, pb_{}, pc_{};
  dp::Cross cross_{{0, 0, 0}};
  int k_ = 0, n_ = 1, ci_ = 0, cj_ = 0;
  bool cdown_ = false, busy_ = false;
  bool out_v_ = false;

  void clear_state() {
    triangles_in = culled_near = culled_degenerate = triangles_split = split_limited = split_children = 0;
    split_vertices = 0;
    max_depth = 0;
    act.clear();
    child_cycles = 0;
    r_k = 0;
    r_busy = false;
    i0_ = 0;
    i1_ = 1;
    i2_ = 2;
    pos_ = 0;
    k_ = 0;
    n_ = 1;
    ci_ = cj_ = 0;
    cdown_ = busy_ = false;
    out_v_ = false;
  }

  // LANES children (or what is left) into the output register.
  void emit_children() {
    SplitHeader h;
    h.cross = cross_;
    for (int q = 0; q < LANES; ++q) {
      if (busy_) {
        int ci[3], cj[3];
        if (!cdown_) {  // "up" child (i,j) (i+1,j) (i,j+1)
          ci[0] = ci_; cj[0] = cj_; ci[1] = ci_ + 1; cj[1] = cj_; ci[2] = ci_; cj[2] = cj_ + 1;
        } else {        // "down" child (i+1,j) (i+1,j+1) (i,j+1)
          ci[0] = ci_ + 1; cj[0] = cj_; ci[1] = ci_ + 1; cj[1] = cj_ + 1; ci[2] = ci_; cj[2] = cj_ + 1;
        }
        TriLane lane;
        for (int c = 0; c < 3; ++c) {
          lane.s[c] = dp::child_vertex(pa_, pb_, pc_, ci[c], cj[c], k_);
          lane.idx[c] = dp::ray_index_hw(lane.s[c]);
        }
        out_lane[q].write(lane);
        h.mask |= 1u << q;
        // next child, in the order of dp::split_triangle
        if (!cdown_ && ci_ + cj_ + 1 < n_) {
          cdown_ = true;
        } else {
          cdown_ = false;
          ++ci_;
          if (ci_ + cj_ >= n_) { ci_ = 0; ++cj_; }
        }
        if (cj_ >= n_) busy_ = false;
      }
    }
    out_hdr.write(h);
    out_v_ = true;
  }

  // One triangle (a, b, c) in winding order.
  void triangle(const StageVertex& a, const StageVertex& b, const StageVertex& c, const dp::FrameRegs& g, bool cnt) {
    if (cnt) ++triangles_in;
    const int64_t l_vm = dp::min64(a.s.l, dp::min64(b.s.l, c.s.l));
    if (l_vm < g.l_near) {
      if (cnt) ++culled_near;
      return;
    }
    bool limited = false;
    const int k = dp::split_depth_hw(dp::delta_d_max(a.s, b.s, c.s), l_vm, g.k_max, &limited);
    const dp::Cross cross = dp::face_cross(a.v, b.v, c.v);
    if (k == 0) {
      TriLane lane;
      lane.s[0] = a.s;
      lane.s[1] = b.s;
      lane.s[2] = c.s;
      lane.idx[0] = a.idx;
      lane.idx[1] = b.idx;
      lane.idx[2] = c.idx;
      out_lane[0].write(lane);
      SplitHeader h;
      h.mask = 1;
      h.k0 = true;
      h.cross = cross;
      out_hdr.write(h);
      out_v_ = true;
      return;
    }
    if (cross.zero()) {
      if (cnt) ++culled_degenerate;
      return;
    }
    if (cnt) {
      ++triangles_split;
      if (limited) ++split_limited;
      if (k > max_depth) max_depth = k;
      split_children += uint64_t(dp::child_count(k));
      split_vertices += uint64_t(dp::grid_vertex_count(k));
    }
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
  }

  // One vertex from the index unit.
  void vertex(const StageVertex& x, bool cnt) {
    if (x.eop) {
      SplitHeader h;
      h.eop = true;
      out_hdr.write(h);
      out_v_ = true;
      return;
    }
    if (x.first) {
      i0_ = 0;
      i1_ = 1;
      i2_ = 2;
      slot_[0] = x;
      pos_ = 1;
      return;
    }
    if (pos_ == 1) {
      slot_[i1_] = x;
      pos_ = 2;
      return;
    }
    if (pos_ == 2) {
      slot_[i2_] = x;
      pos_ = 3;
    } else {
      // swap 0: (x0, x2, new) reuses x1's slot; swap 1: (x2, x1, new) reuses x0's slot
      const int fresh = x.swap ? i0_ : i1_;
      slot_[fresh] = x;
      const int n0 = x.swap ? i2_ : i0_;
      const int n1 = x.swap ? i1_ : i2_;
      i0_ = n0;
      i1_ = n1;
      i2_ = fresh;
    }
    triangle(slot_[i0_], slot_[i1_], slot_[i2_], regs_, cnt);
  }

 public:
  void run() {
    bool rdy = true, hold_v = false;
    StageVertex hold;
    clear_state();
    in_ready.write(true);
    out_valid.write(false);
    bool ov_q = false, rdy_q = true;  // what the output signals hold (written only on a change)
    regs_ = cfg.read().regs;  // the frame registers are stable from reset to frame_done
    wait();
    while (true) {
      const bool taken = out_v_ && out_ready.read();
      if (taken) { out_v_ = false; ++act.out; }
      const bool arrived = rdy && in_valid.read();
      if (arrived) ++act.in;
      if (out_v_) ++act.stall;
      bool used = false;
      if (!out_v_) {
        if (busy_) {
          emit_children();
          ++child_cycles;
        } else if (hold_v) {
          vertex(hold, count_en.read());
          hold_v = false;
        } else if (arrived) {
          vertex(in_data.read(), count_en.read());
          used = true;
        } else {
          ++act.idle;
        }
      }
      if (arrived && !used) {
        hold = in_data.read();
        hold_v = true;
      }
      r_busy = busy_;
      rdy = !hold_v;
      if (out_v_ != ov_q) {
        out_valid.write(out_v_);
        ov_q = out_v_;
      }
      if (rdy != rdy_q) {
        in_ready.write(rdy);
        rdy_q = rdy;
      }
      wait();
    }
  }
};

}  // namespace ptp::hw

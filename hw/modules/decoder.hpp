#pragma once
// The processor's input side (Fig. 3's first block): one stream decoder per special processor,
// fed by the stream dispatcher (dispatch.hpp).
//
// StreamDecoder is the offset decoder of eq. (2) in hardware: a FIFO of DEC_FIFO_BEATS beats (a
// memory macro, dec_fifo_ram.hpp, with a two-entry bypass: a beat can leave the FIFO in the clock
// it arrives, as from a register file), a window of DEC_WINDOW_WORDS words in front of the bit reader, and the strip state (three vertex
// registers and which holds x0, x1, x2). Per clock it moves one beat from the FIFO into the
// window and hands one strip vertex {v, first, swap, eop} to the vertex unit: a strip start
// (dp::read_strip_start) gives three vertices in three clocks, a step (dp::read_step, the
// parallelogram dp::step_predict, dp::step_slots) one; every triangle also goes into the triangle
// history (HIST_TRIS triangles, one push per clock: dec_hist_cell.hpp), which an attached start
// and a reused vertex read. It decodes a start only with dp::start_bits_max bits in the window and a step only
// with dp::step_bits, the longest step (or
// with the chunk's last word in), so a field never reads past what has arrived. At the end of a chunk it drops the window and toggles
// chunk_done for the dispatcher.
#include <cstdint>
#include <ostream>
#include <string>

#include <systemc>

#include "hw/datapath/decoder.hpp"
#include "hw/modules/channels.hpp"
#include "hw/modules/dec_fifo_ram.hpp"
#include "hw/modules/dec_hist_cell.hpp"

namespace ptp::hw {

constexpr int DEC_FIFO_ADDR_BITS = 12;
constexpr int DEC_FIFO_BEATS = 1 << DEC_FIFO_ADDR_BITS;  // per decoder: 64 KiB, about 1.5 chunks of 2^14 triangles
constexpr uint32_t DEC_FIFO_MASK = uint32_t(DEC_FIFO_BEATS) - 1u;
constexpr int DEC_WINDOW_WORDS = 6;   // a long strip start (15 + 9 x 24 bits) from any bit of word 0
static_assert((DEC_FIFO_BEATS & (DEC_FIFO_BEATS - 1)) == 0, "the FIFO depth is a power of two");
static_assert(DEC_WINDOW_WORDS == 6, "the window is six scalar registers, win0_ .. win5_");

// What the host reads of the decoder besides its data ports (the `status` port, written every
// clock): its phase and FIFO level registers, and whether this clock counted as idle (no chunk)
// or starved (the stream's bits not yet there). --model rtl counts the decoder's idle and starve
// clocks from it and the cycle model's idle clock stop reads the level and the phase.
struct DecStatus {
  int phase = 0;
  uint32_t level = 0;
  bool idle = false, starve = false;
};
inline bool operator==(const DecStatus& a, const DecStatus& b) {
  return a.phase == b.phase && a.level == b.level && a.idle == b.idle && a.starve == b.starve;
}
inline std::ostream& operator<<(std::ostream& o, const DecStatus& x) {
  return o << "DecStatus{" << x.phase << " " << x.level << (x.idle ? " idle" : "") << (x.starve ? " starve" : "") << "}";
}
inline void sc_trace(sc_core::sc_trace_file* tf, const DecStatus& x, const std::string& n) {
  sc_core::sc_trace(tf, x.level, n + ".level");
}

struct StreamDecoder : sc_core::sc_module {
  sc_core::sc_in<bool> clk;
  sc_core::sc_in<bool> rst;
  sc_core::sc_in<FrameCfg> cfg;

  sc_core::sc_in<bool> in_valid;  // beats from the dispatcher
  sc_core::sc_in<StreamBeat> in_data;
  sc_core::sc_out<bool> in_ready;

  sc_core::sc_out<bool> out_valid;  // strip vertices to the vertex unit
  sc_core::sc_out<SrcVertex> out_data;
  sc_core::sc_in<bool> out_ready;

  sc_core::sc_out<bool> chunk_done;  // toggles when a chunk has been decoded
  sc_core::sc_out<DecStatus> status;  // the phase, the FIFO level and this clock's idle/starve

  enum Phase { DESC = 0, START = 1, SV1 = 2, SV2 = 3, STEP = 4, EOPV = 5 };

  // status registers
  StageActivity act;     // in: beats, out: vertices, starve: clocks waiting for the stream's bits
  uint64_t chunks = 0, strips = 0, vertices = 0;
  uint32_t max_level = 0;  // most beats the FIFO held
  // registers exposed to the trace
  int r_phase = DESC;
  uint32_t r_level = 0;

  DecFifoRam<DEC_FIFO_ADDR_BITS> fifo{"fifo"};  // the FIFO's beats (a memory macro)

  SC_HAS_PROCESS(StreamDecoder);
  explicit StreamDecoder(sc_core::sc_module_name n) : sc_core::sc_module(n) {
    fifo.clk(clk);
    fifo.we(f_we_);
    fifo.waddr(f_waddr_);
    fifo.wdata0(f_wdata0_);
    fifo.wdata1(f_wdata1_);
    fifo.raddr(f_raddr_);
    fifo.rdata0(f_rdata0_);
    fifo.rdata1(f_rdata1_);
#ifdef __SC_TOOL__
    for (int i = 0; i < dp::HIST_TRIS; ++i) {
      hcell_[i].clk(clk);
      hcell_[i].rst(rst);
      hcell_[i].we(h_we_);
      if (i > 0) hcell_[i].bind_after(hcell_[i - 1]);
    }
    hcell_[0].d0(h_d0_);
    hcell_[0].d1(h_d1_);
    hcell_[0].d2(h_d2_);
    hcell_[0].d3(h_d3_);
    hcell_[0].d4(h_d4_);
    hcell_[0].d5(h_d5_);
    hcell_[0].d6(h_d6_);
    hcell_[0].d7(h_d7_);
    hcell_[0].d8(h_d8_);
#endif
    SC_CTHREAD(run, clk.pos());
    reset_signal_is(rst, true);
  }

 private:
  // the macro's ports: its write (registered here, taken at the next edge) and its read address (the
  // FIFO's head, registered here: its data comes back in the next clock)
  sc_core::sc_signal<bool> f_we_{"f_we_"};
  sc_core::sc_signal<uint32_t> f_waddr_{"f_waddr_"}, f_raddr_{"f_raddr_"};
  sc_core::sc_signal<uint64_t> f_wdata0_{"f_wdata0_"}, f_wdata1_{"f_wdata1_"};
  sc_core::sc_signal<uint64_t> f_rdata0_{"f_rdata0_"}, f_rdata1_{"f_rdata1_"};
  // The window, the strip's three vertex registers (x<r><q>_: register r, component q) and which of
  // them hold x0, x1, x2 (s0_, s1_, s2_) are scalars, no arrays: ICSC writes a register array's next
  // state as one whole-array copy (`x__next = x_;`), which Yosys 0.55 rejects (finding I7). The
  // datapath reads the window as an array (get_win: a local copy, wires) and the registers by number.
  uint64_t win0_ = 0, win1_ = 0, win2_ = 0, win3_ = 0, win4_ = 0, win5_ = 0;
  int32_t x00_ = 0, x01_ = 0, x02_ = 0, x10_ = 0, x11_ = 0, x12_ = 0, x20_ = 0, x21_ = 0, x22_ = 0;
  int s0_ = 0, s1_ = 1, s2_ = 2;
  // The triangle history: HIST_TRIS triangles by number (0 = the newest), dp::TriHistory's
  // contents. A push is registered here (h_we_, h_d*: this clock's triangle) and taken by the cells
  // at the next edge, so a read forwards it itself (the bypass: with a push pending, triangle 0 is
  // h_d*, triangle k > 0 is cell k - 1). The RTL's cells are DecHistCell registers, a shift
  // register (dec_hist_cell.hpp: ICSC writes them element by element, a member array it copies
  // whole, which Yosys 0.55 does not read: I14). The simulation keeps the same contents as a ring
  // (cell c at hring_[(hhead_ - 1 - c) mod HIST_TRIS]: no 576 words moved a triangle, and no
  // 64 clocked processes a decoder); rtl.decoder checks the two against each other every clock.
#ifdef __SC_TOOL__
  sc_core::sc_vector<DecHistCell> hcell_{"hcell_", dp::HIST_TRIS};
  sc_core::sc_signal<bool> h_we_{"h_we_"};
  sc_core::sc_signal<int32_t> h_d0_{"h_d0_"}, h_d1_{"h_d1_"}, h_d2_{"h_d2_"}, h_d3_{"h_d3_"}, h_d4_{"h_d4_"},
      h_d5_{"h_d5_"}, h_d6_{"h_d6_"}, h_d7_{"h_d7_"}, h_d8_{"h_d8_"};
  bool h_pend() const { return h_we_.read(); }
  int32_t h_pend_word(int i) const {  // word i (vertex i / 3, component i % 3) of the pending push
    int32_t v = h_d8_.read();
    if (i == 0) v = h_d0_.read();
    if (i == 1) v = h_d1_.read();
    if (i == 2) v = h_d2_.read();
    if (i == 3) v = h_d3_.read();
    if (i == 4) v = h_d4_.read();
    if (i == 5) v = h_d5_.read();
    if (i == 6) v = h_d6_.read();
    if (i == 7) v = h_d7_.read();
    return v;
  }
  int32_t h_cell_word(uint32_t c, int i) const {  // word i of cell c
    int32_t v = hcell_[c].q8.read();
    if (i == 0) v = hcell_[c].q0.read();
    if (i == 1) v = hcell_[c].q1.read();
    if (i == 2) v = hcell_[c].q2.read();
    if (i == 3) v = hcell_[c].q3.read();
    if (i == 4) v = hcell_[c].q4.read();
    if (i == 5) v = hcell_[c].q5.read();
    if (i == 6) v = hcell_[c].q6.read();
    if (i == 7) v = hcell_[c].q7.read();
    return v;
  }
  void h_reset() { h_we_.write(false); }
  void h_commit(bool push, const int32_t t[9]) {  // the end of every clock: this clock's push, if any
    h_we_.write(push);
    if (push) {
      h_d0_.write(t[0]);
      h_d1_.write(t[1]);
      h_d2_.write(t[2]);
      h_d3_.write(t[3]);
      h_d4_.write(t[4]);
      h_d5_.write(t[5]);
      h_d6_.write(t[6]);
      h_d7_.write(t[7]);
      h_d8_.write(t[8]);
    }
  }
#else
  int32_t hring_[dp::HIST_TRIS][9] = {};
  uint32_t hhead_ = 0;  // where the ring's next cell 0 goes
  bool h_we_ = false;
  int32_t h_d_[9] = {};
  bool h_pend() const { return h_we_; }
  int32_t h_pend_word(int i) const { return h_d_[i]; }
  int32_t h_cell_word(uint32_t c, int i) const { return hring_[(hhead_ - 1u - c) & uint32_t(dp::HIST_TRIS - 1)][i]; }
  void h_reset() {
    h_we_ = false;
    hhead_ = 0;
  }
  void h_commit(bool push, const int32_t t[9]) {
    if (h_we_) {  // the cells take the pending push (the RTL's shift at this edge)
      for (int i = 0; i < 9; ++i) hring_[hhead_][i] = h_d_[i];
      hhead_ = (hhead_ + 1u) & uint32_t(dp::HIST_TRIS - 1);
    }
    h_we_ = push;
    if (push)
      for (int i = 0; i < 9; ++i) h_d_[i] = t[i];
  }
#endif
  int32_t hist_word(uint32_t k, int i) const {  // word i of the history's triangle k, the bypass first
    bool pend = h_pend();
    uint32_t c = (pend ? k - 1u : k) & uint32_t(dp::HIST_TRIS - 1);
    int32_t v = h_cell_word(c, i);
    if (pend && k == 0) v = h_pend_word(i);
    return v;
  }
  void hist_tri(uint32_t k, int32_t t[3][3]) const {  // triangle k
    for (int j = 0; j < 3; ++j)
      for (int q = 0; q < 3; ++q) t[j][q] = hist_word(k, 3 * j + q);
  }
  void hist_vertex(uint32_t k, uint32_t j, int32_t v[3]) const {  // vertex j of triangle k (j = 3 reads 2)
    int jj = j > 2 ? 2 : int(j);
    for (int q = 0; q < 3; ++q) v[q] = hist_word(k, 3 * jj + q);
  }

  void get_win(uint64_t w[DEC_WINDOW_WORDS]) const {
    w[0] = win0_;
    w[1] = win1_;
    w[2] = win2_;
    w[3] = win3_;
    w[4] = win4_;
    w[5] = win5_;
  }
  void clear_win() {
    win0_ = 0;
    win1_ = 0;
    win2_ = 0;
    win3_ = 0;
    win4_ = 0;
    win5_ = 0;
  }
  void shift_win() {  // drop word 0
    win0_ = win1_;
    win1_ = win2_;
    win2_ = win3_;
    win3_ = win4_;
    win4_ = win5_;
    win5_ = 0;
  }
  void load_win(int at, uint64_t a, uint64_t b) {  // a beat into words at, at + 1 (at <= 4)
    if (at == 0) {
      win0_ = a;
      win1_ = b;
    } else if (at == 1) {
      win1_ = a;
      win2_ = b;
    } else if (at == 2) {
      win2_ = a;
      win3_ = b;
    } else if (at == 3) {
      win3_ = a;
      win4_ = b;
    } else {
      win4_ = a;
      win5_ = b;
    }
  }
  void get_x(int r, int32_t v[3]) const {  // vertex register r
    if (r == 0) {
      v[0] = x00_;
      v[1] = x01_;
      v[2] = x02_;
    } else if (r == 1) {
      v[0] = x10_;
      v[1] = x11_;
      v[2] = x12_;
    } else {
      v[0] = x20_;
      v[1] = x21_;
      v[2] = x22_;
    }
  }
  void set_x(int r, const int32_t v[3]) {
    if (r == 0) {
      x00_ = v[0];
      x01_ = v[1];
      x02_ = v[2];
    } else if (r == 1) {
      x10_ = v[0];
      x11_ = v[1];
      x12_ = v[2];
    } else {
      x20_ = v[0];
      x21_ = v[1];
      x22_ = v[2];
    }
  }
  int slot(int k) const { return k == 0 ? s0_ : (k == 1 ? s1_ : s2_); }  // the register holding x_k

  // the triple x0, x1, x2 as a history entry (pushed at the end of the clock: h_commit)
  void hist_entry(int32_t t[9]) const {
    int32_t a[3], b[3], c[3];
    get_x(s0_, a);
    get_x(s1_, b);
    get_x(s2_, c);
    for (int q = 0; q < 3; ++q) {
      t[q] = a[q];
      t[3 + q] = b[q];
      t[6 + q] = c[q];
    }
  }

 public:
  void run() {
    uint32_t head = 0, tail = 0, count = 0, beats_left = 0, steps_left = 0;
    uint64_t strips_left = 0;
    int nwin = 0, pos = 0, phase = DESC;
    bool out_v = false, rdy = true, done_t = false;
    // the bypass: the beat written in the last clock (the macro takes it at the next edge)
    bool lw_v = false, we_q = false;
    uint32_t lw_a = 0, ra_q = 0;
    uint64_t lw0 = 0, lw1 = 0;
    act.clear();
    chunks = 0;
    strips = 0;
    vertices = 0;
    max_level = 0;
    clear_win();
    s0_ = 0;
    s1_ = 1;
    s2_ = 2;
    // The stream registers are stable from reset to frame_done: the bit counts are registers loaded
    // at reset, from a local (a register read in the reset section is its old value there: ICSC,
    // "Register variable cannot be read in reset section", I12), and the format itself is read from
    // cfg every clock (wires; as a register it would be arrays, base[3] and res_w[4]: I7).
    dp::StreamFormat f0;
    load_fmt(cfg.read(), f0);
    const int start_need = dp::start_bits_max(f0), step_need = dp::step_bits(f0);
    h_reset();
    in_ready.write(true);
    out_valid.write(false);
    chunk_done.write(false);
    f_we_.write(false);
    f_waddr_.write(0);
    f_wdata0_.write(0);
    f_wdata1_.write(0);
    f_raddr_.write(0);
    bool ov_q = false, rdy_q = true;  // what the output signals hold (written only on a change)
    r_phase = DESC;
    r_level = 0;
    DecStatus st0;  // (phase DESC, level 0)
    status.write(st0);
    wait();
    while (true) {
      bool idle_c = false, starve_c = false;
      dp::StreamFormat fmt;
      load_fmt(cfg.read(), fmt);
      if (out_v && out_ready.read()) {
        out_v = false;
        ++act.out;
      }
      if (out_v) ++act.stall;
      bool hpush = false;  // this clock's history push
      int32_t hent[9];
      for (int i = 0; i < 9; ++i) hent[i] = 0;
      // the FIFO's write port: one beat per clock, into the macro at the next edge
      const bool was_empty = count == 0;  // then a beat written now is the head (head == tail)
      bool wv = false;
      uint32_t wa = tail;
      uint64_t in0 = 0, in1 = 0;
      if (rdy && in_valid.read()) {
        const StreamBeat b = in_data.read();
        in0 = b.w0;
        in1 = b.w1;
        wv = true;
        tail = (tail + 1u) & DEC_FIFO_MASK;
        ++count;
        ++act.in;
        if (count > max_level) max_level = count;
      }
      // the output register: the next strip vertex
      if (!out_v) {
        SrcVertex o;
        bool emit = false, strip_end = false;
        if (phase == EOPV) {
          o.eop = true;
          emit = true;
          phase = DESC;
        } else if (phase == SV1 || phase == SV2) {
          int32_t xr[3];
          get_x(phase == SV1 ? s1_ : s2_, xr);
          o.set_v(xr);
          emit = true;
          phase = phase == SV1 ? SV2 : STEP;
          if (phase == STEP && steps_left == 0) strip_end = true;
        } else if (phase == START || phase == STEP) {
          const int avail = nwin * 64 - pos;
          if (avail >= (phase == START ? start_need : step_need) || beats_left == 0) {
            uint64_t bp = uint64_t(pos);  // the bit reader on the window (dp::read_bits)
            uint64_t w[DEC_WINDOW_WORDS];
            get_win(w);
            if (phase == START) {
              dp::StartFields sf;
              dp::VCode vc;
              int32_t xs[3][3], ht[3][3], rv[3];
              steps_left = dp::read_start_head(w, bp, fmt, vc, sf);
              uint32_t hk = sf.hist, rk = vc.hist, rj = vc.j;  // the history's entries it reads
              hist_tri(hk, ht);
              hist_vertex(rk, rj, rv);
              dp::read_start_body(w, bp, fmt, vc, ht, rv, xs, sf);
              set_x(0, xs[0]);
              set_x(1, xs[1]);
              set_x(2, xs[2]);
              s0_ = 0;
              s1_ = 1;
              s2_ = 2;
              hist_entry(hent);
              hpush = true;
              o.set_v(xs[0]);
              o.first = true;
              phase = SV1;
              ++strips;
            } else {
              dp::VCode sc;
              uint32_t swap = dp::read_step_code(w, bp, fmt, sc);
              // the step rule's registers in locals, no call in a subscript or argument (ICSC, I11)
              int ka = dp::step_keep0(swap), kb = dp::step_keep1(swap), kc = dp::step_leaves(swap);
              int ra = slot(ka), rb = slot(kb), rc = slot(kc);
              int32_t xa[3], xb[3], xc[3], nv[3], rv[3];
              uint32_t rk = sc.hist, rj = sc.j;
              hist_vertex(rk, rj, rv);
              get_x(ra, xa);
              get_x(rb, xb);
              get_x(rc, xc);
              for (int q = 0; q < 3; ++q) {
                int32_t a = xa[q], b = xb[q], c = xc[q];
                nv[q] = dp::code_vertex_v(sc, rv, a, b, c, q);
              }
              int s0 = s0_, s1 = s1_, s2 = s2_;
              int fresh = dp::step_slots(swap, s0, s1, s2);  // the swap rule
              s0_ = s0;
              s1_ = s1;
              s2_ = s2;
              set_x(fresh, nv);
              o.set_v(nv);
              hist_entry(hent);
              hpush = true;
              o.swap = swap != 0;
              --steps_left;
              if (steps_left == 0) strip_end = true;
            }
            emit = true;
            pos = int(bp);
            for (int q = 0; q < DEC_WINDOW_WORDS - 1; ++q) {  // drop the words read to the end
              if (pos >= 64) {
                shift_win();
                pos -= 64;
                --nwin;
              }
            }
          } else {
            ++act.starve;
            starve_c = true;
          }
        } else if (count == 0) {
          ++act.idle;
          idle_c = true;
        }
        if (strip_end) {
          --strips_left;
          if (strips_left > 0) {
            phase = START;
          } else {  // the chunk is done: what is left of its last word belongs to the next chunk
            phase = DESC;
            nwin = 0;
            pos = 0;
            clear_win();
            ++chunks;
            done_t = !done_t;
            chunk_done.write(done_t);
          }
        }
        if (emit) {
          if (!o.eop) ++vertices;
          out_data.write(o);
          out_v = true;
        }
      }
      // the FIFO's read port: a descriptor, or a beat into the window. The head beat: the macro's
      // read of the head register (it holds the beats written up to two clocks ago), else the bypass
      uint64_t h0 = f_rdata0_.read(), h1 = f_rdata1_.read();
      if (wv && was_empty) {  // written in this clock
        h0 = in0;
        h1 = in1;
      } else if (lw_v && lw_a == head) {  // written in the last clock
        h0 = lw0;
        h1 = lw1;
      }
      if (count > 0) {
        if (phase == DESC) {
          const uint64_t w0 = h0;
          if ((w0 & 3u) == PKT_END) {
            phase = EOPV;
          } else {
            pos = int((w0 >> 2) & 63u);
            strips_left = w0 >> 8;
            beats_left = uint32_t(h1);
            nwin = 0;
            phase = strips_left ? START : DESC;
          }
          head = (head + 1u) & DEC_FIFO_MASK;
          --count;
        } else if (phase != EOPV && beats_left > 0 && nwin <= DEC_WINDOW_WORDS - BEAT_WORDS) {
          load_win(nwin, h0, h1);
          nwin += BEAT_WORDS;
          --beats_left;
          head = (head + 1u) & DEC_FIFO_MASK;
          --count;
        }
      }
      r_phase = phase;
      r_level = count;
      DecStatus st;
      st.phase = phase;
      st.level = count;
      st.idle = idle_c;
      st.starve = starve_c;
      status.write(st);
      rdy = count < uint32_t(DEC_FIFO_BEATS);  // registered: at most one beat arrives per clock
      // the macro's ports for the next clock: this clock's write, the head's read
      write_on_change(f_we_, wv, we_q);
      if (wv) {
        f_waddr_.write(wa);
        f_wdata0_.write(in0);
        f_wdata1_.write(in1);
      }
      write_on_change(f_raddr_, head, ra_q);
      lw_v = wv;
      lw_a = wa;
      lw0 = in0;
      lw1 = in1;
      write_on_change(out_valid, out_v, ov_q);
      write_on_change(in_ready, rdy, rdy_q);
      h_commit(hpush, hent);
      wait();
    }
  }
};

}  // namespace ptp::hw

#pragma once
// The payloads that travel between the blocks of Fig. 3, and the per-frame configuration.
//
// Every link between two blocks is a valid/ready channel of three sc_signals: `valid` and `data`
// driven by the producer's output register, `ready` driven by the consumer's register (a
// registered ready: the consumer keeps a one-entry skid buffer, so nothing combinational crosses
// a block boundary and back-pressure stalls instead of dropping). A transfer happens at a clock
// edge where valid and ready were both high. docs/hw.md describes the protocol and latencies.
//
// Payloads are plain structs of native fixed-width integers (no floating point, no pointers);
// sc_signal<T> needs ==, << and sc_trace for each, defined below.
#include <cstdint>
#include <ostream>
#include <stdexcept>
#include <string>
#include <type_traits>

#include <systemc>

#include "hw/datapath/datapath.hpp"
#include "hw/datapath/decoder.hpp"

namespace ptp::hw {

// The signals of a channel between two blocks. Each has exactly one writer by construction (the
// producer's output register, or the consumer's ready), and the per-block testbenches check that
// with SystemC's default writer policy; the assembled pipeline skips the per-write check
// (sc_writer_policy is a simulation check only: synthesis sees a plain sc_signal).
template <class T>
using link = sc_core::sc_signal<T, sc_core::SC_UNCHECKED_WRITERS>;

// A registered output written only when its value changes (`shadow` is what the signal holds): a
// write that changes nothing still costs the simulation kernel an update.
template <class Port, class T>
inline void write_on_change(Port& port, const T& v, T& shadow) {
  if (v != shadow) {
    port.write(v);
    shadow = v;
  }
}

// Most units a top can hold and most splitter lanes (static loop bounds of the shared blocks).
constexpr int MAX_UNITS = 16;
constexpr int MAX_LANES = 16;

// --- per-frame configuration (host registers, stable while a frame runs) ----------------------
// A channel payload holds no record (ICSC: "No declaration for channel record field", docs/hw.md
// "Through a real synthesizer", finding I6) and no array (I7: ICSC makes an array field an unpacked
// array port and copies it as a whole array, `x_h = cfg_h;`, and Yosys 0.55 reads neither). So the
// frame registers and the stream's constants are two flat base records of scalar fields, with
// functions that fill the datapath's records (dp::FrameRegs, dp::StreamFormat) field by field, and
// a block copies the registers it computes with into its own CfgRegs (load_regs; ICSC takes no
// derived record where a base reference is expected).
struct CfgRegs {  // dp::FrameRegs, flat
  int64_t h0 = 0, h1 = 0, h2 = 0;
  int64_t n_z0 = 0, n_z1 = 0, n_z2 = 0;
  int64_t n_y0 = 0, n_y1 = 0, n_y2 = 0;
  int64_t f0 = 0, f1 = 0, f2 = 0;
  int64_t l_near = 1;
  int32_t half_w = 0, half_h = 0, t_shift = 0, k_max = 0, coverage_exact = 0;

  void get_regs(dp::FrameRegs& g) const {
    g.h[0] = h0;
    g.h[1] = h1;
    g.h[2] = h2;
    g.n_z[0] = n_z0;
    g.n_z[1] = n_z1;
    g.n_z[2] = n_z2;
    g.n_y[0] = n_y0;
    g.n_y[1] = n_y1;
    g.n_y[2] = n_y2;
    g.f[0] = f0;
    g.f[1] = f1;
    g.f[2] = f2;
    g.l_near = l_near;
    g.half_w = half_w;
    g.half_h = half_h;
    g.t_shift = t_shift;
    g.k_max = k_max;
    g.coverage_exact = coverage_exact;
  }
  void set_regs(const dp::FrameRegs& g) {
    h0 = g.h[0];
    h1 = g.h[1];
    h2 = g.h[2];
    n_z0 = g.n_z[0];
    n_z1 = g.n_z[1];
    n_z2 = g.n_z[2];
    n_y0 = g.n_y[0];
    n_y1 = g.n_y[1];
    n_y2 = g.n_y[2];
    f0 = g.f[0];
    f1 = g.f[1];
    f2 = g.f[2];
    l_near = g.l_near;
    half_w = g.half_w;
    half_h = g.half_h;
    t_shift = g.t_shift;
    k_max = g.k_max;
    coverage_exact = g.coverage_exact;
  }
  dp::FrameRegs regs() const {  // (the testbench side's copy; the blocks call get_regs)
    dp::FrameRegs g;
    get_regs(g);
    return g;
  }
};
struct CfgFormat {  // dp::StreamFormat, flat
  int32_t n_v = 16, n_off = 6;
  int32_t base0 = 0, base1 = 0, base2 = 0;
  int32_t res_w0 = 2, res_w1 = 4, res_w2 = 6, res_w3 = 8;
  int32_t reuse_code = 4;  // the code word of a reuse (dp::StreamFormat::reuse_code)
  static_assert(dp::RES_CLASSES == 4, "CfgFormat holds four residual widths");

  void get_fmt(dp::StreamFormat& f) const {
    f.n_v = n_v;
    f.n_off = n_off;
    f.base[0] = base0;
    f.base[1] = base1;
    f.base[2] = base2;
    f.res_w[0] = res_w0;
    f.res_w[1] = res_w1;
    f.res_w[2] = res_w2;
    f.res_w[3] = res_w3;
    f.reuse_code = reuse_code;
  }
  void set_fmt(const dp::StreamFormat& f) {
    n_v = f.n_v;
    n_off = f.n_off;
    base0 = f.base[0];
    base1 = f.base[1];
    base2 = f.base[2];
    res_w0 = f.res_w[0];
    res_w1 = f.res_w[1];
    res_w2 = f.res_w[2];
    res_w3 = f.res_w[3];
    reuse_code = f.reuse_code;
  }
  dp::StreamFormat fmt() const {
    dp::StreamFormat f;
    get_fmt(f);
    return f;
  }
};
struct FrameCfg : CfgRegs, CfgFormat {
  uint32_t total_samples = 0;  // W*S * H*S
  uint32_t ws = 0, hs = 0;     // sample columns (the row pitch) and rows
  uint64_t ws_magic = 0;       // fb_row_magic(ws): the row of an address by a multiply (fb_ram.hpp)
  uint64_t ws2_magic = 0;      // fb_row_magic(ws / 2): the row pair of a bank word (read-back)
  uint32_t tile_rows = 0;      // rows per frame-buffer pass (even)
  uint32_t tile_samples = 0;   // tile_rows * ws
  uint32_t passes = 1;         // ceil(hs / tile_rows)
  bool clear_first = false;    // sweep the RAM to empty before the first pass
  bool read_all = false;       // read back every word, touched or not (to measure the dirty tiles)
};
// The frame registers of a configuration, field by field (what a block's reset section loads).
inline void load_regs(const FrameCfg& c, CfgRegs& g) {
  g.h0 = c.h0;
  g.h1 = c.h1;
  g.h2 = c.h2;
  g.n_z0 = c.n_z0;
  g.n_z1 = c.n_z1;
  g.n_z2 = c.n_z2;
  g.n_y0 = c.n_y0;
  g.n_y1 = c.n_y1;
  g.n_y2 = c.n_y2;
  g.f0 = c.f0;
  g.f1 = c.f1;
  g.f2 = c.f2;
  g.l_near = c.l_near;
  g.half_w = c.half_w;
  g.half_h = c.half_h;
  g.t_shift = c.t_shift;
  g.k_max = c.k_max;
  g.coverage_exact = c.coverage_exact;
}
// The stream's constants of a configuration, field by field (the decoder's reset section; ICSC
// finds no record object for a member call on a channel's value, cfg.read().get_fmt(f)).
inline void load_fmt(const FrameCfg& c, dp::StreamFormat& f) {
  f.n_v = c.n_v;
  f.n_off = c.n_off;
  f.base[0] = c.base0;
  f.base[1] = c.base1;
  f.base[2] = c.base2;
  f.res_w[0] = c.res_w0;
  f.res_w[1] = c.res_w1;
  f.res_w[2] = c.res_w2;
  f.res_w[3] = c.res_w3;
  f.reuse_code = c.reuse_code;
}
inline bool operator==(const FrameCfg& a, const FrameCfg& b) {
  return a.h0 == b.h0 && a.h1 == b.h1 && a.h2 == b.h2 && a.n_z0 == b.n_z0 && a.n_z1 == b.n_z1 && a.n_z2 == b.n_z2 &&
         a.n_y0 == b.n_y0 && a.n_y1 == b.n_y1 && a.n_y2 == b.n_y2 && a.f0 == b.f0 && a.f1 == b.f1 && a.f2 == b.f2 &&
         a.l_near == b.l_near && a.half_w == b.half_w && a.half_h == b.half_h && a.t_shift == b.t_shift &&
         a.k_max == b.k_max && a.coverage_exact == b.coverage_exact && a.total_samples == b.total_samples &&
         a.ws == b.ws && a.hs == b.hs && a.ws_magic == b.ws_magic && a.ws2_magic == b.ws2_magic &&
         a.tile_rows == b.tile_rows && a.tile_samples == b.tile_samples && a.passes == b.passes &&
         a.clear_first == b.clear_first && a.read_all == b.read_all && a.n_v == b.n_v && a.n_off == b.n_off &&
         a.base0 == b.base0 && a.base1 == b.base1 && a.base2 == b.base2 && a.res_w0 == b.res_w0 &&
         a.res_w1 == b.res_w1 && a.res_w2 == b.res_w2 && a.res_w3 == b.res_w3 &&
         a.reuse_code == b.reuse_code;
}
inline std::ostream& operator<<(std::ostream& o, const FrameCfg& c) {
  return o << "FrameCfg{tile=" << c.tile_samples << " passes=" << c.passes << "}";
}
inline void sc_trace(sc_core::sc_trace_file* tf, const FrameCfg& c, const std::string& n) {
  sc_core::sc_trace(tf, c.tile_samples, n + ".tile_samples");
  sc_core::sc_trace(tf, c.passes, n + ".passes");
}

// --- the processor's input port: the encoded stream in beats of two 64-bit words ----------------
// What the host streams (over the bus, or from memory) is packets, one per chunk of the encoded
// stream (its chunk table, docs/stream.md), and an end-of-stream packet per frame-buffer pass:
//   chunk:  a descriptor beat {w[0] = PKT_CHUNK | first_bit << 2 | strips << 8, w[1] = beats}
//           and then `beats` beats holding the stream words that contain the chunk's bits, from
//           the word of its first bit to the word of its last (a word shared with the next chunk is
//           sent in both packets; the last beat is padded with a zero word);
//   end:    one beat {w[0] = PKT_END, w[1] = 0}.
// The dispatcher (dispatch.hpp) gives each chunk to one unit's decoder and the end to all of them.
constexpr int BEAT_WORDS = 2;
constexpr uint64_t PKT_CHUNK = 1, PKT_END = 2;
struct StreamBeat {  // two scalar words, no array (I7: ICSC made w[2] an unpacked array port)
  uint64_t w0 = 0, w1 = 0;
  static_assert(BEAT_WORDS == 2, "a beat is two words, w0 and w1");
  uint64_t word(int q) const { return q == 0 ? w0 : w1; }  // (the software side's word loops)
  void set_word(int q, uint64_t v) {
    if (q == 0) {
      w0 = v;
    } else {
      w1 = v;
    }
  }
};
inline bool operator==(const StreamBeat& a, const StreamBeat& b) { return a.w0 == b.w0 && a.w1 == b.w1; }
inline std::ostream& operator<<(std::ostream& o, const StreamBeat& x) {
  return o << "StreamBeat{" << x.w0 << "," << x.w1 << "}";
}
inline void sc_trace(sc_core::sc_trace_file* tf, const StreamBeat& x, const std::string& n) {
  sc_core::sc_trace(tf, x.w0, n + ".w0");
  sc_core::sc_trace(tf, x.w1, n + ".w1");
}
inline StreamBeat chunk_descriptor(uint64_t first_bit, uint64_t strips, uint64_t beats) {
  StreamBeat b;
  b.w0 = PKT_CHUNK | ((first_bit & 63) << 2) | (strips << 8);
  b.w1 = beats;
  return b;
}

// --- stream decoder -> vertex unit: one strip vertex per transfer ---------------------------------
// A strip is a start triangle (first = its vertex 0; the next two complete it) followed by steps.
// A step's vertex forms the next triangle with two of the current triple (x0, x1, x2) as the
// decoder of hw/datapath/decoder.hpp defines: swap 0 -> (x0, x2, new), swap 1 -> (x2, x1, new).
// A standard strip alternates swap 1, 0, 1, ... . eop marks the end of a unit's share of a pass.
// Every payload below has scalar fields only (I6, I7 above); get_/set_ functions move the
// datapath's records and arrays in and out, field by field. (No function returns a record that
// holds an array: ICSC copies a returned record as a whole, `TMP_r = s_r;`, which Yosys rejects;
// such records come back through a reference parameter.)
struct SrcVertex {
  int32_t v0 = 0, v1 = 0, v2 = 0;  // grid coordinates (format VERTEX)
  bool first = false;
  bool swap = false;
  bool eop = false;

  void get_v(int32_t v[3]) const {
    v[0] = v0;
    v[1] = v1;
    v[2] = v2;
  }
  void set_v(const int32_t v[3]) {
    v0 = v[0];
    v1 = v[1];
    v2 = v[2];
  }
};
inline bool operator==(const SrcVertex& a, const SrcVertex& b) {
  return a.v0 == b.v0 && a.v1 == b.v1 && a.v2 == b.v2 && a.first == b.first && a.swap == b.swap && a.eop == b.eop;
}
inline std::ostream& operator<<(std::ostream& o, const SrcVertex& x) {
  return o << "SrcVertex{" << x.v0 << "," << x.v1 << "," << x.v2 << (x.first ? " first" : "")
           << (x.swap ? " swap" : "") << (x.eop ? " eop" : "") << "}";
}
inline void sc_trace(sc_core::sc_trace_file* tf, const SrcVertex& x, const std::string& n) {
  sc_core::sc_trace(tf, x.v0, n + ".v0");
  sc_core::sc_trace(tf, x.v1, n + ".v1");
  sc_core::sc_trace(tf, x.v2, n + ".v2");
  sc_core::sc_trace(tf, x.first, n + ".first");
  sc_core::sc_trace(tf, x.swap, n + ".swap");
  sc_core::sc_trace(tf, x.eop, n + ".eop");
}

// --- vertex unit -> index unit -> splitter: a vertex with its stage-1 state (and indices) --------
// The fields of dp::VertexState and dp::VertexIndex side by side; get_state() / index() build the
// datapath's records from them, set_state() / set_index() store them (the blocks compute on the
// records).
struct StageVertex {
  int32_t v0 = 0, v1 = 0, v2 = 0;
  int64_t r0 = 0, r1 = 0, r2 = 0;  // r, l, d_z, d_y: dp::VertexState (stage 1)
  int64_t l = 0, d_z = 0, d_y = 0;
  int32_t n_z = 0, n_y = 0;  // N_z, N_y: dp::VertexIndex (eqs. 4, 6; filled by the index unit)
  bool first = false;
  bool swap = false;
  bool eop = false;

  void get_v(int32_t v[3]) const {
    v[0] = v0;
    v[1] = v1;
    v[2] = v2;
  }
  void set_v(const int32_t v[3]) {
    v0 = v[0];
    v1 = v[1];
    v2 = v[2];
  }
  void get_state(dp::VertexState& s) const {
    s.r[0] = r0;
    s.r[1] = r1;
    s.r[2] = r2;
    s.l = l;
    s.d_z = d_z;
    s.d_y = d_y;
  }
  dp::VertexState state() const {  // (the testbench side; the blocks call get_state)
    dp::VertexState s;
    get_state(s);
    return s;
  }
  dp::VertexIndex index() const {
    dp::VertexIndex x;
    x.n_z = n_z;
    x.n_y = n_y;
    return x;
  }
  void set_state(const dp::VertexState& s) {
    r0 = s.r[0];
    r1 = s.r[1];
    r2 = s.r[2];
    l = s.l;
    d_z = s.d_z;
    d_y = s.d_y;
  }
  void set_index(const dp::VertexIndex& x) {
    n_z = x.n_z;
    n_y = x.n_y;
  }
};
inline bool operator==(const dp::VertexState& a, const dp::VertexState& b) {
  return a.r[0] == b.r[0] && a.r[1] == b.r[1] && a.r[2] == b.r[2] && a.l == b.l && a.d_z == b.d_z &&
         a.d_y == b.d_y;
}
inline bool operator==(const dp::VertexFrac& a, const dp::VertexFrac& b) {
  return a.rho_z == b.rho_z && a.rho_y == b.rho_y && a.b == b.b;
}
inline bool operator==(const dp::VertexIndex& a, const dp::VertexIndex& b) {
  return a.n_z == b.n_z && a.n_y == b.n_y;
}
inline bool operator==(const StageVertex& a, const StageVertex& b) {
  return a.v0 == b.v0 && a.v1 == b.v1 && a.v2 == b.v2 && a.r0 == b.r0 && a.r1 == b.r1 && a.r2 == b.r2 &&
         a.l == b.l && a.d_z == b.d_z && a.d_y == b.d_y && a.n_z == b.n_z && a.n_y == b.n_y && a.first == b.first &&
         a.swap == b.swap && a.eop == b.eop;
}
inline std::ostream& operator<<(std::ostream& o, const StageVertex& x) {
  return o << "StageVertex{l=" << x.l << " d_z=" << x.d_z << " d_y=" << x.d_y << " N=" << x.n_z << "," << x.n_y
           << (x.eop ? " eop" : "") << "}";
}
inline void sc_trace(sc_core::sc_trace_file* tf, const StageVertex& x, const std::string& n) {
  sc_core::sc_trace(tf, x.l, n + ".l");
  sc_core::sc_trace(tf, x.d_z, n + ".d_z");
  sc_core::sc_trace(tf, x.d_y, n + ".d_y");
  sc_core::sc_trace(tf, x.n_z, n + ".n_z");
  sc_core::sc_trace(tf, x.n_y, n + ".n_y");
  sc_core::sc_trace(tf, x.eop, n + ".eop");
}

// --- splitter -> t/normal unit: a bundle of up to LANES (child) triangles ----------------------
// The header travels on its own signal and each lane on its own, so a bundle with one valid lane
// (every unsplit triangle) moves one lane's bits.
struct SplitHeader {
  uint32_t mask = 0;     // valid lanes
  bool k0 = false;       // lane 0 is an unsplit triangle (its degenerate check is still to come)
  bool eop = false;
  int64_t cross0 = 0, cross1 = 0, cross2 = 0;  // the parent's face cross product, dp::Cross (normal block, multiplier half)

  void get_face(dp::Cross& c) const {
    c.n[0] = cross0;
    c.n[1] = cross1;
    c.n[2] = cross2;
  }
  void set_face(const dp::Cross& c) {
    cross0 = c.n[0];
    cross1 = c.n[1];
    cross2 = c.n[2];
  }
};
inline bool operator==(const SplitHeader& a, const SplitHeader& b) {
  return a.mask == b.mask && a.k0 == b.k0 && a.eop == b.eop && a.cross0 == b.cross0 && a.cross1 == b.cross1 &&
         a.cross2 == b.cross2;
}
inline std::ostream& operator<<(std::ostream& o, const SplitHeader& x) {
  return o << "SplitHeader{mask=" << x.mask << (x.k0 ? " k0" : "") << (x.eop ? " eop" : "") << "}";
}
inline void sc_trace(sc_core::sc_trace_file* tf, const SplitHeader& x, const std::string& n) {
  sc_core::sc_trace(tf, x.mask, n + ".mask");
  sc_core::sc_trace(tf, x.k0, n + ".k0");
  sc_core::sc_trace(tf, x.eop, n + ".eop");
}

// What a lane carries per vertex q = 0, 1, 2 from the splitter to the frame-buffer address: its
// dp::VertexIndex and its dp::VertexFrac (the index dividers' remainders, read by the exact
// coverage test only). The base record of TriLane (which adds the vertices' states) and of TLane
// (which adds t). The vertex is chosen by a compare chain (q is a loop constant in every caller).
struct LaneIndex {
  int32_t n_z0 = 0, n_z1 = 0, n_z2 = 0, n_y0 = 0, n_y1 = 0, n_y2 = 0;
  int64_t rho_z0 = 0, rho_z1 = 0, rho_z2 = 0, rho_y0 = 0, rho_y1 = 0, rho_y2 = 0, b0 = 0, b1 = 0, b2 = 0;

  dp::VertexIndex index(int q) const {
    dp::VertexIndex x;
    x.n_z = q == 0 ? n_z0 : q == 1 ? n_z1 : n_z2;
    x.n_y = q == 0 ? n_y0 : q == 1 ? n_y1 : n_y2;
    return x;
  }
  dp::VertexFrac frac(int q) const {
    dp::VertexFrac f;
    f.rho_z = q == 0 ? rho_z0 : q == 1 ? rho_z1 : rho_z2;
    f.rho_y = q == 0 ? rho_y0 : q == 1 ? rho_y1 : rho_y2;
    f.b = q == 0 ? b0 : q == 1 ? b1 : b2;
    return f;
  }
  void set_index(int q, const dp::VertexIndex& x) {
    if (q == 0) {
      n_z0 = x.n_z;
      n_y0 = x.n_y;
    } else if (q == 1) {
      n_z1 = x.n_z;
      n_y1 = x.n_y;
    } else {
      n_z2 = x.n_z;
      n_y2 = x.n_y;
    }
  }
  void set_frac(int q, const dp::VertexFrac& f) {
    if (q == 0) {
      rho_z0 = f.rho_z;
      rho_y0 = f.rho_y;
      b0 = f.b;
    } else if (q == 1) {
      rho_z1 = f.rho_z;
      rho_y1 = f.rho_y;
      b1 = f.b;
    } else {
      rho_z2 = f.rho_z;
      rho_y2 = f.rho_y;
      b2 = f.b;
    }
  }
};
// The index part of one lane record into another (a TriLane's into a TLane), field by field (a
// template on the two records: ICSC takes no derived record where a base reference is expected).
template <class To, class From>
inline void copy_lane_index(To& to, const From& from) {
  to.n_z0 = from.n_z0;
  to.n_z1 = from.n_z1;
  to.n_z2 = from.n_z2;
  to.n_y0 = from.n_y0;
  to.n_y1 = from.n_y1;
  to.n_y2 = from.n_y2;
  to.rho_z0 = from.rho_z0;
  to.rho_z1 = from.rho_z1;
  to.rho_z2 = from.rho_z2;
  to.rho_y0 = from.rho_y0;
  to.rho_y1 = from.rho_y1;
  to.rho_y2 = from.rho_y2;
  to.b0 = from.b0;
  to.b1 = from.b1;
  to.b2 = from.b2;
}
inline bool same_index(const LaneIndex& a, const LaneIndex& b) {
  for (int q = 0; q < 3; ++q)
    if (!(a.index(q) == b.index(q)) || !(a.frac(q) == b.frac(q))) return false;
  return true;
}

// One (child) triangle in the parent's winding order: per vertex q its dp::VertexState (vertex
// q's r is rq_0 .. rq_2) and, from the base, its index and remainders.
struct TriLane : LaneIndex {
  int64_t r0_0 = 0, r0_1 = 0, r0_2 = 0, r1_0 = 0, r1_1 = 0, r1_2 = 0, r2_0 = 0, r2_1 = 0, r2_2 = 0;
  int64_t l0 = 0, l1 = 0, l2 = 0, d_z0 = 0, d_z1 = 0, d_z2 = 0, d_y0 = 0, d_y1 = 0, d_y2 = 0;

  void get_state(int q, dp::VertexState& s) const {
    s.r[0] = q == 0 ? r0_0 : q == 1 ? r1_0 : r2_0;
    s.r[1] = q == 0 ? r0_1 : q == 1 ? r1_1 : r2_1;
    s.r[2] = q == 0 ? r0_2 : q == 1 ? r1_2 : r2_2;
    s.l = q == 0 ? l0 : q == 1 ? l1 : l2;
    s.d_z = q == 0 ? d_z0 : q == 1 ? d_z1 : d_z2;
    s.d_y = q == 0 ? d_y0 : q == 1 ? d_y1 : d_y2;
  }
  dp::VertexState state(int q) const {  // (the testbench side; the blocks call get_state)
    dp::VertexState s;
    get_state(q, s);
    return s;
  }
  void set_state(int q, const dp::VertexState& s) {
    if (q == 0) {
      r0_0 = s.r[0];
      r0_1 = s.r[1];
      r0_2 = s.r[2];
      l0 = s.l;
      d_z0 = s.d_z;
      d_y0 = s.d_y;
    } else if (q == 1) {
      r1_0 = s.r[0];
      r1_1 = s.r[1];
      r1_2 = s.r[2];
      l1 = s.l;
      d_z1 = s.d_z;
      d_y1 = s.d_y;
    } else {
      r2_0 = s.r[0];
      r2_1 = s.r[1];
      r2_2 = s.r[2];
      l2 = s.l;
      d_z2 = s.d_z;
      d_y2 = s.d_y;
    }
  }
};
inline bool operator==(const TriLane& a, const TriLane& b) {
  for (int q = 0; q < 3; ++q)
    if (!(a.state(q) == b.state(q))) return false;
  return same_index(a, b);
}
inline std::ostream& operator<<(std::ostream& o, const TriLane& x) {
  return o << "TriLane{N=(" << x.n_z0 << "," << x.n_y0 << ")(" << x.n_z1 << "," << x.n_y1 << ")(" << x.n_z2 << ","
           << x.n_y2 << ")}";
}
inline void sc_trace(sc_core::sc_trace_file* tf, const TriLane& x, const std::string& n) {
  for (int q = 0; q < 3; ++q) {
    const dp::VertexIndex i = x.index(q);
    sc_core::sc_trace(tf, i.n_z, n + ".n_z" + std::to_string(q));
    sc_core::sc_trace(tf, i.n_y, n + ".n_y" + std::to_string(q));
  }
}

// --- t/normal unit -> intersection-fact comparator ----------------------------------------------
// One lane: the index part (the base) and t with its saturation flag (format T).
struct TLane : LaneIndex {
  uint32_t t = 0;
  bool sat = false;  // t saturated (format T)
};
inline bool operator==(const TLane& a, const TLane& b) { return same_index(a, b) && a.t == b.t && a.sat == b.sat; }

// A bundle of LANES lanes: the header and lane p (lane(p) / set_lane(p, .) move it in and out).
// LANES lanes side by side in arrays ([3 p + q] per vertex), what the cycle model simulates with
// several lanes; one lane (the specialisation below, what synthesis gets) is the header beside a
// TLane base, scalars only (I7).
template <int LANES>
struct TBundle {
  uint32_t mask = 0;
  bool k0 = false;
  bool zero = false;     // the parent's cross product is zero (degenerate)
  bool eop = false;
  uint32_t code = 0;     // packed normal (normal block, shifter half)
  int32_t n_z[3 * LANES] = {}, n_y[3 * LANES] = {};
  int64_t rho_z[3 * LANES] = {}, rho_y[3 * LANES] = {}, b[3 * LANES] = {};
  uint32_t t[LANES] = {};
  bool sat[LANES] = {};

  TLane lane(int p) const {
    TLane x;
    for (int q = 0; q < 3; ++q) {
      dp::VertexIndex i;
      i.n_z = n_z[3 * p + q];
      i.n_y = n_y[3 * p + q];
      dp::VertexFrac f;
      f.rho_z = rho_z[3 * p + q];
      f.rho_y = rho_y[3 * p + q];
      f.b = b[3 * p + q];
      x.set_index(q, i);
      x.set_frac(q, f);
    }
    x.t = t[p];
    x.sat = sat[p];
    return x;
  }
  void set_lane(int p, const TLane& x) {
    for (int q = 0; q < 3; ++q) {
      const dp::VertexIndex i = x.index(q);
      const dp::VertexFrac f = x.frac(q);
      n_z[3 * p + q] = i.n_z;
      n_y[3 * p + q] = i.n_y;
      rho_z[3 * p + q] = f.rho_z;
      rho_y[3 * p + q] = f.rho_y;
      b[3 * p + q] = f.b;
    }
    t[p] = x.t;
    sat[p] = x.sat;
  }
};
// (Flat, not on a TLane base: ICSC 1.7.6 reads a channel's derived record, `x = in_data.read()`,
// into the generated assignments of every field but keeps the base record's fields at their
// in-place initialisers in its constant propagation, so the fact unit's transform of an arriving
// bundle saw three zero indices and was cut after them: no write ever, docs/hw.md finding I9.)
template <>
struct TBundle<1> {
  uint32_t mask = 0;
  bool k0 = false;
  bool zero = false;
  bool eop = false;
  uint32_t code = 0;
  int32_t n_z0 = 0, n_z1 = 0, n_z2 = 0, n_y0 = 0, n_y1 = 0, n_y2 = 0;
  int64_t rho_z0 = 0, rho_z1 = 0, rho_z2 = 0, rho_y0 = 0, rho_y1 = 0, rho_y2 = 0, b0 = 0, b1 = 0, b2 = 0;
  uint32_t t = 0;
  bool sat = false;

  TLane lane(int p) const {
    TLane x;  // (field by field: ICSC takes no `*this` as a reference argument)
    x.n_z0 = n_z0;
    x.n_z1 = n_z1;
    x.n_z2 = n_z2;
    x.n_y0 = n_y0;
    x.n_y1 = n_y1;
    x.n_y2 = n_y2;
    x.rho_z0 = rho_z0;
    x.rho_z1 = rho_z1;
    x.rho_z2 = rho_z2;
    x.rho_y0 = rho_y0;
    x.rho_y1 = rho_y1;
    x.rho_y2 = rho_y2;
    x.b0 = b0;
    x.b1 = b1;
    x.b2 = b2;
    x.t = t;
    x.sat = sat;
    return x;
  }
  void set_lane(int p, const TLane& x) {
    n_z0 = x.n_z0;
    n_z1 = x.n_z1;
    n_z2 = x.n_z2;
    n_y0 = x.n_y0;
    n_y1 = x.n_y1;
    n_y2 = x.n_y2;
    rho_z0 = x.rho_z0;
    rho_z1 = x.rho_z1;
    rho_z2 = x.rho_z2;
    rho_y0 = x.rho_y0;
    rho_y1 = x.rho_y1;
    rho_y2 = x.rho_y2;
    b0 = x.b0;
    b1 = x.b1;
    b2 = x.b2;
    t = x.t;
    sat = x.sat;
  }
};
// Bundles compare equal when everything a consumer may look at is equal: the flags and the valid
// lanes (what an invalid lane holds is not part of the value), so a write that changes only dead
// lanes costs no update.
template <int LANES>
inline bool operator==(const TBundle<LANES>& a, const TBundle<LANES>& b) {
  if (a.mask != b.mask || a.k0 != b.k0 || a.zero != b.zero || a.eop != b.eop || a.code != b.code) return false;
  for (int q = 0; q < LANES; ++q)
    if (((a.mask >> q) & 1u) && !(a.lane(q) == b.lane(q))) return false;
  return true;
}
template <int LANES>
inline std::ostream& operator<<(std::ostream& o, const TBundle<LANES>& x) {
  return o << "TBundle{mask=" << x.mask << " code=" << x.code << (x.eop ? " eop" : "") << "}";
}
template <int LANES>
inline void sc_trace(sc_core::sc_trace_file* tf, const TBundle<LANES>& x, const std::string& n) {
  sc_core::sc_trace(tf, x.mask, n + ".mask");
  sc_core::sc_trace(tf, x.code, n + ".code");
  for (int q = 0; q < LANES; ++q) {
    const uint32_t t = x.lane(q).t;
    sc_core::sc_trace(tf, t, n + ".t" + std::to_string(q));
  }
}

// --- intersection-fact comparator -> frame-buffer writer: up to LANES writes --------------------
// Lane q's write: addr(q), key(q); set_write(q, addr, key) stores it. As TBundle: arrays for
// several lanes, scalars for one.
template <int LANES>
struct WBundle {
  uint32_t mask = 0;  // lanes holding a write (a hit: eq. 7 held, ray on screen)
  bool eop = false;
  uint32_t addr_[LANES]{};
  uint64_t key_[LANES]{};  // dp::fb_key(t, normal code)

  uint32_t addr(int q) const { return addr_[q]; }
  uint64_t key(int q) const { return key_[q]; }
  void set_write(int q, uint32_t a, uint64_t k) {
    addr_[q] = a;
    key_[q] = k;
  }
};
template <>
struct WBundle<1> {
  uint32_t mask = 0;
  bool eop = false;
  uint32_t addr0 = 0;
  uint64_t key0 = 0;

  uint32_t addr(int q) const { return addr0; }
  uint64_t key(int q) const { return key0; }
  void set_write(int q, uint32_t a, uint64_t k) {
    addr0 = a;
    key0 = k;
  }
};
template <int LANES>
inline bool operator==(const WBundle<LANES>& a, const WBundle<LANES>& b) {  // valid lanes only, as TBundle
  if (a.mask != b.mask || a.eop != b.eop) return false;
  for (int q = 0; q < LANES; ++q)
    if (((a.mask >> q) & 1u) && (a.addr(q) != b.addr(q) || a.key(q) != b.key(q))) return false;
  return true;
}
template <int LANES>
inline std::ostream& operator<<(std::ostream& o, const WBundle<LANES>& x) {
  return o << "WBundle{mask=" << x.mask << (x.eop ? " eop" : "") << "}";
}
template <int LANES>
inline void sc_trace(sc_core::sc_trace_file* tf, const WBundle<LANES>& x, const std::string& n) {
  sc_core::sc_trace(tf, x.mask, n + ".mask");
  for (int q = 0; q < LANES; ++q) {
    const uint32_t a = x.addr(q);
    sc_core::sc_trace(tf, a, n + ".addr" + std::to_string(q));
  }
}

// --- a block's lanes: LANES ports (or registers) are an array, one is a plain member -------------
// (I7: an array of ports is an unpacked array port, which Yosys 0.55 does not read, so a 1-lane
// block, what synthesis gets, has a scalar one.) Lanes<T, N> is the member's type; the lane_
// functions read, write and bind lane q of either form.
template <class T, int N>
using Lanes = std::conditional_t<N == 1, T, T[N]>;
// (Every parameter named, the unused lane number too: ICSC 1.7.6 throws on an unnamed parameter
// of a free function it inlines, an empty name in its unique-name table, and stops with
// "SystemC-to-Verilog translation, ERROR" and no diagnostic: docs/hw.md finding I10.)
template <class P, class T>
inline void lane_write(P& p, int q, const T& x) { p.write(x); }
template <class P, std::size_t N, class T>
inline void lane_write(P (&p)[N], int q, const T& x) { p[q].write(x); }
template <class P, class T>
inline void lane_read(P& p, int q, T& x) { x = p.read(); }
template <class P, std::size_t N, class T>
inline void lane_read(P (&p)[N], int q, T& x) { x = p[q].read(); }
template <class T>
inline void lane_set(T& r, int q, const T& x) { r = x; }
template <class T, std::size_t N>
inline void lane_set(T (&r)[N], int q, const T& x) { r[q] = x; }
template <class T>
inline void lane_get(const T& r, int q, T& x) { x = r; }
template <class T, std::size_t N>
inline void lane_get(const T (&r)[N], int q, T& x) { x = r[q]; }
template <class P>
inline P& lane_port(P& p, int q) { return p; }  // (elaboration: binding)
template <class P, std::size_t N>
inline P& lane_port(P (&p)[N], int q) { return p[q]; }
// A module's per-unit ports (the frame-buffer writer's unit inputs): K set at elaboration, an
// sc_vector; at most one unit (what synthesis gets, KMAX = 1), a plain port (I7); two units (KMAX =
// 2, the K = 2 designs) the modules declare two named ports instead (DispatchPorts<2>,
// FbWriterPorts<L, 2>: an sc_vector port is an unpacked array port to ICSC, I7). The lane_
// functions read, write and bind unit u of either form.
template <class P, int N>
using UnitPorts = std::conditional_t<N == 1, P, sc_core::sc_vector<P>>;
template <class P, class T>
inline void lane_write(sc_core::sc_vector<P>& p, int q, const T& x) { p[q].write(x); }
template <class P, class T>
inline void lane_read(sc_core::sc_vector<P>& p, int q, T& x) { x = p[q].read(); }
template <class P>
inline P& lane_port(sc_core::sc_vector<P>& p, int q) { return p[q]; }
// The unit count K a block serving at most KMAX units (the dispatcher, the writer) is built for:
// 1 to KMAX, or std::invalid_argument naming the block (its constructor's check, at elaboration).
inline void check_units(const char* block, const char* what, int units, int kmax) {
  if (units < 1 || units > kmax)
    throw std::invalid_argument(std::string(block) + ": " + std::to_string(units) + " units, this " + what +
                                " takes 1 to " + std::to_string(kmax));
}
// A module's per-unit registers (the writer's, the dispatcher's): a scalar `x_` at most one unit
// (KMAX = 1, what synthesis gets: no register array, I14) and an array `xk_[KMAX]` for more (Top's,
// K set at elaboration). Both are declared and the process touches only its form's, through
// unit_get / unit_set, chosen by the array's size: ICSC 1.7.6 takes no array member declared
// through a type alias (Lanes<T, N> at N > 1: "No array type extracted for given type", an internal
// fatal error), so the array is declared as one.
template <class T, std::size_t N>
inline std::enable_if_t<N == 1> unit_get(const T& s, const T (&a)[N], int u, T& x) { x = s; }
template <class T, std::size_t N>
inline std::enable_if_t<(N > 1)> unit_get(const T& s, const T (&a)[N], int u, T& x) { x = a[u]; }
template <class T, std::size_t N>
inline std::enable_if_t<N == 1> unit_set(T& s, T (&a)[N], int u, const T& x) { s = x; }
template <class T, std::size_t N>
inline std::enable_if_t<(N > 1)> unit_set(T& s, T (&a)[N], int u, const T& x) { a[u] = x; }
// KMAX = 2 (what synthesis gets for two units): two scalars, s for unit 0 and s1 for unit 1; more, the
// array (a register array ICSC copies whole, which Yosys 0.55 does not read: I14)
template <class T, std::size_t N>
inline std::enable_if_t<N == 1> unit_get(const T& s, const T& s1, const T (&a)[N], int u, T& x) { x = s; }
template <class T, std::size_t N>
inline std::enable_if_t<N == 2> unit_get(const T& s, const T& s1, const T (&a)[N], int u, T& x) {
  if (u == 0) {
    x = s;
  } else {
    x = s1;
  }
}
template <class T, std::size_t N>
inline std::enable_if_t<(N > 2)> unit_get(const T& s, const T& s1, const T (&a)[N], int u, T& x) { x = a[u]; }
template <class T, std::size_t N>
inline std::enable_if_t<N == 1> unit_set(T& s, T& s1, T (&a)[N], int u, const T& x) { s = x; }
template <class T, std::size_t N>
inline std::enable_if_t<N == 2> unit_set(T& s, T& s1, T (&a)[N], int u, const T& x) {
  if (u == 0) {
    s = x;
  } else {
    s1 = x;
  }
}
template <class T, std::size_t N>
inline std::enable_if_t<(N > 2)> unit_set(T& s, T& s1, T (&a)[N], int u, const T& x) { a[u] = x; }

// --- frame-buffer read-back (to the host): one word per bank per beat ---------------------------
constexpr int FB_BANKS = 4;
struct ReadbackBeat {  // four scalar words, no array (I7: ICSC made word[4] an unpacked array port)
  uint32_t addr = 0;  // sample address of the 2 x 2 block's top-left sample (bank 0)
  // bank b's word (stored form, fb_ram.hpp) holds sample addr + (b / 2) * ws + b % 2
  uint64_t w0 = 0, w1 = 0, w2 = 0, w3 = 0;
  static_assert(FB_BANKS == 4, "a read-back beat is a word of each of the four banks, w0..w3");
  uint64_t word(int b) const { return b == 0 ? w0 : b == 1 ? w1 : b == 2 ? w2 : w3; }  // (the host side's loops)
};
inline bool operator==(const ReadbackBeat& a, const ReadbackBeat& b) {
  return a.addr == b.addr && a.w0 == b.w0 && a.w1 == b.w1 && a.w2 == b.w2 && a.w3 == b.w3;
}
inline std::ostream& operator<<(std::ostream& o, const ReadbackBeat& x) {
  return o << "ReadbackBeat{" << x.addr << "," << x.w0 << "," << x.w1 << "," << x.w2 << "," << x.w3 << "}";
}
inline void sc_trace(sc_core::sc_trace_file* tf, const ReadbackBeat& x, const std::string& n) {
  sc_core::sc_trace(tf, x.addr, n + ".addr");
}

// --- per-stage activity registers (read by the host after a frame) ------------------------------
struct StageActivity {
  uint64_t in = 0;     // input transfers
  uint64_t out = 0;    // output transfers (bundles; the FB writer: RAM writes)
  uint64_t stall = 0;  // cycles an output was held because the consumer was not ready
  uint64_t idle = 0;   // cycles with nothing to do (no input held or arriving, no work in progress)
  uint64_t starve = 0; // decoder: cycles the output was free but the stream's next bits had not arrived
  void clear() {  // (one assignment a statement: ICSC writes `a = b = 0` in a reset section as
                  // `b <= 0; a <= b`, which gives a the old b; docs/hw.md, checker rule I8)
    in = 0;
    out = 0;
    stall = 0;
    idle = 0;
    starve = 0;
  }
};

}  // namespace ptp::hw

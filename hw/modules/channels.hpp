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
#include <string>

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
struct FrameCfg {
  dp::FrameRegs regs;
  uint32_t total_samples = 0;  // W*S * H*S
  uint32_t ws = 0, hs = 0;     // sample columns (the row pitch) and rows
  uint64_t ws_magic = 0;       // fb_row_magic(ws): the row of an address by a multiply (fb_ram.hpp)
  uint64_t ws2_magic = 0;      // fb_row_magic(ws / 2): the row pair of a bank word (read-back)
  uint32_t tile_rows = 0;      // rows per frame-buffer pass (even)
  uint32_t tile_samples = 0;   // tile_rows * ws
  uint32_t passes = 1;         // ceil(hs / tile_rows)
  bool clear_first = false;    // sweep the RAM to empty before the first pass
  bool read_all = false;       // read back every word, touched or not (to measure the dirty tiles)
  dp::StreamFormat fmt;        // the stream's constants (.uts header): the decoders' registers
};
inline bool operator==(const FrameCfg& a, const FrameCfg& b) {
  for (int q = 0; q < 3; ++q)
    if (a.regs.h[q] != b.regs.h[q] || a.regs.n_z[q] != b.regs.n_z[q] || a.regs.n_y[q] != b.regs.n_y[q] ||
        a.regs.f[q] != b.regs.f[q])
      return false;
  return a.regs.l_near == b.regs.l_near && a.regs.half_w == b.regs.half_w && a.regs.half_h == b.regs.half_h &&
         a.regs.t_shift == b.regs.t_shift && a.regs.k_max == b.regs.k_max && a.total_samples == b.total_samples &&
         a.ws == b.ws && a.hs == b.hs && a.ws_magic == b.ws_magic && a.ws2_magic == b.ws2_magic && a.tile_rows == b.tile_rows &&
         a.tile_samples == b.tile_samples && a.passes == b.passes && a.clear_first == b.clear_first && a.read_all == b.read_all &&
         a.fmt.n_v == b.fmt.n_v && a.fmt.n_off == b.fmt.n_off && a.fmt.base[0] == b.fmt.base[0] &&
         a.fmt.base[1] == b.fmt.base[1] && a.fmt.base[2] == b.fmt.base[2];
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
// The dispatcher (decoder.hpp) gives each chunk to one unit's decoder and the end to all of them.
constexpr int BEAT_WORDS = 2;
constexpr uint64_t PKT_CHUNK = 1, PKT_END = 2;
struct StreamBeat {
  uint64_t w[BEAT_WORDS] = {0, 0};
};
inline bool operator==(const StreamBeat& a, const StreamBeat& b) { return a.w[0] == b.w[0] && a.w[1] == b.w[1]; }
inline std::ostream& operator<<(std::ostream& o, const StreamBeat& x) {
  return o << "StreamBeat{" << x.w[0] << "," << x.w[1] << "}";
}
inline void sc_trace(sc_core::sc_trace_file* tf, const StreamBeat& x, const std::string& n) {
  sc_core::sc_trace(tf, x.w[0], n + ".w0");
  sc_core::sc_trace(tf, x.w[1], n + ".w1");
}
inline StreamBeat chunk_descriptor(uint64_t first_bit, uint64_t strips, uint64_t beats) {
  StreamBeat b;
  b.w[0] = PKT_CHUNK | ((first_bit & 63) << 2) | (strips << 8);
  b.w[1] = beats;
  return b;
}

// --- stream decoder -> vertex unit: one strip vertex per transfer ---------------------------------
// A strip is a start triangle (first = its vertex 0; the next two complete it) followed by steps.
// A step's vertex forms the next triangle with two of the current triple (x0, x1, x2) as the
// decoder of hw/datapath/decoder.hpp defines: swap 0 -> (x0, x2, new), swap 1 -> (x2, x1, new).
// A standard strip alternates swap 1, 0, 1, ... . eop marks the end of a unit's share of a pass.
struct SrcVertex {
  int32_t v[3] = {0, 0, 0};  // grid coordinates (format VERTEX)
  bool first = false;
  bool swap = false;
  bool eop = false;
};
inline bool operator==(const SrcVertex& a, const SrcVertex& b) {
  return a.v[0] == b.v[0] && a.v[1] == b.v[1] && a.v[2] == b.v[2] && a.first == b.first && a.swap == b.swap &&
         a.eop == b.eop;
}
inline std::ostream& operator<<(std::ostream& o, const SrcVertex& x) {
  return o << "SrcVertex{" << x.v[0] << "," << x.v[1] << "," << x.v[2] << (x.first ? " first" : "")
           << (x.swap ? " swap" : "") << (x.eop ? " eop" : "") << "}";
}
inline void sc_trace(sc_core::sc_trace_file* tf, const SrcVertex& x, const std::string& n) {
  for (int q = 0; q < 3; ++q) sc_core::sc_trace(tf, x.v[q], n + ".v" + std::to_string(q));
  sc_core::sc_trace(tf, x.first, n + ".first");
  sc_core::sc_trace(tf, x.swap, n + ".swap");
  sc_core::sc_trace(tf, x.eop, n + ".eop");
}

// --- vertex unit -> index unit -> splitter: a vertex with its stage-1 state (and indices) --------
struct StageVertex {
  int32_t v[3] = {0, 0, 0};
  dp::VertexState s{};      // r, l, d_z, d_y (stage 1)
  dp::VertexIndex idx{0, 0};  // N_z, N_y (eqs. 4, 6; filled by the index unit)
  bool first = false;
  bool swap = false;
  bool eop = false;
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
  return a.v[0] == b.v[0] && a.v[1] == b.v[1] && a.v[2] == b.v[2] && a.s == b.s && a.idx == b.idx &&
         a.first == b.first && a.swap == b.swap && a.eop == b.eop;
}
inline std::ostream& operator<<(std::ostream& o, const StageVertex& x) {
  return o << "StageVertex{l=" << x.s.l << " d_z=" << x.s.d_z << " d_y=" << x.s.d_y << " N=" << x.idx.n_z << ","
           << x.idx.n_y << (x.eop ? " eop" : "") << "}";
}
inline void sc_trace(sc_core::sc_trace_file* tf, const StageVertex& x, const std::string& n) {
  sc_core::sc_trace(tf, x.s.l, n + ".l");
  sc_core::sc_trace(tf, x.s.d_z, n + ".d_z");
  sc_core::sc_trace(tf, x.s.d_y, n + ".d_y");
  sc_core::sc_trace(tf, x.idx.n_z, n + ".n_z");
  sc_core::sc_trace(tf, x.idx.n_y, n + ".n_y");
  sc_core::sc_trace(tf, x.eop, n + ".eop");
}

// --- splitter -> t/normal unit: a bundle of up to LANES (child) triangles ----------------------
// The header travels on its own signal and each lane on its own, so a bundle with one valid lane
// (every unsplit triangle) moves one lane's bits.
struct SplitHeader {
  uint32_t mask = 0;     // valid lanes
  bool k0 = false;       // lane 0 is an unsplit triangle (its degenerate check is still to come)
  bool eop = false;
  dp::Cross cross{{0, 0, 0}};  // the parent's face cross product (normal block, multiplier half)
};
inline bool operator==(const SplitHeader& a, const SplitHeader& b) {
  return a.mask == b.mask && a.k0 == b.k0 && a.eop == b.eop && a.cross.n[0] == b.cross.n[0] &&
         a.cross.n[1] == b.cross.n[1] && a.cross.n[2] == b.cross.n[2];
}
inline std::ostream& operator<<(std::ostream& o, const SplitHeader& x) {
  return o << "SplitHeader{mask=" << x.mask << (x.k0 ? " k0" : "") << (x.eop ? " eop" : "") << "}";
}
inline void sc_trace(sc_core::sc_trace_file* tf, const SplitHeader& x, const std::string& n) {
  sc_core::sc_trace(tf, x.mask, n + ".mask");
  sc_core::sc_trace(tf, x.k0, n + ".k0");
  sc_core::sc_trace(tf, x.eop, n + ".eop");
}

struct TriLane {  // one (child) triangle in the parent's winding order
  dp::VertexState s[3]{};
  dp::VertexIndex idx[3]{};
  dp::VertexFrac f[3]{};  // the index dividers' remainders (read by the exact coverage test only)
};
inline bool operator==(const TriLane& a, const TriLane& b) {
  return a.s[0] == b.s[0] && a.s[1] == b.s[1] && a.s[2] == b.s[2] && a.idx[0] == b.idx[0] && a.idx[1] == b.idx[1] &&
         a.idx[2] == b.idx[2] && a.f[0] == b.f[0] && a.f[1] == b.f[1] && a.f[2] == b.f[2];
}
inline std::ostream& operator<<(std::ostream& o, const TriLane& x) {
  return o << "TriLane{N=(" << x.idx[0].n_z << "," << x.idx[0].n_y << ")(" << x.idx[1].n_z << "," << x.idx[1].n_y
           << ")(" << x.idx[2].n_z << "," << x.idx[2].n_y << ")}";
}
inline void sc_trace(sc_core::sc_trace_file* tf, const TriLane& x, const std::string& n) {
  for (int q = 0; q < 3; ++q) {
    sc_core::sc_trace(tf, x.idx[q].n_z, n + ".n_z" + std::to_string(q));
    sc_core::sc_trace(tf, x.idx[q].n_y, n + ".n_y" + std::to_string(q));
  }
}

// --- t/normal unit -> intersection-fact comparator ----------------------------------------------
struct TLane {
  dp::VertexIndex idx[3]{};
  dp::VertexFrac f[3]{};  // remainders for the exact coverage test
  uint32_t t = 0;
  bool sat = false;  // t saturated (format T)
};
template <int LANES>
struct TBundle {
  uint32_t mask = 0;
  bool k0 = false;
  bool zero = false;     // the parent's cross product is zero (degenerate)
  bool eop = false;
  uint32_t code = 0;     // packed normal (normal block, shifter half)
  TLane lane[LANES]{};
};
inline bool operator==(const TLane& a, const TLane& b) {
  return a.idx[0] == b.idx[0] && a.idx[1] == b.idx[1] && a.idx[2] == b.idx[2] && a.f[0] == b.f[0] && a.f[1] == b.f[1] &&
         a.f[2] == b.f[2] && a.t == b.t && a.sat == b.sat;
}
// Bundles compare equal when everything a consumer may look at is equal: the flags and the valid
// lanes (what an invalid lane holds is not part of the value), so a write that changes only dead
// lanes costs no update.
template <int LANES>
inline bool operator==(const TBundle<LANES>& a, const TBundle<LANES>& b) {
  if (a.mask != b.mask || a.k0 != b.k0 || a.zero != b.zero || a.eop != b.eop || a.code != b.code) return false;
  for (int q = 0; q < LANES; ++q)
    if (((a.mask >> q) & 1u) && !(a.lane[q] == b.lane[q])) return false;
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
  for (int q = 0; q < LANES; ++q) sc_core::sc_trace(tf, x.lane[q].t, n + ".t" + std::to_string(q));
}

// --- intersection-fact comparator -> frame-buffer writer: up to LANES writes --------------------
template <int LANES>
struct WBundle {
  uint32_t mask = 0;  // lanes holding a write (a hit: eq. 7 held, ray on screen)
  bool eop = false;
  uint32_t addr[LANES]{};
  uint64_t key[LANES]{};  // dp::fb_key(t, normal code)
};
template <int LANES>
inline bool operator==(const WBundle<LANES>& a, const WBundle<LANES>& b) {  // valid lanes only, as TBundle
  if (a.mask != b.mask || a.eop != b.eop) return false;
  for (int q = 0; q < LANES; ++q)
    if (((a.mask >> q) & 1u) && (a.addr[q] != b.addr[q] || a.key[q] != b.key[q])) return false;
  return true;
}
template <int LANES>
inline std::ostream& operator<<(std::ostream& o, const WBundle<LANES>& x) {
  return o << "WBundle{mask=" << x.mask << (x.eop ? " eop" : "") << "}";
}
template <int LANES>
inline void sc_trace(sc_core::sc_trace_file* tf, const WBundle<LANES>& x, const std::string& n) {
  sc_core::sc_trace(tf, x.mask, n + ".mask");
  for (int q = 0; q < LANES; ++q) sc_core::sc_trace(tf, x.addr[q], n + ".addr" + std::to_string(q));
}

// --- frame-buffer read-back (to the host): one word per bank per beat ---------------------------
constexpr int FB_BANKS = 4;
struct ReadbackBeat {
  uint32_t addr = 0;             // sample address of the 2 x 2 block's top-left sample (bank 0)
  uint64_t word[FB_BANKS]{};     // bank b holds sample addr + (b / 2) * ws + b % 2; stored form (fb_ram.hpp)
};
inline bool operator==(const ReadbackBeat& a, const ReadbackBeat& b) {
  if (a.addr != b.addr) return false;
  for (int q = 0; q < FB_BANKS; ++q)
    if (a.word[q] != b.word[q]) return false;
  return true;
}
inline std::ostream& operator<<(std::ostream& o, const ReadbackBeat& x) { return o << "ReadbackBeat{" << x.addr << "}"; }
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
  void clear() { in = out = stall = idle = starve = 0; }
};

}  // namespace ptp::hw

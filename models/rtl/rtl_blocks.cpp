// The Verilated models first: their runtime (verilated.cpp) is built without SystemC, and
// verilated.h takes the SystemC kernel's time if SystemC's headers came before it.
#ifdef PTP_HAVE_VERILATOR
#include "Vdecoder.h"
#include "Vdispatch.h"
#include "Vdispatch_k2.h"
#include "Vfact_unit.h"
#include "Vfb_writer.h"
#include "Vfb_writer_k2.h"
#include "Vindex_unit.h"
#include "Vsplitter.h"
#include "Vtn_unit.h"
#include "Vvertex_unit.h"
#endif

#include "models/rtl/rtl_blocks.hpp"

#include "models/util/error.hpp"

namespace ptp::rtl {

std::vector<std::string> block_names() {
  return {"dispatch", "decoder", "vertex", "index", "splitter", "tn", "fact", "fb"};
}

std::string unavailable_reason() {
  return "--model rtl: this build has no Verilator (it was not found when the build was configured; "
         "scripts/install-deps.sh installs it, then configure the build again)";
}

void check_config(int lanes, int units) {
  if (!available()) throw Error(unavailable_reason());
  if (lanes != 1) throw Error("--model rtl: the RTL has one splitter lane (got --lanes " + std::to_string(lanes) + ")");
  if (units < 1 || units > MAX_RTL_UNITS)
    throw Error("--model rtl: the RTL's dispatcher and frame-buffer writer serve one or two units (hw/rtl/ has "
                "them for K = 1 and 2; got --units " + std::to_string(units) + ")");
}

StagePorts::StagePorts(sc_core::sc_module_name n) : sc_core::sc_module(n) {
  if (!available()) throw Error(unavailable_reason());
  SC_METHOD(tick);
  sensitive << clk.pos();
  dont_initialize();
}

Decoder::Decoder(sc_core::sc_module_name n) : sc_core::sc_module(n) {
  if (!available()) throw Error(unavailable_reason());
#ifdef PTP_HAVE_VERILATOR
  m_ = std::make_unique<Model>();
#endif
  SC_METHOD(tick);
  sensitive << clk.pos();
  dont_initialize();
}

// The dispatcher's and the writer's RTL serve one unit or two (dispatch.sv, fb_writer.sv: K = 1;
// dispatch_k2.sv, fb_writer_k2.sv: K = 2).
static int rtl_units(const char* block, int units) {
  if (units < 1 || units > MAX_RTL_UNITS)
    throw Error(std::string("--model rtl: the ") + block + "'s RTL serves one or two units (hw/rtl/ has it for K = 1 and 2), not " +
                std::to_string(units));
  return units;
}

StreamDispatch::StreamDispatch(sc_core::sc_module_name n, int units)
    : sc_core::sc_module(n), out_valid("out_valid", units), out_data("out_data", units), out_ready("out_ready", units),
      chunk_done("chunk_done", units), units_(rtl_units("dispatcher", units)) {
  if (!available()) throw Error(unavailable_reason());
#ifdef PTP_HAVE_VERILATOR
  m_ = std::make_unique<Model>(units);
#endif
  SC_METHOD(tick);
  sensitive << clk.pos();
  dont_initialize();
}

FbWriter::FbWriter(sc_core::sc_module_name n, int units)
    : sc_core::sc_module(n), in_valid("in_valid", units), in_data("in_data", units), in_ready("in_ready", units),
      units_(rtl_units("frame-buffer writer", units)) {
  if (!available()) throw Error(unavailable_reason());
#ifdef PTP_HAVE_VERILATOR
  m_ = std::make_unique<Model>(units);
#endif
  SC_METHOD(tick);
  sensitive << clk.pos();
  dont_initialize();
}

#ifndef PTP_HAVE_VERILATOR

bool available() { return false; }
// (never reached: StagePorts refuses first)
struct Decoder::Model {};
Decoder::~Decoder() = default;
void Decoder::tick() {}
struct StreamDispatch::Model {};
StreamDispatch::~StreamDispatch() = default;
void StreamDispatch::tick() {}
struct FbWriter::Model {};
FbWriter::~FbWriter() = default;
void FbWriter::tick() {}
struct VertexUnit::Model {};
struct IndexUnit::Model {};
struct Splitter::Model {};
struct TNUnit::Model {};
struct FactUnit::Model {};
VertexUnit::VertexUnit(sc_core::sc_module_name n) : StagePorts(n) {}
VertexUnit::~VertexUnit() = default;
void VertexUnit::tick() {}
IndexUnit::IndexUnit(sc_core::sc_module_name n) : StagePorts(n) {}
IndexUnit::~IndexUnit() = default;
void IndexUnit::tick() {}
Splitter::Splitter(sc_core::sc_module_name n) : StagePorts(n) {}
Splitter::~Splitter() = default;
void Splitter::tick() {}
TNUnit::TNUnit(sc_core::sc_module_name n) : StagePorts(n) {}
TNUnit::~TNUnit() = default;
void TNUnit::tick() {}
FactUnit::FactUnit(sc_core::sc_module_name n) : StagePorts(n) {}
FactUnit::~FactUnit() = default;
void FactUnit::tick() {}

#else

bool available() { return true; }

namespace {

// The flat records' fields, as ICSC names the ports (<port>_<field>, hw/rtl/*.sv).
#define PTP_CFG_FIELDS(X)                                                                                           \
  X(h0) X(h1) X(h2) X(n_z0) X(n_z1) X(n_z2) X(n_y0) X(n_y1) X(n_y2) X(f0) X(f1) X(f2) X(l_near) X(half_w) X(half_h) \
  X(t_shift) X(k_max) X(coverage_exact) X(n_v) X(n_off) X(base0) X(base1) X(base2) X(res_w0) X(res_w1) X(res_w2)   \
  X(res_w3) X(reuse_code) X(total_samples) X(ws) X(hs) X(ws_magic) X(ws2_magic) X(tile_rows) X(tile_samples)        \
  X(passes) X(clear_first) X(read_all)
#define PTP_DEC_STATUS(X) X(phase) X(level) X(idle) X(starve)
#define PTP_SRC_FIELDS(X) X(v0) X(v1) X(v2) X(first) X(swap) X(eop)
#define PTP_SV_FIELDS(X) \
  X(v0) X(v1) X(v2) X(r0) X(r1) X(r2) X(l) X(d_z) X(d_y) X(n_z) X(n_y) X(first) X(swap) X(eop)
#define PTP_HDR_FIELDS(X) X(mask) X(k0) X(eop) X(cross0) X(cross1) X(cross2)
#define PTP_LANE_INDEX_FIELDS(X)                                                                                  \
  X(n_z0) X(n_z1) X(n_z2) X(n_y0) X(n_y1) X(n_y2) X(rho_z0) X(rho_z1) X(rho_z2) X(rho_y0) X(rho_y1) X(rho_y2) X(b0) \
  X(b1) X(b2)
#define PTP_TRI_LANE_FIELDS(X)                                                                                       \
  PTP_LANE_INDEX_FIELDS(X)                                                                                           \
  X(r0_0) X(r0_1) X(r0_2) X(r1_0) X(r1_1) X(r1_2) X(r2_0) X(r2_1) X(r2_2) X(l0) X(l1) X(l2) X(d_z0) X(d_z1) X(d_z2) \
  X(d_y0) X(d_y1) X(d_y2)
#define PTP_TBUNDLE1_FIELDS(X) X(mask) X(k0) X(zero) X(eop) X(code) PTP_LANE_INDEX_FIELDS(X) X(t) X(sat)
#define PTP_WBUNDLE1_FIELDS(X) X(mask) X(eop) X(addr0) X(key0)
#define PTP_SPLIT_COUNTS(X)                                                                                    \
  X(triangles_in) X(culled_near) X(culled_degenerate) X(triangles_split) X(split_limited) X(split_children) \
  X(split_vertices) X(max_depth)
#define PTP_FACT_COUNTS(X) \
  X(culled_degenerate) X(off_screen) X(hits) X(t_saturations) X(exact_rejected) X(index_saturations)
#define PTP_DISPATCH_COUNTS(X) X(in) X(out) X(stall) X(idle) X(chunks) X(wait_pass)
#define PTP_FB_COUNTS(X)                                                                                       \
  X(writes) X(replaced) X(dropped_tile) X(combined) X(conflict_cycles) X(cycles_clear) X(cycles_stream)        \
  X(cycles_readback) X(beats) X(tiles_skipped) X(in) X(idle) X(phase) X(pass)

// A field to a port and back (Verilator's ports are unsigned words of the port's width: the
// two's-complement bits of a signed field).
template <class P, class V>
inline void put(P& p, const V& v) {
  p = static_cast<P>(v);
}
template <class V, class P>
inline void get(V& v, const P& p) {
  v = static_cast<V>(p);
}

template <class M>
void set_cfg(M& m, const hw::FrameCfg& c) {
#define X(f) put(m.cfg_##f, c.f);
  PTP_CFG_FIELDS(X)
#undef X
}

// One rising edge of a Verilated stage block: the handshake inputs and (set_in) the data inputs
// from the signals, the activity registers from the block's registered outputs before the edge,
// the clock, then the new outputs to the signals (a signal written only when it changes).
// Returns whether an input transfer happened at this edge (and the block was out of reset).
// busy: the block's own busy register before the edge (the splitter's; an idle clock is one
// without work in progress too).
template <class M, class SetIn>
bool clock_block(StagePorts& p, M& m, bool (&q)[2], SetIn set_in, bool busy = false) {
  const bool rst = p.rst.read(), iv = p.in_valid.read(), ordy = p.out_ready.read();
  m.rst = rst;
  if (rst) set_cfg(m, p.cfg.read());
  m.count_en = p.count_en.read();
  m.in_valid = iv;
  m.out_ready = ordy;
  if (iv) set_in(m);
  bool in_xfer = false;
  if (rst) {
    p.act.clear();
  } else {
    const bool ir = m.in_ready, ov = m.out_valid;  // the block's registers before this edge
    in_xfer = ir && iv;
    if (in_xfer) ++p.act.in;
    if (ov && ordy) ++p.act.out;
    if (ov && !ordy) ++p.act.stall;
    else if (ir && !iv && !busy) ++p.act.idle;  // output free, not busy, skid empty, nothing arriving (stage.hpp)
  }
  m.clk = 0;
  m.eval();
  m.clk = 1;
  m.eval();
  const bool ir = m.in_ready, ov = m.out_valid;
  if (ir != q[0]) p.in_ready.write(q[0] = ir);
  if (ov != q[1]) p.out_valid.write(q[1] = ov);
  return in_xfer;
}

}  // namespace

// ---- the stream decoder -------------------------------------------------------------------------
struct Decoder::Model {
  Vdecoder v;
  hw::FrameCfg cfg;  // what the model's cfg ports hold (the decoder reads cfg every clock)
  bool q[3] = {false, false, false};  // in_ready, out_valid, chunk_done as the signals hold them
};
Decoder::~Decoder() = default;
void Decoder::tick() {
  Vdecoder& v = m_->v;
  const bool r = rst.read(), iv = in_valid.read(), ordy = out_ready.read();
  const hw::FrameCfg c = cfg.read();
  if (!(c == m_->cfg)) {
    set_cfg(v, c);
    m_->cfg = c;
  }
  v.rst = r;
  v.in_valid = iv;
  v.out_ready = ordy;
  if (iv) {
    const hw::StreamBeat b = in_data.read();
    put(v.in_data_w0, b.w0);
    put(v.in_data_w1, b.w1);
  }
  const bool ir = v.in_ready, ov = v.out_valid;  // the registers before this edge
  v.clk = 0;
  v.eval();
  v.clk = 1;
  v.eval();
  const bool ov_n = v.out_valid;
  hw::SrcVertex o;
#define X(f) get(o.f, v.out_data_##f);
  PTP_SRC_FIELDS(X)
#undef X
  hw::DecStatus st;
#define X(f) get(st.f, v.status_##f);
  PTP_DEC_STATUS(X)
#undef X
  if (r) {
    act.clear();
    vertices = 0;
  } else {
    if (ir && iv) ++act.in;
    if (ov && ordy) ++act.out;
    if (ov && !ordy) ++act.stall;
    if (ov_n && (!ov || ordy) && !o.eop) ++vertices;  // the output register loaded with a vertex
    if (st.idle) ++act.idle;  // this clock's flags (the RTL's status register after the edge)
    if (st.starve) ++act.starve;
  }
  r_phase = st.phase;
  r_level = st.level;
  const bool ir_n = v.in_ready, cd = v.chunk_done;
  if (ir_n != m_->q[0]) in_ready.write(m_->q[0] = ir_n);
  if (ov_n != m_->q[1]) out_valid.write(m_->q[1] = ov_n);
  if (cd != m_->q[2]) chunk_done.write(m_->q[2] = cd);
  out_data.write(o);
  status.write(st);
}

// ---- the vertex unit ----------------------------------------------------------------------------
struct VertexUnit::Model {
  Vvertex_unit v;
  bool q[2] = {false, false};
};
VertexUnit::VertexUnit(sc_core::sc_module_name n) : StagePorts(n), m_(std::make_unique<Model>()) {}
VertexUnit::~VertexUnit() = default;
void VertexUnit::tick() {
  Vvertex_unit& v = m_->v;
  hw::SrcVertex x;
  const bool in = clock_block(*this, v, m_->q, [&](Vvertex_unit& m) {
    x = in_data.read();
#define X(f) put(m.in_data_##f, x.f);
    PTP_SRC_FIELDS(X)
#undef X
  });
  if (rst.read()) vertices = 0;
  else if (in && !x.eop && count_en.read()) ++vertices;
  hw::StageVertex o;
#define X(f) get(o.f, v.out_data_##f);
  PTP_SV_FIELDS(X)
#undef X
  out_data.write(o);  // (sc_signal requests an update only when the value changes)
}

// ---- the index unit -----------------------------------------------------------------------------
struct IndexUnit::Model {
  Vindex_unit v;
  bool q[2] = {false, false};
};
IndexUnit::IndexUnit(sc_core::sc_module_name n) : StagePorts(n), m_(std::make_unique<Model>()) {}
IndexUnit::~IndexUnit() = default;
void IndexUnit::tick() {
  Vindex_unit& v = m_->v;
  clock_block(*this, v, m_->q, [&](Vindex_unit& m) {
    const hw::StageVertex x = in_data.read();
#define X(f) put(m.in_data_##f, x.f);
    PTP_SV_FIELDS(X)
#undef X
  });
  hw::StageVertex o;
#define X(f) get(o.f, v.out_data_##f);
  PTP_SV_FIELDS(X)
#undef X
  out_data.write(o);
}

// ---- the splitter ------------------------------------------------------------------------------
struct Splitter::Model {
  Vsplitter v;
  bool q[2] = {false, false};
};
Splitter::Splitter(sc_core::sc_module_name n) : StagePorts(n), m_(std::make_unique<Model>()) {}
Splitter::~Splitter() = default;
void Splitter::tick() {
  Vsplitter& v = m_->v;
  // the registers before the edge: busy, and whether the output register stays full
  const bool busy = v.counts_busy && !rst.read();
  if (busy && !(v.out_valid && !out_ready.read())) ++child_cycles;  // a child leaves after the split's first
  clock_block(
      *this, v, m_->q,
      [&](Vsplitter& m) {
        const hw::StageVertex x = in_data.read();
#define X(f) put(m.in_data_##f, x.f);
        PTP_SV_FIELDS(X)
#undef X
      },
      busy);
  if (rst.read()) child_cycles = 0;
  hw::SplitHeader h;
#define X(f) get(h.f, v.out_hdr_##f);
  PTP_HDR_FIELDS(X)
#undef X
  out_hdr.write(h);
  hw::TriLane l;
#define X(f) get(l.f, v.out_lane_##f);
  PTP_TRI_LANE_FIELDS(X)
#undef X
  out_lane.write(l);
  hw::SplitCounts k;  // the RTL's status registers
#define X(f) get(k.f, v.counts_##f);
  PTP_SPLIT_COUNTS(X)
#undef X
#define X(f) f = k.f;
  PTP_SPLIT_COUNTS(X)
#undef X
  get(k.busy, v.counts_busy);
  r_busy = k.busy;
  counts.write(k);
}

// ---- the t/normal unit --------------------------------------------------------------------------
struct TNUnit::Model {
  Vtn_unit v;
  bool q[2] = {false, false};
};
TNUnit::TNUnit(sc_core::sc_module_name n) : StagePorts(n), m_(std::make_unique<Model>()) {}
TNUnit::~TNUnit() = default;
void TNUnit::tick() {
  Vtn_unit& v = m_->v;
  clock_block(*this, v, m_->q, [&](Vtn_unit& m) {
    const hw::SplitHeader h = in_hdr.read();
    const hw::TriLane l = in_lane.read();
#define X(f) put(m.in_hdr_##f, h.f);
    PTP_HDR_FIELDS(X)
#undef X
#define X(f) put(m.in_lane_##f, l.f);
    PTP_TRI_LANE_FIELDS(X)
#undef X
  });
  hw::TBundle<1> o;
#define X(f) get(o.f, v.out_data_##f);
  PTP_TBUNDLE1_FIELDS(X)
#undef X
  out_data.write(o);
}

// ---- the intersection-fact unit ----------------------------------------------------------------
struct FactUnit::Model {
  Vfact_unit v;
  bool q[2] = {false, false};
};
FactUnit::FactUnit(sc_core::sc_module_name n) : StagePorts(n), m_(std::make_unique<Model>()) {}
FactUnit::~FactUnit() = default;
void FactUnit::tick() {
  Vfact_unit& v = m_->v;
  clock_block(*this, v, m_->q, [&](Vfact_unit& m) {
    const hw::TBundle<1> x = in_data.read();
#define X(f) put(m.in_data_##f, x.f);
    PTP_TBUNDLE1_FIELDS(X)
#undef X
  });
  hw::WBundle<1> o;
#define X(f) get(o.f, v.out_data_##f);
  PTP_WBUNDLE1_FIELDS(X)
#undef X
  out_data.write(o);
  hw::FactCounts k;  // the RTL's status registers
#define X(f) get(k.f, v.counts_##f);
  PTP_FACT_COUNTS(X)
#undef X
#define X(f) f = k.f;
  PTP_FACT_COUNTS(X)
#undef X
  counts.write(k);
}

// ---- the input port's dispatcher ----------------------------------------------------------------
// A unit's port of a Verilated model: K = 1 (dispatch.sv, fb_writer.sv) the plain port; K = 2
// (dispatch_k2.sv, fb_writer_k2.sv) unit 0's has the plain name and unit 1's a 1 after the port's
// name (`out_valid1`, `out_data1_w0`: hw::DispatchPorts<2>, hw::FbWriterPorts<1, 2>, whose named
// ports Yosys 0.55 reads, where an sc_vector's were unpacked array ports, I7).
#define PTP_UNIT_PORT1(V, f) \
  inline auto& f##_of(V& v, int) { return v.f; }
#define PTP_UNIT_PORT2(V, f, f1) \
  inline auto& f##_of(V& v, int u) { return u == 0 ? v.f : v.f1; }
PTP_UNIT_PORT1(Vdispatch, out_valid)
PTP_UNIT_PORT1(Vdispatch, out_ready)
PTP_UNIT_PORT1(Vdispatch, chunk_done)
PTP_UNIT_PORT1(Vdispatch, out_data_w0)
PTP_UNIT_PORT1(Vdispatch, out_data_w1)
PTP_UNIT_PORT2(Vdispatch_k2, out_valid, out_valid1)
PTP_UNIT_PORT2(Vdispatch_k2, out_ready, out_ready1)
PTP_UNIT_PORT2(Vdispatch_k2, chunk_done, chunk_done1)
PTP_UNIT_PORT2(Vdispatch_k2, out_data_w0, out_data1_w0)
PTP_UNIT_PORT2(Vdispatch_k2, out_data_w1, out_data1_w1)
PTP_UNIT_PORT1(Vfb_writer, in_valid)
PTP_UNIT_PORT1(Vfb_writer, in_ready)
PTP_UNIT_PORT1(Vfb_writer, in_data_mask)
PTP_UNIT_PORT1(Vfb_writer, in_data_eop)
PTP_UNIT_PORT1(Vfb_writer, in_data_addr0)
PTP_UNIT_PORT1(Vfb_writer, in_data_key0)
PTP_UNIT_PORT2(Vfb_writer_k2, in_valid, in_valid1)
PTP_UNIT_PORT2(Vfb_writer_k2, in_ready, in_ready1)
PTP_UNIT_PORT2(Vfb_writer_k2, in_data_mask, in_data1_mask)
PTP_UNIT_PORT2(Vfb_writer_k2, in_data_eop, in_data1_eop)
PTP_UNIT_PORT2(Vfb_writer_k2, in_data_addr0, in_data1_addr0)
PTP_UNIT_PORT2(Vfb_writer_k2, in_data_key0, in_data1_key0)
#undef PTP_UNIT_PORT1
#undef PTP_UNIT_PORT2

struct StreamDispatch::Model {
  std::unique_ptr<Vdispatch> v1;     // K = 1
  std::unique_ptr<Vdispatch_k2> v2;  // K = 2
  hw::DispatchCounts k;  // the RTL's counts as last seen (the counters move by their change)
  bool ir_q = false;     // in_ready as the signal holds it
  bool ov_q[MAX_RTL_UNITS] = {};  // out_valid of each unit as the signals hold them
  int target = 0;        // r_target: followed from the beats offered (hw::StreamDispatch's rule)
  uint32_t left = 0;     // words of the current chunk still to be offered
  explicit Model(int units) {
    if (units == 1) v1 = std::make_unique<Vdispatch>();
    else v2 = std::make_unique<Vdispatch_k2>();
  }
};
StreamDispatch::~StreamDispatch() = default;
void StreamDispatch::tick() {
  if (m_->v1) clock(*m_->v1);
  else clock(*m_->v2);
}
template <class V>
void StreamDispatch::clock(V& v) {
  Model& m = *m_;
  const bool r = rst.read(), iv = in_valid.read();
  v.rst = r;
  v.pass_done = pass_done.read();
  v.in_valid = iv;
  if (iv) {
    const hw::StreamBeat b = in_data.read();
    put(v.in_data_w0, b.w0);
    put(v.in_data_w1, b.w1);
  }
  bool taken = false;  // the beat on offer before this edge is taken at it
  for (int u = 0; u < units_; ++u) {
    const bool ordy = out_ready[u].read();
    out_ready_of(v, u) = ordy;
    chunk_done_of(v, u) = chunk_done[u].read();
    if (m.ov_q[u] && ordy) taken = true;
  }
  bool offered = false;
  for (int u = 0; u < units_; ++u) offered = offered || m.ov_q[u];
  v.clk = 0;
  v.eval();
  v.clk = 1;
  v.eval();
  hw::DispatchCounts k;
#define X(f) get(k.f, v.counts_##f);
  PTP_DISPATCH_COUNTS(X)
#undef X
  if (r) {
    act.clear();
    chunks = 0;
    wait_pass = 0;
    m.target = 0;
    m.left = 0;
  } else {
    act.in += k.in - m.k.in;
    act.out += k.out - m.k.out;
    act.stall += k.stall - m.k.stall;
    act.idle += k.idle - m.k.idle;
    chunks += k.chunks - m.k.chunks;
    wait_pass += k.wait_pass - m.k.wait_pass;
  }
  m.k = k;
  const bool ir = v.in_ready;
  if (ir != m.ir_q) in_ready.write(m.ir_q = ir);
  for (int u = 0; u < units_; ++u) {
    const bool ov = out_valid_of(v, u);
    if (ov != m.ov_q[u]) out_valid[u].write(m.ov_q[u] = ov);
    if (!ov) continue;
    hw::StreamBeat b;
    get(b.w0, out_data_w0_of(v, u));
    get(b.w1, out_data_w1_of(v, u));
    out_data[u].write(b);
    if (!r && (!offered || taken)) {  // a beat offered at this edge: a word, an end packet or a descriptor
      if (m.left > 0) {
        --m.left;
      } else if ((b.w0 & 3u) != hw::PKT_END) {
        m.target = u;
        m.left = uint32_t(b.w1);
      }
    }
  }
  r_target = m.target;
  counts.write(k);
}

// ---- the frame-buffer writer -------------------------------------------------------------------
struct FbWriter::Model {
  std::unique_ptr<Vfb_writer> v1;     // K = 1
  std::unique_ptr<Vfb_writer_k2> v2;  // K = 2
  hw::FrameCfg cfg;  // what the model's cfg ports hold
  hw::FbCounts k;    // the RTL's counts as last seen (the counters move by their change)
  bool q[4] = {false, false, false, false};  // rb_valid, count_en, pass_done, frame_done
  bool ir_q[MAX_RTL_UNITS] = {};             // in_ready of each unit
  explicit Model(int units) {
    if (units == 1) v1 = std::make_unique<Vfb_writer>();
    else v2 = std::make_unique<Vfb_writer_k2>();
  }
};
FbWriter::~FbWriter() = default;
void FbWriter::tick() {
  if (m_->v1) clock(*m_->v1);
  else clock(*m_->v2);
}
template <class V>
void FbWriter::clock(V& v) {
  Model& m = *m_;
  const bool r = rst.read();
  const hw::FrameCfg c = cfg.read();
  if (!(c == m.cfg)) {
    set_cfg(v, c);
    m.cfg = c;
  }
  v.rst = r;
  for (int u = 0; u < units_; ++u) {
    const bool iv = in_valid[u].read();
    in_valid_of(v, u) = iv;
    if (iv) {
      const hw::WBundle<1> w = in_data[u].read();
      put(in_data_mask_of(v, u), w.mask);
      put(in_data_eop_of(v, u), w.eop);
      put(in_data_addr0_of(v, u), w.addr0);
      put(in_data_key0_of(v, u), w.key0);
    }
  }
  v.rb_ready = rb_ready.read();
  v.clk = 0;
  v.eval();
  v.clk = 1;
  v.eval();
  hw::FbCounts k;
#define X(f) get(k.f, v.counts_##f);
  PTP_FB_COUNTS(X)
#undef X
  if (r) {
    writes = replaced = dropped_tile = combined = conflict_cycles = 0;
    cycles_clear = cycles_stream = cycles_readback = beats = tiles_skipped = 0;
    act.clear();
  } else {
#define X(f) f += k.f - m.k.f;
    X(writes) X(replaced) X(dropped_tile) X(combined) X(conflict_cycles) X(cycles_clear) X(cycles_stream)
    X(cycles_readback) X(beats) X(tiles_skipped)
#undef X
    act.in += k.in - m.k.in;
    act.out += k.writes - m.k.writes;  // (a write is the writer's output transfer, as hw::FbWriter counts it)
    act.idle += k.idle - m.k.idle;
  }
  m.k = k;
  r_phase = int(k.phase);
  r_pass = k.pass;
  for (int u = 0; u < units_; ++u) {
    const bool ir = in_ready_of(v, u);
    if (ir != m.ir_q[u]) in_ready[u].write(m.ir_q[u] = ir);
  }
  const bool o[4] = {bool(v.rb_valid), bool(v.count_en), bool(v.pass_done), bool(v.frame_done)};
  sc_core::sc_out<bool>* p[4] = {&rb_valid, &count_en, &pass_done, &frame_done};
  for (int i = 0; i < 4; ++i)
    if (o[i] != m.q[i]) p[i]->write(m.q[i] = o[i]);
  if (o[0]) {
    hw::ReadbackBeat b;
    get(b.addr, v.rb_data_addr);
    get(b.w0, v.rb_data_w0);
    get(b.w1, v.rb_data_w1);
    get(b.w2, v.rb_data_w2);
    get(b.w3, v.rb_data_w3);
    rb_data.write(b);
  }
  counts.write(k);
}

#endif

}  // namespace ptp::rtl

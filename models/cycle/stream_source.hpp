#pragma once
// The stream source (testbench side): reads the host's stream from memory and offers one strip
// vertex per clock on each unit's input channel. Kept small and separate: a stream-decoder block
// in hardware takes its place in front of the units.
//
// Work is handed out whole: a unit that has finished its strip (standard strips) or chunk (the
// encoded stream, whose chunk table gives independent decoding entry points) takes the next one,
// lower unit numbers first in a clock. When the stream is exhausted each unit gets an end-of-pass
// marker; on pass_done (the frame buffer's next tile) the stream is replayed from the start.
#include <cstdint>

#include <systemc>

#include "hw/datapath/decoder.hpp"
#include "hw/modules/channels.hpp"
#include "models/fast/fast_model.hpp"

namespace ptp::cycle {

class StreamSource : public sc_core::sc_module {
 public:
  sc_core::sc_in<bool> clk;
  sc_core::sc_in<bool> rst;
  sc_core::sc_in<bool> pass_done;
  sc_core::sc_vector<sc_core::sc_out<bool>> out_valid;
  sc_core::sc_vector<sc_core::sc_out<hw::SrcVertex>> out_data;
  sc_core::sc_vector<sc_core::sc_in<bool>> out_ready;

  uint64_t vertices_sent = 0;  // all passes

  SC_HAS_PROCESS(StreamSource);
  StreamSource(sc_core::sc_module_name n, int units)
      : sc_core::sc_module(n), out_valid("out_valid", units), out_data("out_data", units),
        out_ready("out_ready", units), units_(units), port_(units) {
    SC_METHOD(tick);
    sensitive << clk.pos();
    dont_initialize();
  }

  void set_stream(const fast::StripView& s) {
    strips_ = s;
    encoded_ = false;
  }
  void set_stream(const dp::StreamView& s) {
    enc_ = s;
    encoded_ = true;
  }

 private:
  struct Port {
    bool valid = false, eop_sent = false;
    bool sig = false;  // what out_valid holds
    // standard strips
    uint64_t strip = 0;
    uint32_t i = 0, n = 0;
    // encoded stream
    dp::BitReader br{nullptr, 0};
    uint64_t strips_left = 0;
    uint32_t steps_left = 0;
    int start_k = 3;
    int32_t x[3][3] = {};
  };
  const int units_;
  std::vector<Port> port_;
  bool encoded_ = false;
  fast::StripView strips_;
  dp::StreamView enc_;
  uint64_t next_ = 0;  // next strip / chunk to hand out

  void restart() {
    next_ = 0;
    for (Port& p : port_) p = Port{};
  }

  bool next_strip_vertex(Port& p, hw::SrcVertex& o) {
    if (p.i >= p.n) {
      // take the next strip with a triangle (process_strip skips shorter ones)
      while (next_ < strips_.strips && strips_.begin[next_ + 1] - strips_.begin[next_] < 3) ++next_;
      if (next_ >= strips_.strips) return false;
      p.strip = next_++;
      p.i = 0;
      p.n = strips_.begin[p.strip + 1] - strips_.begin[p.strip];
    }
    const int32_t* v = strips_.xyz + 3 * (std::size_t(strips_.begin[p.strip]) + p.i);
    o.v[0] = v[0];
    o.v[1] = v[1];
    o.v[2] = v[2];
    o.first = p.i == 0;
    o.swap = p.i >= 3 && (p.i & 1);
    o.eop = false;
    ++p.i;
    return true;
  }

  bool next_encoded_vertex(Port& p, hw::SrcVertex& o) {
    o.eop = false;
    o.swap = false;
    if (p.start_k >= 3 && p.steps_left == 0) {
      if (p.strips_left == 0) {
        if (next_ >= enc_.n_chunks) return false;
        const dp::ChunkEntry& c = enc_.chunks[next_++];
        p.br = dp::BitReader{enc_.words, c.bit};
        p.strips_left = c.strips;
      }
      p.steps_left = dp::read_strip_start(p.br, enc_.fmt, p.x);
      --p.strips_left;
      p.start_k = 0;
    }
    if (p.start_k < 3) {
      for (int q = 0; q < 3; ++q) o.v[q] = p.x[p.start_k][q];
      o.first = p.start_k == 0;
      ++p.start_k;
      return true;
    }
    const dp::Step s = dp::read_step(p.br, enc_.fmt);
    const int ref = dp::step_reference(s);
    int32_t nv[3];
    for (int q = 0; q < 3; ++q) nv[q] = p.x[ref][q] + s.d[q];
    for (int q = 0; q < 3; ++q) {
      if (s.swap) p.x[0][q] = p.x[2][q];  // (x2, x1, n)
      else p.x[1][q] = p.x[2][q];         // (x0, x2, n)
      p.x[2][q] = nv[q];
      o.v[q] = nv[q];
    }
    o.first = false;
    o.swap = s.swap != 0;
    --p.steps_left;
    return true;
  }

  void tick() {
    if (rst.read()) {
      restart();
      for (int u = 0; u < units_; ++u) out_valid[u].write(false);
      return;  // (restart() cleared the shadows)
    }
    if (pass_done.read()) restart();
    for (int u = 0; u < units_; ++u) {
      Port& p = port_[u];
      if (p.valid && out_ready[u].read()) p.valid = false;
      if (!p.valid) {
        hw::SrcVertex o;
        if (encoded_ ? next_encoded_vertex(p, o) : next_strip_vertex(p, o)) {
          ++vertices_sent;
          out_data[u].write(o);
          p.valid = true;
        } else if (!p.eop_sent) {
          o.eop = true;
          out_data[u].write(o);
          p.valid = true;
          p.eop_sent = true;
        }
      }
      if (p.valid != p.sig) {
        out_valid[u].write(p.valid);
        p.sig = p.valid;
      }
    }
  }
};

}  // namespace ptp::cycle

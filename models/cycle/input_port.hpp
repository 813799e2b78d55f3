#pragma once
// The host side of the processor's input port (testbench): the encoded stream as packets
// (hw/modules/channels.hpp: a descriptor beat and the words of each chunk, an end packet per
// pass) and the driver that offers them to the hardware one 128-bit beat per clock.
//
// Beats arrive through push(), from the stream window of the processor's register map
// (models/ip/processor_ip.hpp): the writer then waits until the port has taken all but the beat it
// is offering (drained()). Co-simulated, the writer is the bus target's consumer, whose bounded
// FIFO holds the rest, so pipeline back-pressure stalls the bus and an empty port starves the
// pipeline; from memory, a thread writes each pass whole, as fast as the port takes it.
#include <cstdint>
#include <cstring>
#include <deque>
#include <functional>
#include <vector>

#include <systemc>

#include "hw/datapath/decoder.hpp"
#include "hw/modules/channels.hpp"
#include "models/cycle/gated_clock.hpp"

namespace ptp::cycle {

// One past the last bit of chunk c: its strips walked (a step's size depends on its class). The
// view may list only some of the stream's chunks (the host's culling), so the next entry's start
// is not the end.
inline uint64_t chunk_end_bit(const dp::StreamView& s, uint64_t c) {
  dp::BitReader br{s.words, s.chunks[c].bit};
  const dp::TriHistory hist;  // the fields' sizes do not depend on the positions
  for (uint64_t st = 0; st < s.chunks[c].strips; ++st) {
    int32_t x[3][3];
    const uint32_t steps = dp::read_strip_start(br, s.fmt, hist, x);
    for (uint32_t i = 0; i < steps; ++i) (void)dp::read_step(br, s.fmt);
  }
  return br.pos;
}

// Most triangles the host puts in one packet: consecutive chunks of the view whose bits follow
// each other in the stream (none culled between them) travel as one packet, up to this many
// triangles (the default --chunk-triangles; a larger chunk is a packet of its own). The decoder
// never needs a chunk's boundary (every chunk starts with a strip header), so this only saves the
// descriptor beat and the partial words of each chunk; the dispatcher balances packets.
constexpr uint64_t PACKET_TRIANGLES = 4096;

// The packets of one pass of the stream (the chunks the view lists), in stream order; runs of
// consecutive chunks merged up to max_triangles per packet (1: one packet per chunk). chunk_end,
// when given (n_chunks entries), is each listed chunk's end bit as the caller knows it (the
// encoder's chunk lengths, ChunkBounds::bits), so the chunks need not be walked to find it.
inline std::vector<hw::StreamBeat> make_packets(const dp::StreamView& s, uint64_t max_triangles = PACKET_TRIANGLES,
                                                const uint64_t* chunk_end = nullptr) {
  std::vector<hw::StreamBeat> out;
  const auto end_bit = [&](uint64_t c) { return chunk_end ? chunk_end[c] : chunk_end_bit(s, c); };
  for (uint64_t c = 0; c < s.n_chunks;) {
    const uint64_t b0 = s.chunks[c].bit;
    uint64_t b1 = end_bit(c), strips = s.chunks[c].strips, tris = s.chunks[c].triangles;
    for (++c; c < s.n_chunks && s.chunks[c].bit == b1 && tris + s.chunks[c].triangles <= max_triangles; ++c) {
      b1 = end_bit(c);
      strips += s.chunks[c].strips;
      tris += s.chunks[c].triangles;
    }
    const uint64_t w0 = b0 >> 6, w1 = b1 > b0 ? (b1 - 1) >> 6 : w0;
    const uint64_t words = w1 - w0 + 1, beats = (words + hw::BEAT_WORDS - 1) / hw::BEAT_WORDS;
    out.push_back(hw::chunk_descriptor(b0 & 63, strips, beats));
    for (uint64_t i = 0; i < beats; ++i) {
      hw::StreamBeat b;
      for (int q = 0; q < hw::BEAT_WORDS; ++q) {
        const uint64_t w = w0 + i * hw::BEAT_WORDS + uint64_t(q);
        b.set_word(q, w <= w1 ? s.words[w] : 0);
      }
      out.push_back(b);
    }
  }
  hw::StreamBeat end;
  end.w0 = hw::PKT_END;
  out.push_back(end);
  return out;
}

// Beats as the bytes the host puts on the bus (little-endian words) and back.
constexpr std::size_t BEAT_BYTES = 8 * hw::BEAT_WORDS;
inline std::vector<uint8_t> packet_bytes(const std::vector<hw::StreamBeat>& p, uint32_t passes) {
  std::vector<uint8_t> out(p.size() * BEAT_BYTES * passes);
  for (uint32_t k = 0; k < passes; ++k)
    for (std::size_t i = 0; i < p.size(); ++i)
      for (int q = 0; q < hw::BEAT_WORDS; ++q)
        for (int b = 0; b < 8; ++b)
          out[(k * p.size() + i) * BEAT_BYTES + std::size_t(q) * 8 + std::size_t(b)] = uint8_t(p[i].word(q) >> (8 * b));
  return out;
}

class InputPort : public sc_core::sc_module {
 public:
  sc_core::sc_in<bool> clk;
  sc_core::sc_in<bool> rst;
  sc_core::sc_out<bool> out_valid;
  sc_core::sc_out<hw::StreamBeat> out_data;
  sc_core::sc_in<bool> out_ready;

  uint64_t beats_sent = 0;    // all passes
  uint64_t empty_cycles = 0;  // clocks with nothing to offer (bus feed: starvation at the port)
  uint64_t stall_cycles = 0;  // clocks a beat was offered and not taken (back-pressure)

  SC_HAS_PROCESS(InputPort);
  explicit InputPort(sc_core::sc_module_name n) : sc_core::sc_module(n) {
    SC_METHOD(tick);
    sensitive << clk.pos();
    dont_initialize();
  }

  // A new frame: nothing queued, the counters cleared; beats come through push().
  void feed_bus() { clear(); }
  // The bytes of a written burst (whole beats are queued; a partial one waits).
  void push(const uint8_t* data, std::size_t bytes) {
    for (std::size_t i = 0; i < bytes; ++i) {
      part_[part_n_++] = data[i];
      if (part_n_ == BEAT_BYTES) {
        hw::StreamBeat b;
        for (int q = 0; q < hw::BEAT_WORDS; ++q) {
          uint64_t w = 0;
          for (int k = 7; k >= 0; --k) w = (w << 8) | part_[std::size_t(q) * 8 + std::size_t(k)];
          b.set_word(q, w);
        }
        queue_.push_back(b);
        part_n_ = 0;
      }
    }
    if (asleep_ && !queue_.empty()) {
      asleep_ = false;
      const uint64_t n = clock_->resume();
      clocks_skipped += n;
      empty_cycles += n;
      if (on_wake_) on_wake_(n);
    }
  }
  // When the port has nothing and `asleep_ok` says the hardware is empty and waiting
  // for input, the port stops the clock; the next push() resumes it on the period grid and
  // `on_wake` is told how many clocks were not simulated (the hardware's idle counters add them).
  void sleep_when_idle(GatedClock* c, std::function<bool(uint64_t)> asleep_ok, std::function<void(uint64_t)> on_wake) {
    clock_ = c;
    asleep_ok_ = std::move(asleep_ok);
    on_wake_ = std::move(on_wake);
  }
  uint64_t clocks_skipped = 0;
  bool drained() const { return queue_.empty(); }
  const sc_core::sc_event& drained_event() const { return drained_ev_; }

 private:
  bool valid_ = false, sig_ = false;
  std::deque<hw::StreamBeat> queue_;
  uint8_t part_[BEAT_BYTES] = {};
  std::size_t part_n_ = 0;
  sc_core::sc_event drained_ev_;
  GatedClock* clock_ = nullptr;
  std::function<bool(uint64_t)> asleep_ok_;  // (called with the clock's number)
  uint64_t ticks_ = 0;
  std::function<void(uint64_t)> on_wake_;
  bool asleep_ = false;

  void clear() {
    asleep_ = false;
    clocks_skipped = 0;
    valid_ = false;
    queue_.clear();
    part_n_ = 0;
    beats_sent = empty_cycles = stall_cycles = 0;
  }
  bool next(hw::StreamBeat& b) {
    if (queue_.empty()) return false;
    b = queue_.front();
    queue_.pop_front();
    if (queue_.empty()) drained_ev_.notify(sc_core::SC_ZERO_TIME);
    return true;
  }
  void tick() {
    ++ticks_;
    if (rst.read()) {
      valid_ = false;
      if (sig_) out_valid.write(false);
      sig_ = false;
      return;
    }
    if (valid_ && out_ready.read()) {
      valid_ = false;
      ++beats_sent;
    }
    if (!valid_) {
      hw::StreamBeat b;
      if (next(b)) {
        out_data.write(b);
        valid_ = true;
      } else {
        ++empty_cycles;
        if (clock_ && asleep_ok_ && asleep_ok_(ticks_)) {
          clock_->stop();
          asleep_ = true;
        }
      }
    } else {
      ++stall_cycles;
    }
    if (valid_ != sig_) {
      out_valid.write(valid_);
      sig_ = valid_;
    }
  }
};

}  // namespace ptp::cycle

#pragma once
// Drives the generated RTL of one Fig. 3 block (a Verilated hw/rtl/<block>.sv: the stage wrapper of
// hw/modules/stage.hpp around the block's transform) through its valid/ready ports, for the RTL
// tests rtl_<block>.cpp. The frame registers go in through the reset (the block loads cfg in its
// reset section: the caller sets the cfg_* ports before run_stage). Items are offered in order,
// with random gaps and random output stalls (or, without stalls, in_valid and out_ready high every
// clock); every output transfer is collected in order. Checked on the way: an output held by a
// stall does not change (protocol_errors), and without stalls the block takes one item every clock
// (its sustained rate: full_rate_clocks counts the clocks with an item offered and not taken).
#include <cstdint>
#include <random>
#include <vector>

namespace ptp::test {

struct StageRunStats {
  int protocol_errors = 0;         // a held output (out_valid, out_ready low) changed
  uint64_t clocks = 0;             // clocks from the reset to the last output transfer
  uint64_t full_rate_misses = 0;   // without stalls: clocks an offered item was not taken
};

// set_in(m, item) puts an item on the in_data ports; get_out(m) reads the out_data ports as an Out
// (with operator==). max_clocks bounds the run (default 30 a item: a block that gives several outputs
// an item, the splitter, sets its own).
// After the last item went in, the run goes on until DRAIN_CLOCKS clocks pass without out_valid:
// items still in a pipelined block's registers (the index unit's divider, LATENCY 4) come out.
constexpr int DRAIN_CLOCKS = 32;

template <class Out, class M, class In, class SetIn, class GetOut>
std::vector<Out> run_stage(M& m, const std::vector<In>& items, std::mt19937_64& rng, bool stalls, SetIn set_in,
                           GetOut get_out, StageRunStats& st, uint64_t max_clocks = 0) {
  m.in_valid = 0;
  m.out_ready = 0;
  m.rst = 1;  // the frame registers are taken in the reset section
  m.clk = 0;
  m.eval();
  m.clk = 1;
  m.eval();
  m.rst = 0;
  std::vector<Out> got;
  std::size_t next = 0;
  bool held = false;
  Out last{};
  const uint64_t limit = max_clocks ? max_clocks : 30 * items.size() + 100;
  int quiet = 0;  // clocks without an output since the last item went in (a pipelined block's drain)
  for (uint64_t cyc = 0; cyc < limit && (next < items.size() || m.out_valid || quiet < DRAIN_CLOCKS); ++cyc) {
    if (next == items.size()) quiet = m.out_valid ? 0 : quiet + 1;
    if (!m.in_valid && next < items.size() && (!stalls || rng() % 4 != 0)) {
      set_in(m, items[next]);
      m.in_valid = 1;
    }
    m.out_ready = !stalls || rng() % 3 != 0;
    m.clk = 0;
    m.eval();
    const bool in_xfer = m.in_valid && m.in_ready;
    const bool out_xfer = m.out_valid && m.out_ready;
    const Out w = get_out(m);
    if (held && m.out_valid && !(w == last)) ++st.protocol_errors;
    if (out_xfer) got.push_back(w);
    if (!stalls && m.in_valid && !in_xfer) ++st.full_rate_misses;
    held = m.out_valid && !m.out_ready;
    last = w;
    m.clk = 1;
    m.eval();
    if (out_xfer) st.clocks = cyc + 1;
    if (in_xfer) {
      ++next;
      m.in_valid = 0;
    }
  }
  return got;
}

}  // namespace ptp::test

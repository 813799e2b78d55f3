#pragma once
// A VCD writer for the cycle model (testbench side, not hardware).
//
// SystemC 2.3's sc_trace files cannot be limited to a window of time or paused, and they sample
// every traced object at every time step (both clock edges). This tracer samples registered
// state once per clock, at the falling edge (after every SC_CTHREAD has run for the rising edge,
// so signals and the blocks' registers are stable), writes only the values that changed, and
// only for cycles in [from, to) and scopes the filter keeps. Each probe is a named sc_signal (or a
// register of a block, named r_*) under the scope of the block it belongs to; times are in ps,
// cycle c's values at c * period after the rising edge, plus a synthetic `clk`.
#include <cstdint>
#include <cstdio>
#include <functional>
#include <string>
#include <vector>

#include <systemc>

namespace ptp::cycle {

struct Probe {
  std::string scope;  // dotted, e.g. top.u_0.splitter
  std::string name;   // e.g. out_valid
  int width = 1;      // 1..64
  std::function<uint64_t()> get;
};

class VcdTracer : public sc_core::sc_module {
 public:
  sc_core::sc_in<bool> clk;

  SC_HAS_PROCESS(VcdTracer);
  explicit VcdTracer(sc_core::sc_module_name n);
  ~VcdTracer() override;

  void add(Probe p) { probes_.push_back(std::move(p)); }
  std::size_t probe_count() const { return probes_.size(); }

  // Starts a trace of the frame whose cycle 0 is the rising edge *t_release, known once *released
  // is set (by the read-back sink, at the first edge out of reset). Throws ptp::Error if the file
  // cannot be written or the module filter matches nothing.
  void open(const std::string& path, uint64_t from, uint64_t to, const std::vector<std::string>& modules,
            const sc_core::sc_time& period, const bool* released, const sc_core::sc_time* t_release);
  // Flushes and closes; returns the bytes written.
  uint64_t close();
  bool active() const { return file_ != nullptr; }
  std::size_t traced_probes() const { return sel_.size(); }

 private:
  void sample();
  void flush_buf();

  std::vector<Probe> probes_;
  std::vector<std::size_t> sel_;
  std::vector<std::string> ids_;
  std::vector<uint64_t> last_;
  std::FILE* file_ = nullptr;
  std::string path_, tmp_path_;
  std::string buf_;
  uint64_t from_ = 0, to_ = 0, bytes_ = 0;
  sc_core::sc_time period_;
  const bool* released_ = nullptr;
  const sc_core::sc_time* t0_ = nullptr;
  uint64_t period_ps_ = 1;
  bool first_ = true;
  std::string clk_id_;
  sc_core::sc_event arm_;
};

}  // namespace ptp::cycle

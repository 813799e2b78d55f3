// The TLM-2.0 bus model: host (initiator) -> bus (interconnect) -> processor (target).
//
// One frame = one segment of simulated time. The top is elaborated once per process (SystemC
// allows one elaboration); each simulate_frame() configures the modules, wakes the host and runs
// sc_start() until the host calls sc_pause(). All times inside a frame are kept in double seconds
// relative to the frame's start t0 and only rounded to sc_time (1 ps) for wait(), so rounding does
// not accumulate over millions of bursts and LT and AT compute the same recurrences:
//
//   write burst i (wire time s_i, latency L, credits W, FIFO depth D):
//     S_i   = max(link_free [+ turnaround on a direction change], host_ready_i, acc_{i-W})
//     E_i   = S_i + s_i                 (host may issue the next burst: END_REQ to the host)
//     A_i   = E_i + L                   (lands at the processor's port)
//     acc_i = max(A_i, acc_{i-1}, pop_{i-D})   (END_REQ from the processor: into its FIFO)
//     pop_i = max(acc_i, done_{i-1}),  done_i = pop_i + consume(burst i)
//   read burst j (issued at h_j = max(h_{j-1}, at_host_{j-tags}), data back on the wires):
//     Q_j = max(h_j + L, acc_prev, done_last)  (served once the pipeline has drained)
//     S_j = max(link_free [+ turnaround], Q_j),  E_j = S_j + s_j,  at the host at E_j + L
//
// LT evaluates them inside b_transport (time annotations, tlm_quantumkeeper); AT lets events and
// the 4-phase base protocol produce them (request exclusion, END_REQ withheld while the FIFO is
// full, credits in the bus), so the AT run checks the LT arithmetic.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <deque>
#include <limits>
#include <memory>
#include <vector>

#include <systemc>
#include <tlm>
#include <tlm_utils/simple_initiator_socket.h>
#include <tlm_utils/simple_target_socket.h>
#include <tlm_utils/tlm_quantumkeeper.h>

#include "models/bus/frame_timing.hpp"
#include "models/util/error.hpp"
#include "models/util/sc_run.hpp"

// libsystemc references sc_main; ptp has its own main(). Weak, so a real sc_main elsewhere wins.
__attribute__((weak)) int sc_main(int, char**) { return 0; }

namespace ptp::bus {

Timing parse_timing(const std::string& s) {
  if (s == "lt") return Timing::lt;
  if (s == "at") return Timing::at;
  throw Error("unknown timing style '" + s + "' (lt or at)");
}
const char* to_string(Timing t) { return t == Timing::lt ? "lt" : "at"; }

namespace {
using namespace sc_core;
using tlm::tlm_generic_payload;
using tlm::tlm_phase;
using tlm::tlm_sync_enum;

constexpr double kNegInf = -std::numeric_limits<double>::infinity();
// Times closer than this are the same instant (sc_time rounds to its resolution, 1 ps by default).
double g_eps = 1.5e-12;
inline double later(double a, double b) { return b > a + g_eps ? b : a; }

enum Dir { kNone = -1, kDown = 0, kUp = 1 };

// Everything one frame needs, shared by the three modules.
struct Segment {
  // configuration
  const BusSpec* spec = nullptr;
  TimingOptions opt;
  StreamSink* sink = nullptr;
  uint64_t stream_bytes = 0, fb_bytes = 0;
  uint32_t burst = 64;
  double line_rate = 1, latency = 0, turnaround = 0, budget = 0.033;
  uint32_t window = 1, fifo = 1;
  sc_time t0;
  // state
  double link_free = 0;
  int link_dir = kNone;
  bool done = false;
  // results
  FrameTiming r;
  double wire_busy = 0, stall = 0;
  double last_landed = 0;        // A of the last write burst
  double first_read_served = -1; // Q_0
  double last_read_at_host = 0;
  double done_last = 0;          // the consumer's last done
  double pipeline_busy = 0;
  double host_end = 0;

  double rel(const sc_time& t) const { return (t - t0).to_seconds(); }
  double now() const { return rel(sc_time_stamp()); }
  sc_time at(double s) const { return t0 + sc_time(s, SC_SEC); }
  // Delay from the current simulation time to relative time s (never negative).
  sc_time until(double s) const {
    const sc_time a = at(s), n = sc_time_stamp();
    return a > n ? a - n : SC_ZERO_TIME;
  }
  uint64_t wire_bytes(uint64_t payload) const {
    return payload + (payload + spec->payload_bytes - 1) / spec->payload_bytes * spec->overhead_bytes;
  }
  // The data wires: one burst in direction d, ready at `ready`, credit at `credit`. Returns E.
  double schedule(int d, double ready, double credit, uint64_t wire) {
    double base = link_free;
    if (link_dir != kNone && link_dir != d) base += turnaround;
    link_dir = d;
    const double s0 = later(base, ready);
    const double s = later(s0, credit);
    stall += s - s0;
    const double w = double(wire) / line_rate;
    wire_busy += w;
    link_free = s + w;
    return link_free;
  }
};
Segment* g_seg = nullptr;

std::vector<uint8_t>& scratch(std::size_t n) {
  static std::vector<uint8_t> buf;
  if (buf.size() < n) buf.assign(n, 0);
  return buf;
}

// Transaction pool for the AT host (many bursts outstanding).
class Pool : public tlm::tlm_mm_interface {
 public:
  tlm_generic_payload* get() {
    tlm_generic_payload* t;
    if (free_.empty()) {
      all_.push_back(std::make_unique<tlm_generic_payload>(this));
      t = all_.back().get();
    } else {
      t = free_.back();
      free_.pop_back();
    }
    t->acquire();
    return t;
  }
  void free(tlm_generic_payload* t) override {
    t->reset();
    free_.push_back(t);
  }

 private:
  std::vector<std::unique_ptr<tlm_generic_payload>> all_;
  std::vector<tlm_generic_payload*> free_;
};

// ---------------------------------------------------------------------------------------------
// The processor: a bounded input FIFO in front of a StreamSink, and a frame-buffer read port.
struct Processor : sc_module {
  tlm_utils::simple_target_socket<Processor> tsock;
  SC_HAS_PROCESS(Processor);
  explicit Processor(sc_module_name n) : sc_module(n), tsock("tsock") {
    tsock.register_b_transport(this, &Processor::b_transport);
    tsock.register_nb_transport_fw(this, &Processor::nb_transport_fw);
    SC_THREAD(consumer);
    set_stack_size(16 << 20);
    SC_THREAD(read_server);
    set_stack_size(1 << 20);
  }
  // per-frame state
  uint64_t n_writes = 0;
  double acc_prev = kNegInf, done_prev = 0;
  std::vector<double> pops;  // ring of the last D pop times (LT)
  // AT
  // A burst in the FIFO: the AT transaction (null in LT, where the host reuses its payload), and
  // its bytes.
  struct Item {
    tlm_generic_payload* t;
    const uint8_t* data;
    uint32_t bytes;
    double at;  // when it is in the FIFO (LT: its annotated acceptance, possibly ahead of now)
  };
  std::deque<Item> fifo;
  std::deque<tlm_generic_payload*> reads;
  tlm_generic_payload* pending = nullptr;
  bool idle = true;
  sc_event fifo_ev, idle_ev, read_ev, slot_ev;

  void reset(const Segment& s) {
    n_writes = 0;
    acc_prev = kNegInf;
    done_prev = 0;
    pops.assign(s.fifo, kNegInf);
    fifo.clear();
    reads.clear();
    pending = nullptr;
    idle = true;
  }
  void accepted(Segment& s, tlm_generic_payload& t, double acc) {
    acc_prev = acc;
    s.r.down_received_bytes += s.wire_bytes(t.get_data_length());
    if (acc <= s.budget + g_eps) s.r.bytes_by_budget += t.get_data_length();
  }
  double consume(Segment& s, const uint8_t* data, uint32_t bytes, double pop) {
    // pop: when the burst leaves the FIFO; returns done.
    const double busy = s.sink->consume(s.opt.stream_data ? data : nullptr, bytes);
    const double start = later(pop, s.now());  // the sink may have wait()ed (AT/LT both allow it)
    const double done = start + busy;
    s.pipeline_busy += done - pop;
    s.r.payload_consumed += bytes;
    s.done_last = done;
    done_prev = done;
    return done;
  }
  void serve_read(Segment& s, tlm_generic_payload& t, double q) {
    if (s.first_read_served < 0) s.first_read_served = q;
    s.sink->read_frame_buffer(t.get_address(), t.get_data_ptr(), t.get_data_length());
  }

  // LT: the recurrences, evaluated at the arrival time now + delay.
  void b_transport(tlm_generic_payload& t, sc_time& delay) {
    Segment& s = *g_seg;
    if (s.sink->timed()) return b_transport_timed(s, t, delay);
    const double arr = s.rel(sc_time_stamp() + delay);
    if (t.is_write()) {
      const uint64_t i = n_writes++;
      double& slot = pops[i % s.fifo];  // pop_{i-D}
      const double ready = later(arr, acc_prev);
      const double acc = later(ready, slot);
      if (acc > ready) ++s.r.fifo_full_count;
      accepted(s, t, acc);
      const double pop = later(acc, done_prev);
      slot = pop;
      consume(s, t.get_data_ptr(), t.get_data_length(), pop);
      delay = s.until(acc);
    } else {
      const double acc = later(arr, acc_prev);
      acc_prev = acc;
      const double q = later(acc, done_prev);
      serve_read(s, t, q);
      delay = s.until(q);
    }
    t.set_response_status(tlm::TLM_OK_RESPONSE);
  }

  // LT with a consumer in simulated time: the burst is queued in the FIFO at its arrival time
  // (annotated, so the host keeps its temporal decoupling). The FIFO counts every burst not yet
  // taken by the consumer, landed or still on the way; while it is full the call waits for a slot
  // in simulated time. The consumer thread takes each burst when it has landed, as in AT. A read
  // is served once the FIFO and the consumer are empty.
  void b_transport_timed(Segment& s, tlm_generic_payload& t, sc_time& delay) {
    const double arr = s.rel(sc_time_stamp() + delay);
    if (t.is_write()) {
      if (fifo.size() >= s.fifo) {
        // Back-pressure is what the burst waits for room once it is off the wires (arr -
        // latency; in AT that is where its END_REQ would have returned a credit). The host runs
        // ahead of simulated time by up to a quantum, so a FIFO that looks full may have room by
        // then: only a wait past that moment is a FIFO-full event and stall time.
        const double from = std::max(arr - s.latency, s.now());
        while (fifo.size() >= s.fifo) wait(slot_ev);
        if (s.now() > from + g_eps) {
          ++s.r.fifo_full_count;
          s.stall += s.now() - from;
        }
      }
      const double acc = later(arr, s.now());
      fifo.push_back({nullptr, t.get_data_ptr(), t.get_data_length(), acc});
      accepted(s, t, acc);
      fifo_ev.notify(SC_ZERO_TIME);
      delay = s.until(acc);
    } else {
      if (!(idle && fifo.empty())) {  // (once the stream is consumed, reads keep their annotations)
        wait(delay);
        delay = SC_ZERO_TIME;
        while (!(idle && fifo.empty())) wait(idle_ev);
      }
      const double q = later(later(arr, s.now()), done_prev);
      serve_read(s, t, q);  // (the sink may wait for the data)
      delay = s.until(q);
    }
    t.set_response_status(tlm::TLM_OK_RESPONSE);
  }

  // AT
  tlm_sync_enum nb_transport_fw(tlm_generic_payload& t, tlm_phase& ph, sc_time& delay) {
    Segment& s = *g_seg;
    if (ph == tlm::BEGIN_REQ) {
      if (t.is_write()) {
        if (fifo.size() < s.fifo) {
          fifo.push_back({&t, t.get_data_ptr(), t.get_data_length(), s.now()});
          accepted(s, t, s.now());
          fifo_ev.notify(SC_ZERO_TIME);
          ph = tlm::END_REQ;
          return tlm::TLM_UPDATED;
        }
        pending = &t;  // FIFO full: END_REQ withheld (back-pressure)
        ++s.r.fifo_full_count;
        return tlm::TLM_ACCEPTED;
      }
      reads.push_back(&t);
      read_ev.notify(SC_ZERO_TIME);
      ph = tlm::END_REQ;
      return tlm::TLM_UPDATED;
    }
    return tlm::TLM_COMPLETED;  // END_RESP
  }
  void respond(tlm_generic_payload& t) {
    t.set_response_status(tlm::TLM_OK_RESPONSE);
    tlm_phase ph = tlm::BEGIN_RESP;
    sc_time d = SC_ZERO_TIME;
    tsock->nb_transport_bw(t, ph, d);  // the bus completes at once (response exclusion kept)
  }
  void consumer() {
    while (true) {
      while (fifo.empty()) {
        idle = true;
        idle_ev.notify(SC_ZERO_TIME);
        wait(fifo_ev);
      }
      idle = false;
      Segment& s = *g_seg;
      if (s.at(fifo.front().at) > sc_time_stamp()) wait(s.until(fifo.front().at));  // (LT: not there yet)
      const Item it = fifo.front();
      fifo.pop_front();
      slot_ev.notify(SC_ZERO_TIME);
      const double pop = later(done_prev, s.now());
      if (pending) {  // a slot freed: accept the withheld request
        tlm_generic_payload* p = pending;
        pending = nullptr;
        fifo.push_back({p, p->get_data_ptr(), p->get_data_length(), s.now()});
        accepted(s, *p, s.now());
        tlm_phase ph = tlm::END_REQ;
        sc_time d = SC_ZERO_TIME;
        tsock->nb_transport_bw(*p, ph, d);
      }
      const double done = consume(s, it.data, it.bytes, pop);
      wait(s.until(done));
      if (it.t) respond(*it.t);  // (LT: the host had its answer at acceptance)
    }
  }
  void read_server() {
    while (true) {
      while (reads.empty()) wait(read_ev);
      while (!(idle && fifo.empty() && !pending)) wait(idle_ev);
      Segment& s = *g_seg;
      tlm_generic_payload* t = reads.front();
      reads.pop_front();
      serve_read(s, *t, later(done_prev, s.now()));
      respond(*t);
    }
  }
};

// ---------------------------------------------------------------------------------------------
// The bus: data wires with latency, turnaround and credits; counts every byte.
struct Bus : sc_module {
  tlm_utils::simple_target_socket<Bus> tsock;
  tlm_utils::simple_initiator_socket<Bus> isock;
  SC_HAS_PROCESS(Bus);
  explicit Bus(sc_module_name n) : sc_module(n), tsock("tsock"), isock("isock") {
    tsock.register_b_transport(this, &Bus::b_transport);
    tsock.register_nb_transport_fw(this, &Bus::nb_transport_fw);
    isock.register_nb_transport_bw(this, &Bus::nb_transport_bw);
    SC_THREAD(link);
    SC_THREAD(deliver_down);
    SC_THREAD(deliver_up);
  }
  uint64_t n_writes = 0;
  std::vector<double> accs;  // ring of the last W acceptance times (LT)
  // AT
  struct Job {
    tlm_generic_payload* t;
    int dir;
    double ready;
  };
  struct Timed {
    double at;
    tlm_generic_payload* t;
  };
  std::deque<Job> jobs;
  std::deque<Timed> down, up;
  uint32_t outstanding = 0;
  bool target_busy = false;  // a request forwarded, END_REQ not yet seen
  sc_event job_ev, credit_ev, down_ev, up_ev, target_ev;

  void reset(const Segment& s) {
    n_writes = 0;
    accs.assign(s.window, kNegInf);
    jobs.clear();
    down.clear();
    up.clear();
    outstanding = 0;
    target_busy = false;
  }
  // Bytes put on the wires (the far ends count what they receive).
  void count_down(Segment& s, tlm_generic_payload& t) {
    const uint64_t w = s.wire_bytes(t.get_data_length());
    s.r.down_sent_bytes += w;
    s.r.overhead_bytes += w - t.get_data_length();
  }
  void count_up(Segment& s, tlm_generic_payload& t) {
    const uint64_t w = s.wire_bytes(t.get_data_length());
    s.r.up_sent_bytes += w;
    s.r.overhead_bytes += w - t.get_data_length();
  }

  // LT
  void b_transport(tlm_generic_payload& t, sc_time& delay) {
    Segment& s = *g_seg;
    const double ready = s.rel(sc_time_stamp() + delay);
    if (t.is_write()) {
      double& credit = accs[n_writes++ % s.window];  // acc_{i-W}
      const double e = s.schedule(kDown, ready, credit, s.wire_bytes(t.get_data_length()));
      count_down(s, t);
      const double a = e + s.latency;
      s.last_landed = a;
      sc_time d = s.until(a);
      isock->b_transport(t, d);
      credit = s.rel(sc_time_stamp() + d);
      delay = s.until(e);  // the host may issue its next burst when this one is on the wires
    } else {
      sc_time d = s.until(ready + s.latency);
      isock->b_transport(t, d);
      const double q = s.rel(sc_time_stamp() + d);
      const double e = s.schedule(kUp, q, kNegInf, s.wire_bytes(t.get_data_length()));
      count_up(s, t);
      const double h = e + s.latency;
      s.last_read_at_host = std::max(s.last_read_at_host, h);
      delay = s.until(h);
    }
  }

  // AT, host side
  tlm_sync_enum nb_transport_fw(tlm_generic_payload& t, tlm_phase& ph, sc_time& delay) {
    Segment& s = *g_seg;
    if (ph == tlm::BEGIN_REQ) {
      if (t.is_write()) {
        jobs.push_back({&t, kDown, s.now()});
        job_ev.notify(SC_ZERO_TIME);
        return tlm::TLM_ACCEPTED;  // END_REQ when the burst is on the wires
      }
      // A read request travels on the command path (no data-wire bytes), in order behind writes.
      down.push_back({s.now() + s.latency, &t});
      down_ev.notify(SC_ZERO_TIME);
      ph = tlm::END_REQ;
      return tlm::TLM_UPDATED;
    }
    return tlm::TLM_COMPLETED;  // END_RESP
  }
  // AT, processor side
  tlm_sync_enum nb_transport_bw(tlm_generic_payload& t, tlm_phase& ph, sc_time& delay) {
    Segment& s = *g_seg;
    if (ph == tlm::END_REQ) {
      target_accepted(t);
      return tlm::TLM_ACCEPTED;
    }
    if (ph == tlm::BEGIN_RESP) {
      if (t.is_write()) {  // posted write completion: not on the wires, passed straight up
        tlm_phase p = tlm::BEGIN_RESP;
        sc_time d = SC_ZERO_TIME;
        tsock->nb_transport_bw(t, p, d);
      } else {
        jobs.push_back({&t, kUp, s.now()});
        job_ev.notify(SC_ZERO_TIME);
      }
      ph = tlm::END_RESP;
      return tlm::TLM_COMPLETED;
    }
    return tlm::TLM_ACCEPTED;
  }
  void target_accepted(tlm_generic_payload& t) {
    target_busy = false;
    target_ev.notify(SC_ZERO_TIME);
    if (t.is_write()) {
      --outstanding;
      credit_ev.notify(SC_ZERO_TIME);
    }
  }
  void link() {
    while (true) {
      while (jobs.empty()) wait(job_ev);
      Segment& s = *g_seg;
      const Job j = jobs.front();
      jobs.pop_front();
      double credit = kNegInf;
      if (j.dir == kDown && outstanding >= s.window) {
        while (outstanding >= s.window) wait(credit_ev);
        credit = s.now();
      }
      const uint64_t w = s.wire_bytes(j.t->get_data_length());
      const double e = s.schedule(j.dir, j.ready, credit, w);
      if (j.dir == kDown) ++outstanding;
      wait(s.until(e));
      if (j.dir == kDown) {
        count_down(s, *j.t);
        s.last_landed = e + s.latency;
        down.push_back({e + s.latency, j.t});
        down_ev.notify(SC_ZERO_TIME);
        tlm_phase ph = tlm::END_REQ;
        sc_time d = SC_ZERO_TIME;
        tsock->nb_transport_bw(*j.t, ph, d);
      } else {
        count_up(s, *j.t);
        up.push_back({e + s.latency, j.t});
        up_ev.notify(SC_ZERO_TIME);
      }
    }
  }
  void deliver_down() {
    while (true) {
      while (down.empty()) wait(down_ev);
      Segment& s = *g_seg;
      if (s.at(down.front().at) > sc_time_stamp()) {
        wait(s.until(down.front().at));
        continue;
      }
      while (target_busy) wait(target_ev);  // request exclusion on the processor hop
      tlm_generic_payload* t = down.front().t;
      down.pop_front();
      target_busy = true;
      tlm_phase ph = tlm::BEGIN_REQ;
      sc_time d = SC_ZERO_TIME;
      if (isock->nb_transport_fw(*t, ph, d) == tlm::TLM_UPDATED && ph == tlm::END_REQ) target_accepted(*t);
    }
  }
  void deliver_up() {
    while (true) {
      while (up.empty()) wait(up_ev);
      Segment& s = *g_seg;
      if (s.at(up.front().at) > sc_time_stamp()) {
        wait(s.until(up.front().at));
        continue;
      }
      tlm_generic_payload* t = up.front().t;
      up.pop_front();
      s.last_read_at_host = std::max(s.last_read_at_host, s.now());
      tlm_phase ph = tlm::BEGIN_RESP;
      sc_time d = SC_ZERO_TIME;
      tsock->nb_transport_bw(*t, ph, d);
    }
  }
};

// ---------------------------------------------------------------------------------------------
// The host: streams the bytes in bursts, then reads the frame buffer back.
struct Host : sc_module {
  tlm_utils::simple_initiator_socket<Host> isock;
  sc_event start_ev, end_req_ev, resp_ev;
  SC_HAS_PROCESS(Host);
  explicit Host(sc_module_name n) : sc_module(n), isock("isock") {
    isock.register_nb_transport_bw(this, &Host::nb_transport_bw);
    SC_THREAD(run);
    set_stack_size(16 << 20);
  }
  Pool pool;
  tlm_generic_payload* waiting = nullptr;  // AT: request awaiting END_REQ
  uint64_t responses = 0;
  uint32_t reads_out = 0;  // AT: read requests without their data yet

  void setup(tlm_generic_payload& t, bool write, uint64_t addr, uint8_t* data, uint32_t n) {
    t.set_command(write ? tlm::TLM_WRITE_COMMAND : tlm::TLM_READ_COMMAND);
    t.set_address(addr);
    t.set_data_ptr(data);
    t.set_data_length(n);
    t.set_streaming_width(n);
    t.set_byte_enable_ptr(nullptr);
    t.set_dmi_allowed(false);
    t.set_response_status(tlm::TLM_INCOMPLETE_RESPONSE);
  }
  uint8_t* write_data(Segment& s, uint64_t off, uint32_t n) {
    return s.opt.stream_data ? const_cast<uint8_t*>(s.opt.stream_data + off) : scratch(s.burst).data();
  }
  uint8_t* read_data(Segment& s, uint64_t off, uint32_t n) {
    return s.opt.fb_data ? s.opt.fb_data + off : scratch(s.burst).data();
  }

  void received(Segment& s, tlm_generic_payload& t) {
    if (!t.is_response_ok()) return;
    s.r.up_received_bytes += s.wire_bytes(t.get_data_length());
    s.r.fb_payload_received += t.get_data_length();
  }
  void run() {
    while (true) {
      wait(start_ev);
      Segment& s = *g_seg;
      if (s.opt.timing == Timing::lt)
        run_lt(s);
      else
        run_at(s);
      s.done = true;
      sc_pause();
    }
  }
  void run_lt(Segment& s) {
    tlm_utils::tlm_quantumkeeper::set_global_quantum(sc_time(s.opt.quantum_ns, SC_NS));
    tlm_utils::tlm_quantumkeeper qk;
    qk.reset();
    tlm_generic_payload t;
    for (uint64_t off = 0; off < s.stream_bytes; off += s.burst) {
      const uint32_t n = uint32_t(std::min<uint64_t>(s.burst, s.stream_bytes - off));
      setup(t, true, off, write_data(s, off, n), n);
      sc_time d = qk.get_local_time();
      isock->b_transport(t, d);
      ++s.r.write_bursts;
      if (t.is_response_ok()) ++s.r.write_responses;
      qk.set(d);
      if (qk.need_sync()) qk.sync();
    }
    // Read-back: a DMA engine with many outstanding reads, so the local time stays at the issue
    // time and the completions are collected. At most read_tags reads outstanding: read j is issued when read j - tags has completed.
    const double issue0 = s.now() + qk.get_local_time().to_seconds();
    double last = issue0, issue = issue0;
    std::vector<double> completed(s.opt.read_tags, kNegInf);
    uint64_t j = 0;
    for (uint64_t off = 0; off < s.fb_bytes; off += s.burst, ++j) {
      const uint32_t n = uint32_t(std::min<uint64_t>(s.burst, s.fb_bytes - off));
      double& tag = completed[j % s.opt.read_tags];
      issue = later(issue, tag);
      setup(t, false, off, read_data(s, off, n), n);
      sc_time d = s.until(issue);
      isock->b_transport(t, d);
      ++s.r.read_bursts;
      received(s, t);
      tag = s.rel(sc_time_stamp() + d);
      last = std::max(last, tag);
      qk.set(s.until(issue));
      if (qk.need_sync()) qk.sync();
    }
    last = std::max(last, s.done_last);
    qk.set(s.until(last));
    qk.sync();
    s.host_end = s.now();
  }
  void send(tlm_generic_payload* t) {
    tlm_phase ph = tlm::BEGIN_REQ;
    sc_time d = SC_ZERO_TIME;
    waiting = t;
    if (isock->nb_transport_fw(*t, ph, d) == tlm::TLM_UPDATED && ph == tlm::END_REQ) waiting = nullptr;
    while (waiting) wait(end_req_ev);
  }
  void run_at(Segment& s) {
    responses = 0;
    reads_out = 0;
    uint64_t issued = 0;
    for (uint64_t off = 0; off < s.stream_bytes; off += s.burst) {
      const uint32_t n = uint32_t(std::min<uint64_t>(s.burst, s.stream_bytes - off));
      tlm_generic_payload* t = pool.get();
      setup(*t, true, off, write_data(s, off, n), n);
      ++s.r.write_bursts;
      ++issued;
      send(t);
    }
    for (uint64_t off = 0; off < s.fb_bytes; off += s.burst) {
      const uint32_t n = uint32_t(std::min<uint64_t>(s.burst, s.fb_bytes - off));
      while (reads_out >= s.opt.read_tags) wait(resp_ev);
      ++reads_out;
      tlm_generic_payload* t = pool.get();
      setup(*t, false, off, read_data(s, off, n), n);
      ++s.r.read_bursts;
      ++issued;
      send(t);
    }
    while (responses < issued) wait(resp_ev);
    s.host_end = s.now();
  }
  tlm_sync_enum nb_transport_bw(tlm_generic_payload& t, tlm_phase& ph, sc_time& delay) {
    if (ph == tlm::END_REQ) {
      if (waiting == &t) waiting = nullptr;
      end_req_ev.notify(SC_ZERO_TIME);
      return tlm::TLM_ACCEPTED;
    }
    if (ph == tlm::BEGIN_RESP) {
      if (t.is_write() && t.is_response_ok()) ++g_seg->r.write_responses;
      if (t.is_read()) received(*g_seg, t), --reads_out;
      ++responses;
      resp_ev.notify(SC_ZERO_TIME);
      if (waiting == &t) waiting = nullptr;  // (cannot happen: END_REQ precedes BEGIN_RESP)
      t.release();
      ph = tlm::END_RESP;
      return tlm::TLM_COMPLETED;
    }
    return tlm::TLM_ACCEPTED;
  }
};

struct Top : sc_module {
  Host host;
  Bus bus;
  Processor proc;
  explicit Top(sc_module_name n) : sc_module(n), host("host"), bus("bus"), proc("proc") {
    host.isock.bind(bus.tsock);
    bus.isock.bind(proc.tsock);
  }
};

Top* g_top = nullptr;

Top& top() {
  if (!g_top) {
    setenv("SYSTEMC_DISABLE_COPYRIGHT_MESSAGE", "1", 0);  // before the kernel exists
    if (sc_get_status() != SC_ELABORATION)
      throw Error("the bus model must be elaborated before the SystemC simulation starts "
                  "(call ptp::bus::elaborate() during elaboration)");
    g_top = new Top("ptp_bus");
  }
  return *g_top;
}
}  // namespace

void elaborate() { top(); }

FrameTiming simulate_frame(const BusSpec& spec, uint64_t stream_bytes, uint64_t fb_bytes,
                           const TimingOptions& opt) {
  validate(spec);
  if (stream_bytes == 0 && fb_bytes == 0) throw Error("simulate_frame: nothing to transfer");
  if (!(opt.quantum_ns > 0) || opt.quantum_ns > 1e9) throw Error("quantum must be in (0, 1e9] ns");
  if (opt.fifo_bursts < 1 || opt.fifo_bursts > 1000000) throw Error("FIFO depth must be 1..10^6 bursts");
  if (!(opt.frame_budget_ms > 0) || opt.frame_budget_ms > 1e6) throw Error("frame budget must be in (0, 10^6] ms");
  if (opt.burst_bytes > (1u << 24)) throw Error("burst size must be at most 16 MiB");
  if (opt.read_tags < 1 || opt.read_tags > 65536) throw Error("read tags must be 1..65536");
  RateSink rate(opt.clock_mhz * 1e6,
                opt.triangles_per_clock > 0 ? opt.units * opt.triangles_per_clock * opt.bits_per_triangle / 8.0
                                            : std::numeric_limits<double>::infinity());
  if (!opt.sink) {
    if (!(opt.triangles_per_clock >= 0) || !std::isfinite(opt.triangles_per_clock))
      throw Error("triangles per clock must be zero (infinitely fast) or positive");
    if (opt.triangles_per_clock > 0) {
      if (!(opt.clock_mhz > 0) || !std::isfinite(opt.clock_mhz)) throw Error("clock MHz must be positive");
      if (!(opt.bits_per_triangle > 0) || !std::isfinite(opt.bits_per_triangle))
        throw Error("bits per triangle must be positive");
      if (opt.units < 1) throw Error("units must be at least 1");
    }
  }

  Top& t = top();
  if (sc_get_status() == SC_ELABORATION) sc_run(SC_ZERO_TIME);  // run the threads to their first wait

  g_eps = 1.5 * sc_get_time_resolution().to_seconds();
  Segment s;
  s.spec = &spec;
  s.opt = opt;
  s.sink = opt.sink ? opt.sink : &rate;
  s.stream_bytes = stream_bytes;
  s.fb_bytes = fb_bytes;
  s.burst = opt.burst_bytes ? opt.burst_bytes : spec.payload_bytes;
  s.line_rate = spec.line_bytes_per_s();
  s.latency = spec.latency_ns * 1e-9;
  s.turnaround = spec.turnaround_ns * 1e-9;
  s.budget = opt.frame_budget_ms * 1e-3;
  s.window = spec.window(s.burst);
  s.fifo = opt.fifo_bursts;
  s.t0 = sc_time_stamp();
  s.r.bus = spec.name;
  s.r.timing = opt.timing;
  s.r.stream_bytes = stream_bytes;
  s.r.fb_bytes = fb_bytes;
  g_seg = &s;
  t.proc.reset(s);
  t.bus.reset(s);
  s.sink->begin_frame();

  const auto w0 = std::chrono::steady_clock::now();
  t.host.start_ev.notify(SC_ZERO_TIME);
  sc_run();
  const auto w1 = std::chrono::steady_clock::now();
  g_seg = nullptr;
  if (!s.done) throw Error("bus simulation stopped before the frame ended (internal error)");

  FrameTiming r = s.r;
  r.sim_wall_seconds = std::chrono::duration<double>(w1 - w0).count();
  r.bus_bytes = r.down_sent_bytes + r.up_sent_bytes;
  r.wire_seconds = s.wire_busy;
  r.stall_seconds = s.stall;
  // The consumer's busy time: what it says it needed, or what bursts spent being consumed.
  r.pipeline_seconds = s.sink->busy_seconds() >= 0 ? s.sink->busy_seconds() : s.pipeline_busy;
  r.pipeline_cycles = s.sink->cycles();
  const double stream_phase = stream_bytes ? s.last_landed : 0;
  const double read_phase = fb_bytes ? s.last_read_at_host - s.first_read_served : 0;
  r.bus_seconds = stream_phase + read_phase;
  // The same traffic with an infinitely fast consumer, in closed form (docs/bus.md).
  double w_down = 0, w_up = 0;
  for (uint64_t off = 0; off < stream_bytes; off += s.burst)
    w_down += double(s.wire_bytes(std::min<uint64_t>(s.burst, stream_bytes - off))) / s.line_rate;
  for (uint64_t off = 0; off < fb_bytes; off += s.burst)
    w_up += double(s.wire_bytes(std::min<uint64_t>(s.burst, fb_bytes - off))) / s.line_rate;
  const double ideal_stream = stream_bytes ? s.latency + w_down : 0;
  const double ideal_read =
      fb_bytes ? (stream_bytes ? std::max(0.0, s.turnaround - s.latency) : 0.0) + w_up + s.latency : 0;
  r.bus_ideal_seconds = ideal_stream + ideal_read;
  r.frame_seconds = std::max({s.host_end, s.done_last, s.last_read_at_host});
  r.fps = r.frame_seconds > 0 ? 1.0 / r.frame_seconds : 0;
  r.meets_frame_budget = r.frame_seconds <= s.budget;
  r.bound_by = r.pipeline_seconds > ideal_stream ? "pipeline" : "bus";
  r.bus_utilisation = r.frame_seconds > 0 ? r.wire_seconds / r.frame_seconds : 0;
  return r;
}

nlohmann::json to_json(const FrameTiming& t) {
  nlohmann::json j;
  j["bus"] = t.bus;
  j["timing"] = to_string(t.timing);
  j["stream_bytes"] = t.stream_bytes;
  j["fb_bytes"] = t.fb_bytes;
  j["write_bursts"] = t.write_bursts;
  j["read_bursts"] = t.read_bursts;
  j["bus_bytes"] = t.bus_bytes;
  j["down_sent_bytes"] = t.down_sent_bytes;
  j["down_received_bytes"] = t.down_received_bytes;
  j["up_sent_bytes"] = t.up_sent_bytes;
  j["up_received_bytes"] = t.up_received_bytes;
  j["overhead_bytes"] = t.overhead_bytes;
  j["payload_consumed"] = t.payload_consumed;
  j["fb_payload_received"] = t.fb_payload_received;
  j["write_responses"] = t.write_responses;
  j["fifo_full_count"] = t.fifo_full_count;
  j["bytes_by_budget"] = t.bytes_by_budget;
  j["bus_seconds"] = t.bus_seconds;
  j["bus_ideal_seconds"] = t.bus_ideal_seconds;
  j["stall_seconds"] = t.stall_seconds;
  j["wire_seconds"] = t.wire_seconds;
  j["pipeline_seconds"] = t.pipeline_seconds;
  j["pipeline_cycles"] = t.pipeline_cycles;
  j["frame_seconds"] = t.frame_seconds;
  j["fps"] = t.fps;
  j["meets_frame_budget"] = t.meets_frame_budget;
  j["bound_by"] = t.bound_by;
  j["bus_utilisation"] = t.bus_utilisation;
  j["sim_wall_seconds"] = t.sim_wall_seconds;
  return j;
}

}  // namespace ptp::bus

// The yardstick of the simulation-speed benchmark: a bare 5-stage SC_CTHREAD pipeline with the
// same registered valid/ready handshake as the real blocks and one add per stage, fed by a
// source thread and drained by a sink thread (7 clocked threads, like the processor's 6 blocks
// plus the stream source). Its cycles per second of wall time are what the SystemC kernel gives
// a pipeline that does (almost) no work.
#include <chrono>
#include <ctime>

#include <systemc>

#include "models/util/sc_run.hpp"
#include "tb/cycle/cycle_tb.hpp"

namespace ptp::cycle_tb {

namespace {
using namespace sc_core;

SC_MODULE(ToyStage) {
  sc_in<bool> clk, rst;
  sc_in<bool> in_valid;
  sc_in<uint64_t> in_data;
  sc_out<bool> in_ready;
  sc_out<bool> out_valid;
  sc_out<uint64_t> out_data;
  sc_in<bool> out_ready;
  SC_CTOR(ToyStage) {
    SC_CTHREAD(run, clk.pos());
    reset_signal_is(rst, true);
  }
  void run() {
    bool rdy = true, hold_v = false, out_v = false;
    uint64_t hold = 0;
    in_ready.write(true);
    out_valid.write(false);
    wait();
    while (true) {
      if (out_v && out_ready.read()) out_v = false;
      const bool arrived = rdy && in_valid.read();
      if (!out_v && (arrived || hold_v)) {
        out_data.write((hold_v ? hold : in_data.read()) + 1);
        out_v = true;
        hold_v = false;
      } else if (arrived) {
        hold = in_data.read();
        hold_v = true;
      }
      rdy = !hold_v;
      out_valid.write(out_v);
      in_ready.write(rdy);
      wait();
    }
  }
};

SC_MODULE(ToySource) {
  sc_in<bool> clk, rst;
  sc_out<bool> out_valid;
  sc_out<uint64_t> out_data;
  sc_in<bool> out_ready;
  SC_CTOR(ToySource) {
    SC_CTHREAD(run, clk.pos());
    reset_signal_is(rst, true);
  }
  void run() {
    bool v = false;
    uint64_t n = 0;
    out_valid.write(false);
    wait();
    while (true) {
      if (v && out_ready.read()) v = false;
      if (!v) {
        out_data.write(n++);
        v = true;
      }
      out_valid.write(v);
      wait();
    }
  }
};

SC_MODULE(ToySink) {
  sc_in<bool> clk, rst;
  sc_in<bool> in_valid;
  sc_in<uint64_t> in_data;
  sc_out<bool> in_ready;
  uint64_t items = 0, sum = 0, target = 0;
  SC_CTOR(ToySink) {
    SC_CTHREAD(run, clk.pos());
    reset_signal_is(rst, true);
  }
  void run() {
    in_ready.write(true);
    wait();
    while (true) {
      if (in_valid.read()) {
        sum += in_data.read();
        if (++items == target) sc_pause();
      }
      wait();
    }
  }
};
}  // namespace

nlohmann::json toy_pipeline(uint64_t cycles) {
  constexpr int S = 5;
  // never destroyed: SystemC objects stay alive until the process ends
  sc_clock& clk = *new sc_clock("toy_clk", sc_time(5, SC_NS));
  sc_signal<bool>& rst = *new sc_signal<bool>("toy_rst");
  sc_vector<sc_signal<bool>>& v = *new sc_vector<sc_signal<bool>>("toy_v", S + 1);
  sc_vector<sc_signal<bool>>& r = *new sc_vector<sc_signal<bool>>("toy_r", S + 1);
  sc_vector<sc_signal<uint64_t>>& d = *new sc_vector<sc_signal<uint64_t>>("toy_d", S + 1);
  ToySource& src = *new ToySource("toy_src");
  sc_vector<ToyStage>& st = *new sc_vector<ToyStage>("toy_stage", S);
  ToySink& snk = *new ToySink("toy_sink");
  src.clk(clk);
  src.rst(rst);
  src.out_valid(v[0]);
  src.out_data(d[0]);
  src.out_ready(r[0]);
  for (int i = 0; i < S; ++i) {
    st[i].clk(clk);
    st[i].rst(rst);
    st[i].in_valid(v[i]);
    st[i].in_data(d[i]);
    st[i].in_ready(r[i]);
    st[i].out_valid(v[i + 1]);
    st[i].out_data(d[i + 1]);
    st[i].out_ready(r[i + 1]);
  }
  snk.clk(clk);
  snk.rst(rst);
  snk.in_valid(v[S]);
  snk.in_data(d[S]);
  snk.in_ready(r[S]);
  snk.target = cycles;
  rst.write(true);
  sc_run(sc_time(15, SC_NS));
  rst.write(false);
  const sc_time t0 = sc_time_stamp();
  timespec c0, c1;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &c0);
  const auto w0 = std::chrono::steady_clock::now();
  sc_run();
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count();
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &c1);
  const double cpu = double(c1.tv_sec - c0.tv_sec) + 1e-9 * double(c1.tv_nsec - c0.tv_nsec);
  const double cyc = (sc_time_stamp() - t0) / sc_time(5, SC_NS);
  nlohmann::json j;
  j["benchmark"] = "toy 5-stage SC_CTHREAD pipeline";
  j["items"] = snk.items;
  j["cycles"] = cyc;
  j["wall_seconds"] = wall;
  j["cpu_seconds"] = cpu;
  j["cycles_per_second"] = cyc / wall;
  j["cycles_per_cpu_second"] = cyc / cpu;
  j["items_per_second"] = double(snk.items) / wall;
  j["clocked_threads"] = S + 2;
  return j;
}

}  // namespace ptp::cycle_tb

// Bus timing: single transfers and long streams against hand-computed values, LT against AT,
// back-pressure, byte accounting, several frames per process.
#include <catch2/catch.hpp>

#include "models/bus/frame_timing.hpp"
#include "models/util/error.hpp"

using namespace ptp::bus;
using nlohmann::json;

namespace {
// 8 bits x 100 MT/s = 100 MB/s; 64-byte payload + 16 bytes overhead; 1 us latency; 50 ns turnaround.
BusSpec toy() {
  return bus_from_json(json{{"name", "toy"},
                            {"width_bits", 8},
                            {"transfer_rate_mts", 100},
                            {"payload_bytes", 64},
                            {"overhead_bytes", 16},
                            {"latency_ns", 1000},
                            {"turnaround_ns", 50}},
                       "toy");
}
TimingOptions fast_consumer(Timing t) {
  TimingOptions o;
  o.timing = t;
  o.triangles_per_clock = 0;
  return o;
}
void check_accounting(const FrameTiming& r, const BusSpec& b) {
  const uint64_t packets_w = (r.stream_bytes + b.payload_bytes - 1) / b.payload_bytes;
  const uint64_t packets_r = (r.fb_bytes + b.payload_bytes - 1) / b.payload_bytes;
  CHECK(r.down_sent_bytes == r.stream_bytes + packets_w * b.overhead_bytes);
  CHECK(r.down_received_bytes == r.down_sent_bytes);
  CHECK(r.up_sent_bytes == r.fb_bytes + packets_r * b.overhead_bytes);
  CHECK(r.up_received_bytes == r.up_sent_bytes);
  CHECK(r.overhead_bytes == (packets_w + packets_r) * b.overhead_bytes);
  CHECK(r.bus_bytes == r.stream_bytes + r.fb_bytes + r.overhead_bytes);
  CHECK(r.payload_consumed == r.stream_bytes);
  CHECK(r.fb_payload_received == r.fb_bytes);
  CHECK(r.write_responses == r.write_bursts);
}
void check_agree(const FrameTiming& lt, const FrameTiming& at) {
  CHECK(lt.bus_bytes == at.bus_bytes);
  CHECK(lt.down_received_bytes == at.down_received_bytes);
  CHECK(lt.up_received_bytes == at.up_received_bytes);
  CHECK(lt.payload_consumed == at.payload_consumed);
  CHECK(lt.write_bursts == at.write_bursts);
  CHECK(lt.read_bursts == at.read_bursts);
  CHECK(lt.bytes_by_budget == at.bytes_by_budget);
  CHECK(lt.fifo_full_count == at.fifo_full_count);
  CHECK(lt.frame_seconds == Approx(at.frame_seconds).epsilon(1e-6));
  CHECK(lt.bus_seconds == Approx(at.bus_seconds).epsilon(1e-6));
  CHECK(lt.pipeline_seconds == Approx(at.pipeline_seconds).epsilon(1e-6));
  CHECK(lt.stall_seconds == Approx(at.stall_seconds).epsilon(1e-6).margin(1e-9));
  CHECK(lt.bound_by == at.bound_by);
}
}  // namespace

TEST_CASE("bus: a single write burst, by hand", "[bus]") {
  const BusSpec b = toy();
  for (Timing t : {Timing::lt, Timing::at}) {
    INFO(to_string(t));
    const FrameTiming r = simulate_frame(b, 64, 0, fast_consumer(t));
    // 80 wire bytes at 100 MB/s = 0.8 us on the wires, + 1 us latency.
    CHECK(r.write_bursts == 1);
    CHECK(r.bus_bytes == 80);
    CHECK(r.wire_seconds == Approx(0.8e-6));
    CHECK(r.frame_seconds == Approx(1.8e-6).epsilon(1e-9));
    CHECK(r.bus_seconds == Approx(1.8e-6).epsilon(1e-9));
    CHECK(r.bus_ideal_seconds == Approx(1.8e-6));
    CHECK(r.stall_seconds == 0);
    check_accounting(r, b);
  }
}

TEST_CASE("bus: a write then a read-back, by hand", "[bus]") {
  const BusSpec b = toy();
  for (Timing t : {Timing::lt, Timing::at}) {
    INFO(to_string(t));
    const FrameTiming r = simulate_frame(b, 64, 64, fast_consumer(t));
    // Write on the wires 0..0.8 us, lands 1.8 us; the read request (issued at 0.8 us) lands at
    // 1.8 us; data on the wires from max(0.8 + 0.05, 1.8) to 2.6 us; at the host 3.6 us.
    CHECK(r.frame_seconds == Approx(3.6e-6).epsilon(1e-9));
    CHECK(r.bus_bytes == 160);
    CHECK(r.bus_utilisation == Approx(1.6 / 3.6));
    CHECK(r.bus_seconds == Approx(1.8e-6 + 1.8e-6).epsilon(1e-9));
    check_accounting(r, b);
  }
  // Read-back only: request lands at 1 us, data 1..1.8 us, host at 2.8 us (no turnaround: idle bus).
  const FrameTiming r = simulate_frame(b, 0, 64, fast_consumer(Timing::at));
  CHECK(r.frame_seconds == Approx(2.8e-6).epsilon(1e-9));
  // One read tag: every read waits for the previous one (2.8 us each); LT and AT alike.
  for (Timing t : {Timing::lt, Timing::at}) {
    TimingOptions o = fast_consumer(t);
    o.read_tags = 1;
    const FrameTiming one = simulate_frame(b, 0, 4 * 64, o);
    CHECK(one.frame_seconds == Approx(4 * 2.8e-6).epsilon(1e-9));
    check_accounting(one, b);
    o.read_tags = 2;  // two in flight: the second's request overlaps the first's data
    CHECK(simulate_frame(b, 0, 4 * 64, o).frame_seconds == Approx(2 * 2.8e-6 + 0.8e-6).epsilon(1e-9));
  }
  // Zero latency, turnaround visible: 0.8 us write, 0.05 us turnaround, 0.8 us read.
  BusSpec z = b;
  z.latency_ns = 0;
  for (Timing t : {Timing::lt, Timing::at})
    CHECK(simulate_frame(z, 64, 64, fast_consumer(t)).frame_seconds == Approx(1.65e-6).epsilon(1e-9));
}

TEST_CASE("bus: long streams run at the effective bandwidth", "[bus]") {
  for (const BusSpec& b : builtin_buses()) {
    INFO(b.name);
    const uint64_t bytes = 4000000;
    const FrameTiming r = simulate_frame(b, bytes, 0, fast_consumer(Timing::lt));
    const double expect = double(bytes) / b.effective_bytes_per_s() + b.latency_ns * 1e-9;
    CHECK(r.frame_seconds == Approx(expect).epsilon(1e-9).margin(3e-12));  // 1 ps rounding
    CHECK(r.bus_seconds == Approx(r.bus_ideal_seconds).epsilon(1e-9));
    CHECK(r.stall_seconds == 0);  // the automatic credits cover the latency
    CHECK(r.bound_by == "bus");
    check_accounting(r, b);
  }
  // With protocol overhead: 1 MB in 128-byte TLPs with 24 bytes each, over pcie16's 4000 MB/s line.
  const BusSpec tlp = bus_from_json(json{{"base", "pcie16"}, {"name", "tlp"}, {"overhead_bytes", 24}}, "t");
  const FrameTiming r = simulate_frame(tlp, 1 << 20, 0, fast_consumer(Timing::at));
  CHECK(r.overhead_bytes == (1u << 20) / 128 * 24);
  CHECK(r.frame_seconds == Approx((1 << 20) * 152.0 / 128.0 / 4e9 + 400e-9).epsilon(1e-9));
  check_accounting(r, tlp);
}

TEST_CASE("bus: LT and AT agree", "[bus]") {
  struct Case {
    const char* bus;
    uint64_t stream, fb;
    double tpc, mhz;
    uint32_t fifo, burst;
  };
  const Case cases[] = {
      {"agp8x", 1000000, 0, 0, 200, 16, 0},          // bus bound
      {"pcie16", 999999, 100000, 1, 200, 16, 0},     // pipeline bound (400 MB/s), odd sizes
      {"ddr533x2", 500000, 480000, 4, 500, 4, 0},    // 4 tri/clk x 500 MHz x 2 B = 4000 MB/s
      {"fbdimm667", 300000, 300000, 1, 1000, 2, 256},  // bursts split into payload packets
      {"ddr2-800x2", 64, 64, 1, 200, 1, 0},
  };
  for (const Case& c : cases) {
    INFO(c.bus << " stream " << c.stream << " fb " << c.fb);
    const BusSpec b = load_bus(c.bus);
    TimingOptions o;
    o.triangles_per_clock = c.tpc;
    o.clock_mhz = c.mhz;
    o.fifo_bursts = c.fifo;
    o.burst_bytes = c.burst;
    o.timing = Timing::lt;
    const FrameTiming lt = simulate_frame(b, c.stream, c.fb, o);
    o.quantum_ns = 10;
    const FrameTiming lt2 = simulate_frame(b, c.stream, c.fb, o);
    o.timing = Timing::at;
    const FrameTiming at = simulate_frame(b, c.stream, c.fb, o);
    check_agree(lt, at);
    check_agree(lt, lt2);  // the quantum changes speed, not results
    check_accounting(lt, b);
    check_accounting(at, b);
  }
}

namespace {
// A slow consumer that checks it gets every byte, in order.
struct CheckingSink : StreamSink {
  double bytes_per_s;
  uint64_t next = 0;
  bool in_order = true;
  explicit CheckingSink(double r) : bytes_per_s(r) {}
  void begin_frame() override { next = 0, in_order = true; }
  double consume(const std::uint8_t* d, std::size_t n) override {
    for (std::size_t i = 0; i < n; ++i)
      if (d[i] != std::uint8_t((next + i) * 7 + 3)) in_order = false;
    next += n;
    return double(n) / bytes_per_s;
  }
};
}  // namespace

TEST_CASE("bus: AT back-pressure stretches the bus and loses nothing", "[bus]") {
  const BusSpec b = load_bus("agp8x");  // 2000 MB/s
  const uint64_t bytes = 1 << 20;
  std::vector<std::uint8_t> data(bytes);
  for (uint64_t i = 0; i < bytes; ++i) data[i] = std::uint8_t(i * 7 + 3);
  TimingOptions o;
  o.timing = Timing::at;
  o.stream_data = data.data();
  o.fifo_bursts = 8;
  CheckingSink quick(1e15);
  o.sink = &quick;
  const FrameTiming free_run = simulate_frame(b, bytes, 0, o);
  CHECK(quick.in_order);
  CHECK(quick.next == bytes);
  CheckingSink slow(200e6);  // ten times slower than the bus
  o.sink = &slow;
  const FrameTiming pressed = simulate_frame(b, bytes, 0, o);
  CHECK(slow.in_order);
  CHECK(slow.next == bytes);
  check_accounting(pressed, b);
  CHECK(pressed.bound_by == "pipeline");
  CHECK(free_run.fifo_full_count == 0);
  CHECK(pressed.fifo_full_count > pressed.write_bursts / 2);  // END_REQ withheld again and again
  CHECK(free_run.bound_by == "bus");
  // The bus is held back to the consumer's pace: its stream phase lasts about as long as the
  // consumer (minus what the FIFO and the credits hold at the end).
  CHECK(pressed.bus_seconds > 8 * free_run.bus_seconds);
  CHECK(pressed.stall_seconds > 0.8 * (pressed.bus_seconds - free_run.bus_seconds));
  CHECK(pressed.frame_seconds == Approx(double(bytes) / 200e6).epsilon(0.01));
  const double held = double(o.fifo_bursts + b.window() + 1) * 64 / 200e6;
  CHECK(pressed.bus_seconds >= double(bytes) / 200e6 - held - 1e-6);
  // LT computes the same.
  o.timing = Timing::lt;
  const FrameTiming lt = simulate_frame(b, bytes, 0, o);
  CHECK(slow.in_order);
  check_agree(lt, pressed);
  // A FIFO of one burst: still nothing lost.
  o.timing = Timing::at;
  o.fifo_bursts = 1;
  const FrameTiming one = simulate_frame(b, bytes, 0, o);
  CHECK(slow.in_order);
  CHECK(one.payload_consumed == bytes);
  CHECK(one.frame_seconds == Approx(pressed.frame_seconds).epsilon(0.01));
}

TEST_CASE("bus: the rate consumer, frame budget and results fields", "[bus]") {
  const BusSpec b = load_bus("pcie16");
  TimingOptions o;  // 1 triangle/clock x 200 MHz x 16 bits = 400 MB/s
  const FrameTiming r = simulate_frame(b, 4000000, 0, o);
  CHECK(r.pipeline_seconds == Approx(0.01));
  CHECK(r.pipeline_cycles == 2000000);
  CHECK(r.bound_by == "pipeline");
  CHECK(r.meets_frame_budget);
  CHECK(r.fps == Approx(1 / r.frame_seconds));
  o.units = 16;  // 6400 MB/s: the bus bounds
  const FrameTiming r16 = simulate_frame(b, 4000000, 0, o);
  CHECK(r16.bound_by == "bus");
  CHECK(r16.frame_seconds == Approx(4000000 / 4e9 + 400e-9 + 128 / 6.4e9).epsilon(1e-6));
  // Budget: 160 MB over 4000 MB/s needs 40 ms.
  o.triangles_per_clock = 0;
  const FrameTiming big = simulate_frame(b, 160000000, 0, o);
  CHECK_FALSE(big.meets_frame_budget);
  CHECK(double(big.bytes_by_budget) == Approx(4e9 * 0.033).epsilon(1e-4));
  const json j = to_json(big);
  for (const char* k : {"bus", "bus_bytes", "bus_seconds", "pipeline_cycles", "frame_seconds", "fps",
                        "meets_frame_budget", "bound_by", "bus_utilisation"})
    CHECK(j.contains(k));
  // Bad options.
  TimingOptions bad;
  bad.fifo_bursts = 0;
  CHECK_THROWS_WITH(simulate_frame(b, 64, 0, bad), Catch::Contains("FIFO depth"));
  bad = TimingOptions{};
  bad.quantum_ns = 0;
  CHECK_THROWS_WITH(simulate_frame(b, 64, 0, bad), Catch::Contains("quantum"));
  bad = TimingOptions{};
  bad.clock_mhz = -1;
  CHECK_THROWS_WITH(simulate_frame(b, 64, 0, bad), Catch::Contains("clock"));
  CHECK_THROWS_WITH(simulate_frame(b, 0, 0, TimingOptions{}), Catch::Contains("nothing to transfer"));
  CHECK_THROWS_WITH(parse_timing("ca"), Catch::Contains("unknown timing"));
}

TEST_CASE("bus: many frames in one process are independent segments", "[bus]") {
  const BusSpec b = load_bus("ddr2-800x2");
  TimingOptions o;
  const FrameTiming first = simulate_frame(b, 100000, 50000, o);
  for (int i = 0; i < 20; ++i) {
    o.timing = i % 2 ? Timing::at : Timing::lt;
    const FrameTiming r = simulate_frame(b, 100000, 50000, o);
    CHECK(r.frame_seconds == Approx(first.frame_seconds).epsilon(1e-9));
    CHECK(r.bus_bytes == first.bus_bytes);
  }
}

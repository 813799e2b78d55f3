// The cycle-accurate SystemC model (hw/modules, models/cycle). SystemC elaborates once per process,
// so every simulation runs in a child process of ptp_cycle_tb, which prints a JSON report.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

#include "test_util.hpp"

#ifndef PTP_CYCLE_TB
#define PTP_CYCLE_TB "ptp_cycle_tb"
#endif

using nlohmann::json;

namespace {
using ptp::test::Run;
using ptp::test::run;
Run tb(const std::string& args) { return run(std::string("'") + PTP_CYCLE_TB + "' " + args); }

// One frame through the cycle model against the fast model: same frame buffer, same counters.
void check_identical(const std::string& args) {
  const Run r = tb("run " + args);
  INFO("ptp_cycle_tb run " << args << "\n" << r.out.substr(0, 4000));
  REQUIRE(r.rc == 0);
  const json& c = r.j["compare"];
  CHECK(c["fb_identical"].get<bool>());
  CHECK(c["counters_identical"].get<bool>());
  CHECK(c["cycle_fb_sha256"] == c["fast_fb_sha256"]);
  CHECK(r.j["cycle"]["counters"]["hits"].get<uint64_t>() > 1000);
  std::printf("cycle == fast: %-58s sha %.16s  triangles %8llu  split %7llu  cycles/triangle %.3f\n", args.c_str(),
              c["cycle_fb_sha256"].get<std::string>().c_str(),
              (unsigned long long)r.j["cycle"]["counters"]["triangles_in"].get<uint64_t>(),
              (unsigned long long)r.j["cycle"]["counters"]["triangles_split"].get<uint64_t>(),
              r.j["cycle"]["cycles_per_triangle"].get<double>());
}

std::string mesh(const std::string& name) { return "--mesh '" + ptp::test::shared_mesh(name) + "'"; }

// A VCD, parsed: full dotted names of the variables, value changes per name, timestamps.
struct Vcd {
  std::map<std::string, std::string> id_of;  // name (with [msb:0] when wide) -> id
  std::map<std::string, uint64_t> changes;   // id -> value changes after the first dump
  std::vector<uint64_t> times;
  bool ok = false;
};
Vcd parse_vcd(const std::string& path) {
  Vcd v;
  std::ifstream in(path);
  std::string tok;
  std::vector<std::string> scope;
  bool defs = true;
  while (defs && in >> tok) {
    if (tok == "$scope") {
      std::string kind, name, end;
      in >> kind >> name >> end;
      scope.push_back(name);
    } else if (tok == "$upscope") {
      in >> tok;
      if (!scope.empty()) scope.pop_back();
    } else if (tok == "$var") {
      std::string kind, width, id, name, rest;
      in >> kind >> width >> id >> name >> rest;
      std::string full;
      for (const std::string& s : scope) full += s + ".";
      full += name;
      if (rest != "$end") {
        full += rest;
        in >> rest;
      }
      v.id_of[full] = id;
    } else if (tok == "$enddefinitions") {
      in >> tok;
      defs = false;
    }
  }
  std::string line;
  bool dump = false;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    if (line[0] == '#') {
      v.times.push_back(std::stoull(line.substr(1)));
    } else if (line == "$dumpvars") {
      dump = true;
    } else if (line == "$end") {
      dump = false;
    } else if (!dump) {
      const std::string id = line[0] == 'b' ? line.substr(line.find(' ') + 1) : line.substr(1);
      ++v.changes[id];
    }
  }
  v.ok = !v.id_of.empty() && !v.times.empty();
  return v;
}
}  // namespace

TEST_CASE("cycle: the synthesizable-subset check passes on hw/ and catches planted violations", "[cycle][subset]") {
  const std::string script = std::string("python3 '") + PTP_SOURCE_DIR + "/scripts/check_synth_subset.py'";
  const Run clean = run(script + " '" + PTP_SOURCE_DIR + "/hw'");
  INFO(clean.out);
  CHECK(clean.rc == 0);
  CHECK(clean.out.find("PASS") != std::string::npos);
  const Run planted = run(script + " --self-test '" + PTP_SOURCE_DIR + "/hw'");
  INFO(planted.out);
  CHECK(planted.rc == 0);
  CHECK(planted.out.find("NOT CAUGHT") == std::string::npos);
  std::size_t caught = 0;
  for (std::size_t p = planted.out.find("caught:"); p != std::string::npos; p = planted.out.find("caught:", p + 1)) ++caught;
  CHECK(caught >= 10);
}

TEST_CASE("cycle: per-module testbenches with random handshake stalls", "[cycle][module]") {
  const char* cases[] = {"decoder --items 20000 --seed 4", "decoder --items 6000 --seed 9", "vertex --items 20000", "index --items 20000", "splitter --lanes 1 --items 8000 --seed 3",
                         "splitter --lanes 4 --items 8000 --seed 3", "splitter --lanes 2 --items 8000 --seed 5",
                         "tn --lanes 4 --items 10000", "tn --lanes 1 --items 10000", "fact --lanes 4 --items 10000",
                         "fact --lanes 1 --items 10000", "fb --lanes 4 --items 8000 --seed 1",
                         "fb --lanes 1 --items 8000 --seed 2"};
  for (const char* c : cases) {
    const Run r = tb(std::string("module ") + c);
    INFO("ptp_cycle_tb module " << c << "\n" << r.out.substr(0, 3000));
    CHECK(r.rc == 0);
    CHECK(r.j.value("pass", false));
    CHECK(r.j.value("protocol_errors", 0) == 0);
  }
}

TEST_CASE("cycle: bit-identical to the fast model on the default scene, N_sub 1 and 4", "[cycle][identical]") {
  check_identical("--width 160 --height 120 --supersample 1");
  check_identical("--width 160 --height 120 --supersample 4");
}

TEST_CASE("cycle: bit-identical to the fast model in exact coverage mode, N_sub 1, 4 and 16", "[cycle][identical][issue13]") {
  check_identical("--width 160 --height 120 --supersample 1 --coverage exact");
  check_identical("--width 160 --height 120 --supersample 4 --coverage exact");
  check_identical("--width 64 --height 48 --supersample 16 --coverage exact");
}

TEST_CASE("cycle: bit-identical on the Stanford bunny, N_sub 1 and 4", "[cycle][identical][mesh]") {
  check_identical("--width 160 --height 120 --supersample 1 " + mesh("stanford_bunny.obj"));
  check_identical("--width 160 --height 120 --supersample 4 " + mesh("stanford_bunny.obj"));
}

TEST_CASE("cycle: bit-identical on the Utah teapot, N_sub 1 and 4", "[cycle][identical][mesh]") {
  check_identical("--width 160 --height 120 --supersample 1 " + mesh("utah_teapot.obj"));
  check_identical("--width 160 --height 120 --supersample 4 " + mesh("utah_teapot.obj"));
}

TEST_CASE("cycle: bit-identical on spot, N_sub 1 and 4", "[cycle][identical][mesh]") {
  check_identical("--width 160 --height 120 --supersample 1 " + mesh("spot_23k.obj"));
  check_identical("--width 160 --height 120 --supersample 4 " + mesh("spot_23k.obj"));
}

TEST_CASE("cycle: bit-identical on the human body and the dragon at N_sub 4", "[cycle][identical][mesh]") {
  check_identical("--width 128 --height 96 --supersample 4 " + mesh("human_smpl_male.obj"));
  check_identical("--width 128 --height 96 --supersample 4 " + mesh("stanford_dragon_res3.obj"));
}

TEST_CASE("cycle: units, lanes, tiles, N_sub 16 and the strip input leave the frame unchanged", "[cycle][identical]") {
  // K = 3 units sharing the stream and the banked frame buffer, 2 lanes, 8 passes of 26 rows, RAM swept
  check_identical("--width 128 --height 96 --supersample 4 --units 3 --lanes 2 --tile 7000 --clear-first");
  // one lane: children one per clock; N_sub = 16: depth-2 splits (16 children) on 16 lanes
  check_identical("--width 96 --height 72 --supersample 4 --lanes 1");
  check_identical("--width 64 --height 48 --supersample 16 --lanes 16 --units 2");
}

TEST_CASE("cycle: a long non-splitting stream runs at one triangle per clock per unit", "[cycle][throughput]") {
  for (int units : {1, 2}) {
    const Run r = tb("sustained --triangles 192000 --units " + std::to_string(units));  // 120 strips
    INFO(r.out.substr(0, 3000));
    REQUIRE(r.rc == 0);
    const json& c = r.j["cycle"];
    CHECK(r.j["compare"]["identical"].get<bool>());
    CHECK(c["counters"]["triangles_split"] == 0);
    const uint64_t tris = c["counters"]["triangles_in"], verts = r.j["vertices"];
    const uint64_t stream = c["cycles_stream"];
    // a strip of n vertices carries n - 2 triangles: the stream takes one clock per vertex per unit,
    // plus the pipeline's fill (7 blocks) and the end-of-pass marker, and a few clocks per chunk
    // (the decoder reads the chunk's descriptor and fills its window before the first start)
    const uint64_t chunks = r.j["chunks"];
    CHECK(chunks > 10);
    CHECK(stream <= verts / uint64_t(units) + 64 + 8 * chunks);
    const double tpc = double(tris) / double(stream);
    CHECK(tpc >= 0.995 * units * double(tris) / double(verts));
    std::printf("sustained, %d unit(s): %llu triangles (%llu vertices) in %llu stream cycles = %.4f triangles/clock\n",
                units, (unsigned long long)tris, (unsigned long long)verts, (unsigned long long)stream, tpc);
    if (units == 1)  // nothing waits for anything (two units may meet at a frame-buffer bank)
      for (const json& s : c["stages"])
        if (s["stage"] != "fb") CHECK(s["stall"].get<uint64_t>() == 0);
  }
}

TEST_CASE("cycle: VCD of every stage, parsed back, with a cycle window and a module filter", "[cycle][vcd]") {
  const std::string vcd = "ptp_test_cycle.vcd";
  const Run r = tb("run --width 64 --height 48 --supersample 4 --no-fast --vcd " + vcd + " --vcd-from 200 --vcd-to 1200");
  INFO(r.out.substr(0, 2000));
  REQUIRE(r.rc == 0);
  const Vcd v = parse_vcd(vcd);
  REQUIRE(v.ok);
  // the decoder and the five stages of Fig. 3 (and the index unit, the input port, the read-back)
  // with their handshakes
  for (const char* s : {"top.u_0.vertex.out_valid", "top.u_0.vertex.in_ready", "top.u_0.vertex.out_l[61:0]",
                        "top.u_0.index.out_n_z[15:0]", "top.u_0.splitter.out_valid", "top.u_0.splitter.out_mask[3:0]",
                        "top.u_0.splitter.lane0_n_y2[15:0]", "top.u_0.tn.lane0_t[31:0]", "top.u_0.tn.out_ready",
                        "top.u_0.fact.lane0_hit", "top.u_0.fact.lane0_addr[31:0]", "top.fb.bank0_we",
                        "top.fb.bank0_data[61:0]", "top.port.valid", "top.port.ready", "top.u_0.decoder.out_valid",
                        "top.u_0.decoder.in_ready", "top.u_0.decoder.r_phase[2:0]", "top.readback.valid", "top.clk"}) {
    INFO(s);
    CHECK(v.id_of.count(s) == 1);
  }
  // values move in every stage
  for (const char* s : {"top.u_0.decoder.r_phase[2:0]", "top.u_0.vertex.out_l[61:0]", "top.u_0.index.out_n_z[15:0]", "top.u_0.splitter.lane0_n_z0[15:0]",
                        "top.u_0.tn.lane0_t[31:0]", "top.u_0.fact.lane0_hit", "top.fb.bank0_we"}) {
    INFO(s);
    CHECK(v.changes.count(v.id_of.at(s)) == 1);
  }
  // the window: cycles 200..1199 at 200 MHz (5000 ps), a rising and a falling clock per cycle
  CHECK(v.times.front() == 200u * 5000u);
  CHECK(v.times.back() == 1199u * 5000u + 2500u);
  CHECK(v.times.size() == 2000u);
  // every signal of the GTKWave save file is in the trace
  std::ifstream gtkw(std::string(PTP_SOURCE_DIR) + "/hw/modules/ptp_pipeline.gtkw");
  REQUIRE(gtkw.good());
  std::string line;
  std::size_t listed = 0;
  while (std::getline(gtkw, line)) {
    if (line.empty() || line[0] == '[' || line[0] == '@' || line[0] == '-' || line[0] == '*') continue;
    ++listed;
    INFO("gtkw signal " << line);
    CHECK(v.id_of.count(line) == 1);
  }
  CHECK(listed > 50);
  // module filter
  const Run f = tb("run --width 64 --height 48 --no-fast --vcd " + vcd + " --vcd-modules fact,fb --vcd-to 100");
  REQUIRE(f.rc == 0);
  const Vcd w = parse_vcd(vcd);
  REQUIRE(w.ok);
  for (const auto& kv : w.id_of) {
    INFO(kv.first);
    CHECK((kv.first == "top.clk" || kv.first.find(".fact.") != std::string::npos ||
           kv.first.find("top.fb.") != std::string::npos));
  }
  CHECK(w.id_of.count("top.u_0.fact.lane0_hit") == 1);
  CHECK(w.times.size() == 200u);
  // no VCD unless asked; a filter that matches nothing is an error
  const Run bad = tb("run --width 64 --height 48 --no-fast --vcd " + vcd + " --vcd-modules nosuchblock");
  CHECK(bad.rc == 1);
  CHECK(bad.out.find("matches no traced block") != std::string::npos);
  std::remove(vcd.c_str());
}

TEST_CASE("cycle: one elaboration per process, frames repeat after a reset", "[cycle]") {
  const Run r = tb("run --width 64 --height 48 --supersample 4 --repeat 3");
  INFO(r.out.substr(0, 3000));
  REQUIRE(r.rc == 0);
  CHECK(r.j["compare"]["identical"].get<bool>());
  CHECK(r.j["repeats_identical"].get<bool>());
  CHECK(r.j["reelaboration_refused"].get<bool>());
  // the on-chip frame buffer: 2^20 samples of 62 bits
  CHECK(r.j["cycle"]["fb_ram_bits"].get<uint64_t>() == (uint64_t(1) << 20) * 62u);
}

TEST_CASE("cycle: co-simulated with the bus, back-pressure stalls the bus and an empty bus starves the pipeline",
          "[cycle][bus]") {
  // a fast bus (FB-DIMM, 21.5 GB/s) into one unit: the processor is the bottleneck, the bus's FIFO
  // fills (END_REQ withheld) and the port holds beats; the frame is the hardware's time
  const Run f = tb("run --width 128 --height 96 --bus fbdimm667 --timing at");
  INFO(f.out.substr(0, 3000));
  REQUIRE(f.rc == 0);
  CHECK(f.j["compare"]["identical"].get<bool>());
  const json& fb = f.j["bus"];
  CHECK(fb["fifo_full_count"].get<uint64_t>() > 100);
  CHECK(f.j["cycle"]["port"]["stall_cycles"].get<uint64_t>() > 1000);
  CHECK(fb["down_received_bytes"] == fb["down_sent_bytes"]);
  CHECK(fb["payload_consumed"] == f.j["cycle"]["port"]["bytes"]);  // every packet byte reached the port
  const double hw_s = f.j["cycle"]["cycles"].get<double>() / 200e6;
  CHECK(fb["frame_seconds"].get<double>() >= hw_s);
  CHECK(fb["frame_seconds"].get<double>() < hw_s * 1.2);
  // a slow bus (8 bits at 100 MT/s = 100 MB/s): the decoders wait for the stream's bits and the
  // frame takes the bus's time
  const std::string slow = "ptp_test_slow_bus.json";
  {
    std::ofstream o(slow);
    o << R"({"name": "slow", "width_bits": 8, "transfer_rate_mts": 100})";
  }
  const Run s = tb("run --width 128 --height 96 --bus " + slow + " --timing at");
  INFO(s.out.substr(0, 3000));
  REQUIRE(s.rc == 0);
  CHECK(s.j["compare"]["identical"].get<bool>());
  uint64_t starve = 0;
  for (const json& st : s.j["cycle"]["stages"])
    if (st["stage"] == "decoder") starve = st["starve"];
  CHECK(starve > 10000);
  CHECK(s.j["cycle"]["port"]["empty_cycles"].get<uint64_t>() > 10000);
  const double bytes = s.j["bus"]["bus_bytes"].get<double>();
  CHECK(s.j["bus"]["frame_seconds"].get<double>() >= bytes / 100e6);
  CHECK(s.j["bus"]["frame_seconds"].get<double>() < bytes / 100e6 * 1.05);
  std::remove(slow.c_str());
  // LT gives the same frame buffer
  const Run lt = tb("run --width 96 --height 72 --supersample 4 --units 2 --bus pcie16 --timing lt");
  INFO(lt.out.substr(0, 2000));
  REQUIRE(lt.rc == 0);
  CHECK(lt.j["compare"]["identical"].get<bool>());
}

TEST_CASE("cycle: the simulator skips untouched frame-buffer tiles and the idle clock, with the same frame",
          "[cycle][skip]") {
  const Run a = tb("run --width 160 --height 120 --supersample 4 --bus agp8x --timing at");
  const Run b = tb("run --width 160 --height 120 --supersample 4 --bus agp8x --timing at --read-all --keep-clock");
  INFO(a.out.substr(0, 1500) << "\n" << b.out.substr(0, 1500));
  REQUIRE(a.rc == 0);
  REQUIRE(b.rc == 0);
  CHECK(a.j["compare"]["identical"].get<bool>());
  CHECK(b.j["compare"]["identical"].get<bool>());
  // the dirty tiles: fewer read-back clocks, some runs skipped; every run read without them
  CHECK(a.j["cycle"]["fb_tiles_skipped"].get<uint64_t>() > 0);
  CHECK(b.j["cycle"]["fb_tiles_skipped"].get<uint64_t>() == 0);
  CHECK(a.j["cycle"]["cycles_readback"].get<uint64_t>() < b.j["cycle"]["cycles_readback"].get<uint64_t>());
  // one beat per 2 x 2 block, plus the banks' three clocks from a read to its data and the end clock
  CHECK(b.j["cycle"]["cycles_readback"].get<uint64_t>() == 320u * 240u / 4u + 4u);
  // the bus reads the whole frame buffer either way; the frame ends when the bus read-back does
  CHECK(a.j["bus"]["fb_payload_received"] == b.j["bus"]["fb_payload_received"]);
  CHECK(a.j["bus"]["frame_seconds"].get<double>() <= b.j["bus"]["frame_seconds"].get<double>() + 1e-9);
  // a slow bus (100 MB/s): the processor empties between bursts and the clock sleeps until the next
  // one; the same frame, the same frame time to a clock (a burst landing exactly on an edge may be
  // seen at that edge), idle clocks counted as if simulated
  const std::string slow = "ptp_test_slow_bus2.json";
  {
    std::ofstream o(slow);
    o << R"({"name": "slow", "width_bits": 8, "transfer_rate_mts": 100})";
  }
  const Run c = tb("run --width 96 --height 72 --bus " + slow + " --timing at");
  const Run d = tb("run --width 96 --height 72 --bus " + slow + " --timing at --keep-clock");
  std::remove(slow.c_str());
  INFO(c.out.substr(0, 1500) << "\n" << d.out.substr(0, 1500));
  REQUIRE(c.rc == 0);
  REQUIRE(d.rc == 0);
  CHECK(c.j["compare"]["identical"].get<bool>());
  CHECK(c.j["cycle"]["port"]["clocks_skipped"].get<uint64_t>() > 10000);
  CHECK(d.j["cycle"]["port"]["clocks_skipped"].get<uint64_t>() == 0);
  const double fc = c.j["bus"]["frame_seconds"], fd = d.j["bus"]["frame_seconds"];
  CHECK(std::abs(fc - fd) <= 5e-9 * 2);
  const int64_t cc = c.j["cycle"]["cycles"], cd = d.j["cycle"]["cycles"];
  CHECK(std::abs(cc - cd) <= 2);
  CHECK(c.j["cycle"]["cycles_stream"].get<int64_t>() - d.j["cycle"]["cycles_stream"].get<int64_t>() <= 2);
}

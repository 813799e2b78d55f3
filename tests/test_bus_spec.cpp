// Bus specs: the built-ins match Table 1, user buses from JSON, bad specs get a clear error.
#include <cstdio>
#include <fstream>

#include <catch2/catch.hpp>

#include "models/bus/bus_spec.hpp"
#include "models/util/error.hpp"

using ptp::bus::BusSpec;
using ptp::bus::bus_from_json;
using nlohmann::json;

namespace {
void check_error(const json& j, const std::string& fragment) {
  INFO("json: " << j.dump() << "; expected an error mentioning: " << fragment);
  try {
    bus_from_json(j, "test");
    FAIL("no error");
  } catch (const ptp::Error& e) {
    INFO("error: " << e.what());
    CHECK(std::string(e.what()).find(fragment) != std::string::npos);
  }
}
json good() {
  return json{{"name", "mybus"},     {"width_bits", 64},        {"transfer_rate_mts", 800}, {"lanes", 2},
              {"efficiency", 0.9},   {"payload_bytes", 64},     {"overhead_bytes", 8},     {"latency_ns", 50},
              {"turnaround_ns", 7.5}};
}
}  // namespace

TEST_CASE("bus: built-ins have Table 1's bandwidths", "[bus]") {
  const std::vector<std::pair<std::string, double>> table1 = {{"agp8x", 2000},      {"pcie16", 4000},
                                                               {"pcie32", 8000},     {"ddr533x2", 8533},
                                                               {"ddr2-800x2", 12800}, {"fbdimm667", 21504}};
  REQUIRE(ptp::bus::builtin_buses().size() == table1.size());
  for (std::size_t i = 0; i < table1.size(); ++i) {
    const BusSpec& b = ptp::bus::builtin_buses()[i];
    INFO(b.name);
    CHECK(b.name == table1[i].first);
    CHECK(b.paper_mb_s == table1[i].second);
    // DDR-533: 2 x 8 B x 533.33 MT/s = 8533.33 MB/s, the table's 8533 truncated.
    CHECK(b.effective_bytes_per_s() / 1e6 == Approx(table1[i].second).epsilon(1e-4));
    CHECK_NOTHROW(ptp::bus::validate(b));
    CHECK(ptp::bus::load_bus(b.name).name == b.name);
  }
  // The physical parameters behind them.
  const BusSpec pcie = ptp::bus::load_bus("pcie16");
  CHECK(pcie.raw_bytes_per_s() == Approx(5e9));
  CHECK(pcie.efficiency == 0.8);
  const BusSpec agp = ptp::bus::load_bus("agp8x");
  CHECK(agp.raw_bytes_per_s() == Approx(2133.333e6).epsilon(1e-6));
}

TEST_CASE("bus: a user bus from JSON", "[bus]") {
  const BusSpec b = bus_from_json(good(), "test");
  CHECK(b.name == "mybus");
  CHECK(b.raw_bytes_per_s() == Approx(12800e6));
  CHECK(b.line_bytes_per_s() == Approx(11520e6));
  CHECK(b.effective_bytes_per_s() == Approx(11520e6 * 64.0 / 72.0));
  CHECK(b.wire_seconds(64) == Approx(72 / 11520e6));
  // Derived from a built-in, one field changed.
  const BusSpec d = bus_from_json(json{{"base", "pcie16"}, {"name", "pcie16-tlp"}, {"overhead_bytes", 24}}, "test");
  CHECK(d.lanes == 16);
  CHECK(d.effective_bytes_per_s() == Approx(4000e6 * 128.0 / 152.0));
  CHECK(d.paper_mb_s == 0);
  // Round trip through to_json.
  const json j = ptp::bus::to_json(b);
  json back = j;
  for (const char* k : {"window_bursts", "raw_mb_s", "effective_mb_s"}) back.erase(k);
  CHECK(bus_from_json(back, "round trip").effective_bytes_per_s() == Approx(b.effective_bytes_per_s()));
  // From a file.
  const std::string path = "test_bus_spec_user.json";
  std::ofstream(path) << good().dump();
  CHECK(ptp::bus::load_bus(path).name == "mybus");
  std::remove(path.c_str());
}

TEST_CASE("bus: bad bus specs are refused with the field named", "[bus]") {
  auto with = [](const char* k, json v) {
    json j = good();
    j[k] = v;
    return j;
  };
  auto without = [](const char* k) {
    json j = good();
    j.erase(k);
    return j;
  };
  check_error(json::array(), "expected a JSON object");
  check_error(without("name"), "'name' is missing");
  check_error(without("width_bits"), "'width_bits' is missing");
  check_error(without("transfer_rate_mts"), "'transfer_rate_mts' is missing");
  check_error(with("name", 3), "'name' must be a string");
  check_error(with("name", ""), "'name' must be a non-empty");
  check_error(with("width_bits", 0), "'width_bits' must be a positive");
  check_error(with("width_bits", -8), "'width_bits' must be a positive");
  check_error(with("width_bits", "64"), "'width_bits' must be a number");
  check_error(with("transfer_rate_mts", 0), "'transfer_rate_mts' must be a positive");
  check_error(with("transfer_rate_mts", -800), "'transfer_rate_mts' must be a positive");
  check_error(with("transfer_rate_mts", 1e300), "'transfer_rate_mts' is too large");
  check_error(with("transfer_rate_mts", nullptr), "'transfer_rate_mts' must be a number");
  check_error(with("lanes", 0), "'lanes' must be a positive");
  check_error(with("lanes", 2.5), "'lanes' must be a whole number");
  check_error(with("lanes", 1e12), "'lanes' is too large");
  check_error(with("lanes", true), "'lanes' must be a number");
  check_error(with("efficiency", 0), "'efficiency' must be in (0, 1]");
  check_error(with("efficiency", 1.5), "'efficiency' must be in (0, 1]");
  check_error(with("payload_bytes", 0), "'payload_bytes' must be a positive");
  check_error(with("payload_bytes", 1e20), "'payload_bytes' is too large");
  check_error(with("payload_bytes", json::array({64})), "'payload_bytes' must be a number");
  check_error(with("overhead_bytes", -1), "'overhead_bytes' must be zero or positive");
  check_error(with("latency_ns", -5), "'latency_ns' must be zero or positive");
  check_error(with("latency_ns", 1e30), "'latency_ns' is too large");
  check_error(with("turnaround_ns", "fast"), "'turnaround_ns' must be a number");
  check_error(with("credits", -2), "'credits' must be zero or positive");
  check_error(with("widht_bits", 64), "'widht_bits' is not a bus field");
  check_error(with("base", "isa"), "'base' names no built-in bus");
  // Each field fine, the product too large.
  json huge = good();
  huge["width_bits"] = 4096;
  huge["transfer_rate_mts"] = 1e6;
  huge["lanes"] = 4096;
  check_error(huge, "more than the limit");
  // Names and files.
  CHECK_THROWS_WITH(ptp::bus::load_bus("isa16"), Catch::Contains("unknown bus 'isa16'"));
  CHECK_THROWS_WITH(ptp::bus::load_bus("/nonexistent/bus.json"), Catch::Contains("cannot open bus file"));
  const std::string path = "test_bus_spec_bad.json";
  std::ofstream(path) << "{ \"name\": \"x\", ";
  CHECK_THROWS_WITH(ptp::bus::load_bus(path), Catch::Contains("is not valid JSON"));
  std::remove(path.c_str());
}

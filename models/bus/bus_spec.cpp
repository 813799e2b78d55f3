#include "models/bus/bus_spec.hpp"

#include <cmath>
#include <fstream>
#include <set>
#include <sstream>

#include "models/util/error.hpp"

namespace ptp::bus {

namespace {
// Sanity bounds: generous (the paper mentions 70-75 TB/s links) but far from overflow.
constexpr double kMaxWidthBits = 4096;
constexpr double kMaxRateMts = 1e6;      // 1 PT/s per lane
constexpr int kMaxLanes = 4096;
constexpr double kMaxRawBytesPerS = 1e15;  // 1 PB/s
constexpr uint32_t kMaxPayload = 1u << 24;   // 16 MiB per burst
constexpr uint32_t kMaxOverhead = 1u << 16;
constexpr double kMaxNs = 1e9;               // one second

BusSpec make(const char* name, const char* desc, double width, double mts, int lanes, double eff,
             uint32_t payload, uint32_t overhead, double lat, double turn, double paper) {
  BusSpec b;
  b.name = name;
  b.description = desc;
  b.width_bits = width;
  b.transfer_rate_mts = mts;
  b.lanes = lanes;
  b.efficiency = eff;
  b.payload_bytes = payload;
  b.overhead_bytes = overhead;
  b.latency_ns = lat;
  b.turnaround_ns = turn;
  b.paper_mb_s = paper;
  return b;
}

[[noreturn]] void fail(const std::string& where, const std::string& field, const std::string& what) {
  throw Error("bus " + where + ": field '" + field + "' " + what);
}
}  // namespace

uint32_t BusSpec::window(uint32_t burst) const {
  if (credits > 0) return credits;
  // Enough bursts in flight to keep the wires busy across the latency, plus two.
  const uint64_t packets = (uint64_t(burst) + payload_bytes - 1) / payload_bytes;
  const double per_burst = double(burst + packets * overhead_bytes) / line_bytes_per_s();
  const double w = std::ceil(latency_ns * 1e-9 / per_burst) + 2.0;
  return uint32_t(std::min(w, 1e6));
}

const std::vector<BusSpec>& builtin_buses() {
  // Parameters: docs/bus.md explains each choice. Effective bandwidth = Table 1 exactly.
  static const std::vector<BusSpec> buses = {
      // 32 bit x 66.67 MHz x 8 = 2133.3 MB/s peak; the paper's "2000" is the rounded 2 GB/s, here
      // a 15/16 efficiency (arbitration, wait states).
      make("agp8x", "AGP 8x: 32-bit, 533.33 MT/s, 15/16 protocol efficiency", 32, 1600.0 / 3.0, 1,
           15.0 / 16.0, 64, 0, 250, 30, 2000),
      // PCIe 1.x: 2.5 GT/s per lane, 8b/10b -> 250 MB/s per lane and direction.
      make("pcie16", "PCI Express 1.x x16: 16 lanes x 2.5 GT/s, 8b/10b", 1, 2500, 16, 0.8, 128, 0, 400, 0,
           4000),
      make("pcie32", "PCI Express 1.x x32: 32 lanes x 2.5 GT/s, 8b/10b", 1, 2500, 32, 0.8, 128, 0, 400, 0,
           8000),
      // Two 64-bit channels; peak rate (no refresh, no row misses), 64-byte bursts (BL8).
      make("ddr533x2", "DDR-533 dual channel: 2 x 64-bit x 533.33 MT/s", 64, 1600.0 / 3.0, 2, 1.0, 64, 0,
           45, 7.5, 8533),
      make("ddr2-800x2", "DDR2-800 dual channel: 2 x 64-bit x 800 MT/s", 64, 800, 2, 1.0, 64, 0, 40, 7.5,
           12800),
      // 4 channels x 14 northbound lanes x 4.0 Gb/s (12 x 333.33 MHz) = 28000 MB/s raw; the frame
      // carries 128 data bits in 168 (0.762 -> 21333 MB/s); the paper's 21504 = 21 x 1024 gives 0.768.
      make("fbdimm667", "FB-DIMM 667: 4 channels x 14 lanes x 4.0 Gb/s, frame efficiency 0.768", 1, 4000, 56,
           21504.0 / 28000.0, 64, 0, 80, 0, 21504),
  };
  return buses;
}

void validate(const BusSpec& b) {
  const std::string where = b.name.empty() ? std::string("(unnamed)") : "'" + b.name + "'";
  if (b.name.empty()) fail(where, "name", "must be a non-empty string");
  auto positive = [&](const char* field, double v, double max) {
    if (!std::isfinite(v) || v <= 0) fail(where, field, "must be a positive number (got " + std::to_string(v) + ")");
    if (v > max) {
      std::ostringstream s;
      s << "is too large (" << v << " > " << max << ")";
      fail(where, field, s.str());
    }
  };
  auto non_negative = [&](const char* field, double v, double max) {
    if (!std::isfinite(v) || v < 0) fail(where, field, "must be zero or positive (got " + std::to_string(v) + ")");
    if (v > max) {
      std::ostringstream s;
      s << "is too large (" << v << " > " << max << ")";
      fail(where, field, s.str());
    }
  };
  positive("width_bits", b.width_bits, kMaxWidthBits);
  positive("transfer_rate_mts", b.transfer_rate_mts, kMaxRateMts);
  positive("lanes", b.lanes, kMaxLanes);
  if (!std::isfinite(b.efficiency) || b.efficiency <= 0 || b.efficiency > 1)
    fail(where, "efficiency", "must be in (0, 1] (got " + std::to_string(b.efficiency) + ")");
  positive("payload_bytes", b.payload_bytes, kMaxPayload);
  non_negative("overhead_bytes", b.overhead_bytes, kMaxOverhead);
  non_negative("latency_ns", b.latency_ns, kMaxNs);
  non_negative("turnaround_ns", b.turnaround_ns, kMaxNs);
  non_negative("credits", b.credits, 1e6);
  if (b.raw_bytes_per_s() > kMaxRawBytesPerS) {
    std::ostringstream s;
    s << "give a raw rate of " << b.raw_bytes_per_s() << " B/s, more than the limit of " << kMaxRawBytesPerS;
    fail(where, "width_bits x transfer_rate_mts x lanes", s.str());
  }
}

namespace {
const std::set<std::string> kFields = {"name",         "description",    "base",       "width_bits",
                                       "transfer_rate_mts", "lanes",      "efficiency", "payload_bytes",
                                       "overhead_bytes", "latency_ns",     "turnaround_ns", "credits",
                                       "paper_mb_s"};

double get_number(const nlohmann::json& j, const std::string& where, const char* field) {
  const nlohmann::json& v = j.at(field);
  if (!v.is_number()) fail(where, field, std::string("must be a number (got ") + v.type_name() + ")");
  const double d = v.get<double>();
  if (!std::isfinite(d)) fail(where, field, "must be finite");
  return d;
}

uint64_t get_count(const nlohmann::json& j, const std::string& where, const char* field, uint64_t max) {
  const double d = get_number(j, where, field);
  if (d < 0) fail(where, field, "must be zero or positive (got " + j.at(field).dump() + ")");
  if (d != std::floor(d)) fail(where, field, "must be a whole number (got " + j.at(field).dump() + ")");
  if (d > double(max)) fail(where, field, "is too large (" + j.at(field).dump() + " > " + std::to_string(max) + ")");
  return uint64_t(d);
}
}  // namespace

BusSpec bus_from_json(const nlohmann::json& j, const std::string& where_in) {
  std::string where = where_in;
  if (!j.is_object()) throw Error("bus " + where + ": expected a JSON object, got " + j.type_name());
  for (auto it = j.begin(); it != j.end(); ++it)
    if (!kFields.count(it.key())) fail(where, it.key(), "is not a bus field (docs/bus.md lists them)");
  BusSpec b;
  bool based = false;
  if (j.contains("base")) {
    if (!j["base"].is_string()) fail(where, "base", "must be the name of a built-in bus");
    const std::string base = j["base"].get<std::string>();
    bool found = false;
    for (const BusSpec& s : builtin_buses())
      if (s.name == base) b = s, found = true;
    if (!found) fail(where, "base", "names no built-in bus ('" + base + "')");
    b.paper_mb_s = 0;
    based = true;
  }
  if (j.contains("name")) {
    if (!j["name"].is_string()) fail(where, "name", std::string("must be a string (got ") + j["name"].type_name() + ")");
    b.name = j["name"].get<std::string>();
    if (b.name.empty()) fail(where, "name", "must be a non-empty string");
    where += " ('" + b.name + "')";
  } else if (!based) {
    fail(where, "name", "is missing");
  }
  if (j.contains("description")) {
    if (!j["description"].is_string()) fail(where, "description", "must be a string");
    b.description = j["description"].get<std::string>();
  }
  for (const char* req : {"width_bits", "transfer_rate_mts"})
    if (!based && !j.contains(req)) fail(where, req, "is missing (or give \"base\": a built-in bus)");
  if (j.contains("width_bits")) b.width_bits = get_number(j, where, "width_bits");
  if (j.contains("transfer_rate_mts")) b.transfer_rate_mts = get_number(j, where, "transfer_rate_mts");
  if (j.contains("lanes")) {
    const double d = get_number(j, where, "lanes");
    if (d <= 0) fail(where, "lanes", "must be a positive whole number (got " + j["lanes"].dump() + ")");
    b.lanes = int(get_count(j, where, "lanes", kMaxLanes));
  }
  if (j.contains("efficiency")) b.efficiency = get_number(j, where, "efficiency");
  if (j.contains("payload_bytes")) {
    if (get_number(j, where, "payload_bytes") <= 0)
      fail(where, "payload_bytes", "must be a positive whole number (got " + j["payload_bytes"].dump() + ")");
    b.payload_bytes = uint32_t(get_count(j, where, "payload_bytes", kMaxPayload));
  }
  if (j.contains("overhead_bytes")) b.overhead_bytes = uint32_t(get_count(j, where, "overhead_bytes", kMaxOverhead));
  if (j.contains("latency_ns")) b.latency_ns = get_number(j, where, "latency_ns");
  if (j.contains("turnaround_ns")) b.turnaround_ns = get_number(j, where, "turnaround_ns");
  if (j.contains("credits")) b.credits = uint32_t(get_count(j, where, "credits", 1000000));
  if (j.contains("paper_mb_s")) b.paper_mb_s = get_number(j, where, "paper_mb_s");
  if (!std::isfinite(b.paper_mb_s) || b.paper_mb_s < 0) fail(where, "paper_mb_s", "must be zero or positive");
  validate(b);
  return b;
}

nlohmann::json to_json(const BusSpec& b) {
  nlohmann::json j;
  j["name"] = b.name;
  j["description"] = b.description;
  j["width_bits"] = b.width_bits;
  j["transfer_rate_mts"] = b.transfer_rate_mts;
  j["lanes"] = b.lanes;
  j["efficiency"] = b.efficiency;
  j["payload_bytes"] = b.payload_bytes;
  j["overhead_bytes"] = b.overhead_bytes;
  j["latency_ns"] = b.latency_ns;
  j["turnaround_ns"] = b.turnaround_ns;
  j["credits"] = b.credits;
  j["window_bursts"] = b.window();
  j["raw_mb_s"] = b.raw_bytes_per_s() / 1e6;
  j["effective_mb_s"] = b.effective_bytes_per_s() / 1e6;
  if (b.paper_mb_s > 0) j["paper_mb_s"] = b.paper_mb_s;
  return j;
}

BusSpec load_bus(const std::string& arg) {
  const bool is_file = arg.find('/') != std::string::npos ||
                       (arg.size() >= 5 && arg.compare(arg.size() - 5, 5, ".json") == 0);
  if (!is_file) {
    for (const BusSpec& b : builtin_buses())
      if (b.name == arg) return b;
    std::string names;
    for (const BusSpec& b : builtin_buses()) names += (names.empty() ? "" : ", ") + b.name;
    throw Error("unknown bus '" + arg + "' (built-ins: " + names + "; or give a FILE.json)");
  }
  std::ifstream in(arg);
  if (!in) throw Error("cannot open bus file '" + arg + "'");
  nlohmann::json j;
  try {
    in >> j;
  } catch (const nlohmann::json::exception& e) {
    throw Error("bus file '" + arg + "' is not valid JSON: " + e.what());
  }
  return bus_from_json(j, "file '" + arg + "'");
}

}  // namespace ptp::bus

// The processor as a TLM-2.0 target (models/ip/processor_ip.hpp, docs/hw.md "The register map"):
// reset values, read-only registers refused through the response status, the access rules, a
// refused START, and one frame through the map and the interrupt equal to the fast model's.
// The expectations are the documented map, written out here independently of the model.
#include <catch2/catch.hpp>

#include <map>
#include <string>

#include "test_util.hpp"

#ifndef PTP_CYCLE_TB
#define PTP_CYCLE_TB "ptp_cycle_tb"
#endif

using nlohmann::json;

namespace {
const json& ip_report() {
  static const ptp::test::Run r = ptp::test::run(std::string("'") + PTP_CYCLE_TB + "' ip --width 64 --height 48");
  INFO(r.out.substr(0, 3000));
  REQUIRE(r.rc == 0);
  REQUIRE(r.j.is_object());
  return r.j;
}
}  // namespace

TEST_CASE("register map: reset values and read-only registers", "[ip]") {
  const json& j = ip_report();
  REQUIRE(j["finished"].get<bool>());
  const json& regs = j["registers"];
  // offset -> reset value, for every mapped register (docs/hw.md); RO ones refuse writes
  const std::map<uint32_t, uint32_t> reset = {
      {0x000, 0x50545031}, {0x004, 0x00000100}, {0x008, 1u | 4u << 8}, {0x00C, 1u << 20}, {0x010, 0}, {0x014, 0},
      {0x018, 0},          {0x01C, 0},          {0x020, 0},            {0x024, 0},         {0x028, 0}, {0x02C, 0},
      {0x030, 0},          {0x034, 0},          {0x038, 16u | 6u << 8 | 4u << 12 | 0x8642u << 16}, {0x03C, 0},        {0x040, 0}, {0x044, 0},
      {0x048, 1},          {0x04C, 0}};
  const std::map<uint32_t, bool> read_only = {{0x000, true}, {0x004, true}, {0x008, true}, {0x00C, true},
                                              {0x014, true}, {0x020, true}, {0x0B0, true}, {0x0B4, true},
                                              {0x0B8, true}, {0x0BC, true}, {0x0C0, true}};
  for (uint32_t off = 0; off < 0x0C4; off += 4) {
    const json& r = regs[std::to_string(off)];
    INFO("offset 0x" << std::hex << off);
    CHECK(r["read"] == "TLM_OK_RESPONSE");
    const auto it = reset.find(off);
    // every frame register beyond L_NEAR (H, N_Z, N_Y, F) and the RO counters reset to 0
    CHECK(r["value"].get<uint32_t>() == (it != reset.end() ? it->second : 0u));
    CHECK(r["write"] == (read_only.count(off) ? "TLM_COMMAND_ERROR_RESPONSE" : "TLM_OK_RESPONSE"));
  }
  for (uint32_t off : {0x0C4u, 0x0C8u}) {  // past the last register
    INFO("offset 0x" << std::hex << off);
    CHECK(regs[std::to_string(off)]["read"] == "TLM_ADDRESS_ERROR_RESPONSE");
    CHECK(regs[std::to_string(off)]["write"] == "TLM_ADDRESS_ERROR_RESPONSE");
  }
}

TEST_CASE("register map: access rules and windows", "[ip]") {
  const json& r = ip_report()["rules"];
  CHECK(r["read_8_bytes"] == "TLM_BURST_ERROR_RESPONSE");
  CHECK(r["read_unaligned"] == "TLM_ADDRESS_ERROR_RESPONSE");
  CHECK(r["read_byte_enable"] == "TLM_BYTE_ENABLE_ERROR_RESPONSE");
  CHECK(r["read_unmapped_page"] == "TLM_ADDRESS_ERROR_RESPONSE");
  CHECK(r["read_between_windows"] == "TLM_ADDRESS_ERROR_RESPONSE");
  CHECK(r["read_stream_window"] == "TLM_COMMAND_ERROR_RESPONSE");
  CHECK(r["write_stream_window_idle"] == "TLM_GENERIC_ERROR_RESPONSE");
  CHECK(r["write_fb_window"] == "TLM_COMMAND_ERROR_RESPONSE");
  CHECK(r["read_fb_window_no_frame"] == "TLM_ADDRESS_ERROR_RESPONSE");
  CHECK(r["h_y_lo"].get<uint32_t>() == 0x89abcdefu);
  CHECK(r["h_y_hi"].get<uint32_t>() == 0x01234567u);
  CHECK(r["ctrl_readback"].get<uint32_t>() == (0x8u | 0x2u));  // COVERAGE_EXACT | CLEAR_FIRST; other bits read 0
}

TEST_CASE("register map: a START the hardware cannot run is refused and reported", "[ip]") {
  const json& j = ip_report();
  const json& b = j["bad_start"];
  CHECK(b["start"] == "TLM_GENERIC_ERROR_RESPONSE");
  CHECK(b["status"].get<uint32_t>() == 4u);  // ERROR, not BUSY
  CHECK(b["error_code"].get<uint32_t>() == 1u);
  CHECK(b["passes"].get<uint32_t>() == 0u);
  CHECK(j["reports"]["config_errors"].get<int>() == 1);  // SC_REPORT_ERROR under /ptp/ip/config
  CHECK(j["reports"]["access_warnings"].get<int>() >= 11 + 9);  // the refused writes and rules above
}

TEST_CASE("register map: a frame through the map and the interrupt", "[ip]") {
  const json& f = ip_report()["frame"];
  CHECK_FALSE(f["irq_before"].get<bool>());
  CHECK(f["start"] == "TLM_OK_RESPONSE");
  CHECK(f["status_running"].get<uint32_t>() == 1u);  // BUSY
  CHECK(f["start_while_busy"] == "TLM_GENERIC_ERROR_RESPONSE");
  CHECK(f["error_code_busy"].get<uint32_t>() == 2u);
  CHECK(f["passes"].get<uint32_t>() == 1u);  // 64 x 48 fits the RAM
  CHECK(f["stream_write"] == "TLM_OK_RESPONSE");
  CHECK(f["irq_at_done"].get<bool>());
  CHECK(f["status_done"].get<uint32_t>() == 2u);  // DONE
  CHECK(f["irq_status"].get<uint32_t>() == 1u);
  CHECK(f["fb_read"] == "TLM_OK_RESPONSE");
  CHECK(f["fb_read_past_end"] == "TLM_ADDRESS_ERROR_RESPONSE");
  CHECK(f["fb_identical"].get<bool>());  // the fast model's frame buffer, sample for sample
  CHECK(f["fast_hits"].get<int>() > 100);
  CHECK(f["stream_bytes"] == f["packet_bytes"]);
  CHECK(f["cycles"].get<uint64_t>() > 1000);
  CHECK_FALSE(f["irq_after_clear"].get<bool>());
  CHECK(f["irq_status_after_clear"].get<uint32_t>() == 0u);
}

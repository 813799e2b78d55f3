// The processor's register map through its TLM-2.0 socket (models/ip/processor_ip.hpp): a host
// thread reads every register after construction, writes each back, tries the access rules and
// the windows, starts a frame the hardware cannot run, then renders one frame through the map
// and the interrupt. Reports what it observed (values and response statuses); the expectations
// are in tests/test_ip.cpp.
#include <cstring>

#include <systemc>
#include <tlm>
#include <tlm_utils/simple_initiator_socket.h>

#include "models/ip/processor_ip.hpp"
#include "models/util/sc_run.hpp"
#include "tb/cycle/cycle_tb.hpp"

namespace ptp::cycle_tb {

namespace {
using nlohmann::json;

struct Host : sc_core::sc_module {
  tlm_utils::simple_initiator_socket<Host> isock;
  sc_core::sc_in<bool> irq;
  IpFrame frame;
  json out;
  bool finished = false;
  SC_HAS_PROCESS(Host);
  explicit Host(sc_core::sc_module_name n) : sc_core::sc_module(n), isock("isock"), irq("irq") { SC_THREAD(run); }

  std::string access(tlm::tlm_command cmd, uint64_t addr, uint8_t* data, unsigned n, bool byte_enable = false) {
    tlm::tlm_generic_payload t;
    uint8_t be[8] = {0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff};
    t.set_command(cmd);
    t.set_address(addr);
    t.set_data_ptr(data);
    t.set_data_length(n);
    t.set_streaming_width(n);
    if (byte_enable) {
      t.set_byte_enable_ptr(be);
      t.set_byte_enable_length(n);
    }
    t.set_response_status(tlm::TLM_INCOMPLETE_RESPONSE);
    sc_core::sc_time d = sc_core::SC_ZERO_TIME;
    isock->b_transport(t, d);
    wait(d);
    return t.get_response_string();
  }
  std::string write32(uint64_t a, uint32_t v) { return access(tlm::TLM_WRITE_COMMAND, a, reinterpret_cast<uint8_t*>(&v), 4); }
  uint32_t read32(uint64_t a, std::string* status = nullptr) {
    uint32_t v = 0xdeadbeef;
    const std::string s = access(tlm::TLM_READ_COMMAND, a, reinterpret_cast<uint8_t*>(&v), 4);
    if (status) *status = s;
    return v;
  }

  void run() {
    namespace reg = ip::reg;
    // 1. every word of the register page up to END + 8: value and status after construction,
    //    then the status of writing the same value back
    json regs = json::object();
    for (uint32_t off = 0; off < reg::END + 8; off += 4) {
      std::string rs;
      const uint32_t v = read32(off, &rs);
      const std::string ws = write32(off, v);
      regs[std::to_string(off)] = {{"value", v}, {"read", rs}, {"write", ws}};
    }
    out["registers"] = regs;
    // 2. the access rules
    uint8_t buf[16] = {};
    json rules;
    rules["read_8_bytes"] = access(tlm::TLM_READ_COMMAND, reg::CTRL, buf, 8);
    rules["read_unaligned"] = access(tlm::TLM_READ_COMMAND, reg::CTRL + 2, buf, 4);
    rules["read_byte_enable"] = access(tlm::TLM_READ_COMMAND, reg::CTRL, buf, 4, true);
    rules["read_unmapped_page"] = access(tlm::TLM_READ_COMMAND, 0x800, buf, 4);
    rules["read_between_windows"] = access(tlm::TLM_READ_COMMAND, 0x100000, buf, 4);
    rules["read_stream_window"] = access(tlm::TLM_READ_COMMAND, ip::STREAM_BASE, buf, 16);
    rules["write_stream_window_idle"] = access(tlm::TLM_WRITE_COMMAND, ip::STREAM_BASE, buf, 16);
    rules["write_fb_window"] = access(tlm::TLM_WRITE_COMMAND, ip::FB_BASE, buf, 8);
    rules["read_fb_window_no_frame"] = access(tlm::TLM_READ_COMMAND, ip::FB_BASE, buf, 8);
    // a 64-bit register written in halves reads back in halves
    write32(reg::H + 8, 0x89abcdefu);
    write32(reg::H + 12, 0x01234567u);
    rules["h_y_lo"] = read32(reg::H + 8);
    rules["h_y_hi"] = read32(reg::H + 12);
    write32(reg::CTRL, ip::ctrl::COVERAGE_EXACT | ip::ctrl::CLEAR_FIRST | 0xfff0u);
    rules["ctrl_readback"] = read32(reg::CTRL);
    write32(reg::CTRL, 0);
    out["rules"] = rules;
    // 3. a START the hardware cannot run (an odd frame width)
    json bad;
    write32(reg::FRAME_WS, 3);
    write32(reg::FRAME_HS, 4);
    bad["start"] = write32(reg::CTRL, ip::ctrl::START);
    bad["status"] = read32(reg::STATUS);
    bad["error_code"] = read32(reg::ERROR_CODE);
    bad["passes"] = read32(reg::PASSES);
    out["bad_start"] = bad;
    // 4. a frame through the map
    json f;
    for (const auto& w : ip::frame_register_writes(frame.regs, frame.fmt)) write32(w.first, w.second);
    write32(reg::IRQ_ENABLE, 1);
    f["irq_before"] = irq.read();
    f["start"] = write32(reg::CTRL, ip::ctrl::START);
    f["status_running"] = read32(reg::STATUS);
    f["start_while_busy"] = write32(reg::CTRL, ip::ctrl::START);
    f["error_code_busy"] = read32(reg::ERROR_CODE);
    const uint32_t passes = read32(reg::PASSES);
    f["passes"] = passes;
    for (uint32_t p = 0; p < passes; ++p)
      for (std::size_t off = 0; off < frame.packets.size(); off += 4096) {
        const unsigned n = unsigned(std::min<std::size_t>(4096, frame.packets.size() - off));
        f["stream_write"] = access(tlm::TLM_WRITE_COMMAND, ip::STREAM_BASE + 0x100, &frame.packets[off], n);
      }
    if (!irq.read()) wait(irq.posedge_event());
    f["irq_at_done"] = irq.read();
    f["status_done"] = read32(reg::STATUS);
    f["irq_status"] = read32(reg::IRQ_STATUS);
    std::vector<uint64_t> fb(frame.samples);
    f["fb_read"] = access(tlm::TLM_READ_COMMAND, ip::FB_BASE, reinterpret_cast<uint8_t*>(fb.data()), unsigned(fb.size() * 8));
    f["fb_read_past_end"] = access(tlm::TLM_READ_COMMAND, ip::FB_BASE + fb.size() * 8 - 4, buf, 8);
    f["fb_identical"] = fb == frame.expected;
    f["stream_bytes"] = uint64_t(read32(reg::STREAM_BYTES)) | uint64_t(read32(reg::STREAM_BYTES + 4)) << 32;
    f["packet_bytes"] = frame.packets.size() * passes;
    f["cycles"] = uint64_t(read32(reg::CYCLES)) | uint64_t(read32(reg::CYCLES + 4)) << 32;
    write32(reg::IRQ_STATUS, 1);
    wait(sc_core::SC_ZERO_TIME);
    wait(sc_core::SC_ZERO_TIME);
    f["irq_after_clear"] = irq.read();
    f["irq_status_after_clear"] = read32(reg::IRQ_STATUS);
    out["frame"] = f;
    finished = true;
  }
};
}  // namespace

json ip_tb(const IpFrame& frame) {
  // The refused accesses are warnings (counted, not shown); the bad START's error is demoted to
  // a display, so the response status and STATUS.ERROR are what the host sees.
  sc_core::sc_report_handler::set_actions("/ptp/ip/access", sc_core::SC_DO_NOTHING);
  sc_core::sc_report_handler::set_actions("/ptp/ip/config", sc_core::SC_DISPLAY);
  Host host("host");
  ip::Processor proc("ptp");
  sc_core::sc_signal<bool> irq("irq");
  host.isock.bind(proc.tsock);
  proc.irq(irq);
  host.irq(irq);
  host.frame = frame;
  sc_run();
  json j = host.out;
  j["finished"] = host.finished;
  j["reports"] = {{"access_warnings", sc_core::sc_report_handler::get_count("/ptp/ip/access")},
                  {"config_errors", sc_core::sc_report_handler::get_count("/ptp/ip/config")}};
  return j;
}

}  // namespace ptp::cycle_tb

#include "models/ip/processor_ip.hpp"

#include <cstdio>
#include <cstring>

#include "models/cycle/core.hpp"
#include "models/rtl/rtl_blocks.hpp"

namespace ptp::ip {

namespace {
using tlm::tlm_generic_payload;
using tlm::tlm_response_status;

// Message types under /ptp (a platform sets their actions with sc_report_handler).
const char* const MSG_ACCESS = "/ptp/ip/access";  // a refused access (warning)
const char* const MSG_CONFIG = "/ptp/ip/config";  // a frame the hardware cannot run (error)

std::unique_ptr<cycle::CoreBase> make_core(const Config& c) {
  if (c.units < 1 || c.units > hw::MAX_UNITS)
    throw Error("ptp::ip::Processor: units must be 1.." + std::to_string(hw::MAX_UNITS) + " (got " +
                std::to_string(c.units) + ")");
  if (!(c.clock_mhz > 0.0) || c.clock_mhz > 1e5) throw Error("ptp::ip::Processor: clock_mhz must be in (0, 100000]");
  if (c.rtl) {
    rtl::check_config(c.lanes, c.units);
    return std::make_unique<cycle::Core<1, rtl::Blocks>>(c.units, c.clock_mhz);
  }
  switch (c.lanes) {
    case 1: return std::make_unique<cycle::Core<1>>(c.units, c.clock_mhz);
    case 2: return std::make_unique<cycle::Core<2>>(c.units, c.clock_mhz);
    case 4: return std::make_unique<cycle::Core<4>>(c.units, c.clock_mhz);
    case 8: return std::make_unique<cycle::Core<8>>(c.units, c.clock_mhz);
    case 16: return std::make_unique<cycle::Core<16>>(c.units, c.clock_mhz);
    default: throw Error("--lanes must be 1, 2, 4, 8 or 16 (got " + std::to_string(c.lanes) + ")");
  }
}

uint32_t lo(int64_t v) { return uint32_t(uint64_t(v)); }
uint32_t hi(int64_t v) { return uint32_t(uint64_t(v) >> 32); }
void set_half(int64_t& r, bool high, uint32_t v) {
  uint64_t u = uint64_t(r);
  u = high ? (u & 0xffffffffull) | (uint64_t(v) << 32) : (u & ~0xffffffffull) | v;
  r = int64_t(u);
}
std::string hex(uint64_t a) {
  char b[32];
  std::snprintf(b, sizeof b, "0x%llx", static_cast<unsigned long long>(a));
  return b;
}
}  // namespace

uint32_t stream_fmt_word(const dp::StreamFormat& fmt) {
  uint32_t v = uint32_t(fmt.n_v & 0xff) | uint32_t(fmt.n_off & 0xf) << 8 | uint32_t(fmt.reuse_code & 0x7) << 12;
  for (int k = 0; k < dp::RES_CLASSES; ++k) v |= uint32_t(fmt.res_w[k] & 0xf) << (16 + 4 * k);
  return v;
}

std::vector<std::pair<uint32_t, uint32_t>> frame_register_writes(const dp::FrameRegs& g, const dp::StreamFormat& fmt) {
  std::vector<std::pair<uint32_t, uint32_t>> w;
  w.push_back({reg::FRAME_WS, uint32_t(2 * g.half_w)});
  w.push_back({reg::FRAME_HS, uint32_t(2 * g.half_h)});
  w.push_back({reg::T_SHIFT, uint32_t(g.t_shift)});
  w.push_back({reg::K_MAX, uint32_t(g.k_max)});
  w.push_back({reg::STREAM_FMT, stream_fmt_word(fmt)});
  for (int q = 0; q < 3; ++q) w.push_back({reg::STREAM_BASE + 4 * uint32_t(q), uint32_t(fmt.base[q])});
  auto wide = [&](uint32_t off, int64_t v) {
    w.push_back({off, lo(v)});
    w.push_back({off + 4, hi(v)});
  };
  wide(reg::L_NEAR, g.l_near);
  for (int q = 0; q < 3; ++q) {
    wide(reg::H + 8 * uint32_t(q), g.h[q]);
    wide(reg::N_Z + 8 * uint32_t(q), g.n_z[q]);
    wide(reg::N_Y + 8 * uint32_t(q), g.n_y[q]);
    wide(reg::F + 8 * uint32_t(q), g.f[q]);
  }
  return w;
}

std::vector<uint8_t> stream_packets(const dp::StreamView& stream) {
  return cycle::packet_bytes(cycle::make_packets(stream), 1);
}

Processor::Processor(sc_core::sc_module_name n, const Config& cfg)
    : sc_core::sc_module(n), tsock("tsock"), irq("irq"), cfg_(cfg), core_(make_core(cfg)) {
  tsock.register_b_transport(this, &Processor::b_transport);
  tsock.register_transport_dbg(this, &Processor::transport_dbg);
  SC_METHOD(release);
  sensitive << release_ev_;
  dont_initialize();
  SC_METHOD(drive_irq);
  sensitive << irq_ev_;
  dont_initialize();
  SC_METHOD(watch);
  sensitive << core_->readback().progress_event();
  dont_initialize();
}

Processor::~Processor() = default;

// ---- decoding -----------------------------------------------------------------------------------
void Processor::b_transport(tlm_generic_payload& t, sc_core::sc_time& delay) {
  const uint64_t a = t.get_address();
  tlm_response_status r;
  if (t.get_byte_enable_ptr()) {
    r = tlm::TLM_BYTE_ENABLE_ERROR_RESPONSE;
  } else if (t.get_streaming_width() < t.get_data_length()) {
    r = tlm::TLM_BURST_ERROR_RESPONSE;
  } else if (a < REG_SIZE) {
    r = reg_access(t);
  } else if (a >= STREAM_BASE && a < STREAM_BASE + STREAM_SIZE) {
    if (!t.is_write()) {
      r = tlm::TLM_COMMAND_ERROR_RESPONSE;
      SC_REPORT_WARNING(MSG_ACCESS, ("the stream window is write-only (read at " + hex(a) + ")").c_str());
    } else {
      // The bytes enter the port at the access's time; the write returns once the port has
      // taken them (back-pressure), so the caller's time has moved on.
      if (delay > sc_core::SC_ZERO_TIME) {
        sc_core::wait(delay);
        delay = sc_core::SC_ZERO_TIME;
      }
      r = stream_write(t);
    }
  } else if (a >= FB_BASE && a < FB_BASE + FB_SIZE) {
    if (!t.is_read()) {
      r = tlm::TLM_COMMAND_ERROR_RESPONSE;
      SC_REPORT_WARNING(MSG_ACCESS, ("the frame-buffer window is read-only (write at " + hex(a) + ")").c_str());
    } else {
      if (delay > sc_core::SC_ZERO_TIME) {
        sc_core::wait(delay);
        delay = sc_core::SC_ZERO_TIME;
      }
      r = fb_read(t, true);
    }
  } else {
    r = tlm::TLM_ADDRESS_ERROR_RESPONSE;
    SC_REPORT_WARNING(MSG_ACCESS, ("no register or window at " + hex(a)).c_str());
  }
  t.set_response_status(r);
}

unsigned int Processor::transport_dbg(tlm_generic_payload& t) {
  const uint64_t a = t.get_address();
  if (!t.is_read()) return 0;
  if (a < REG_SIZE) {
    unsigned n = 0;
    for (; n + 4 <= t.get_data_length() && a + n < reg::END; n += 4) {
      const uint32_t v = reg_read(uint32_t(a + n));
      std::memcpy(t.get_data_ptr() + n, &v, 4);
    }
    return n;
  }
  if (a >= FB_BASE && a < FB_BASE + FB_SIZE) return fb_read(t, false) == tlm::TLM_OK_RESPONSE ? t.get_data_length() : 0;
  return 0;
}

// ---- registers ----------------------------------------------------------------------------------
uint32_t Processor::reg_read(uint32_t off) const {
  auto wide = [&](uint32_t base, const int64_t* v, uint32_t& out) {
    if (off < base || off >= base + 24) return false;
    const uint32_t k = (off - base) / 8;
    out = (off - base) % 8 ? hi(v[k]) : lo(v[k]);
    return true;
  };
  uint32_t v = 0;
  if (wide(reg::H, regs_.h, v) || wide(reg::N_Z, regs_.n_z, v) || wide(reg::N_Y, regs_.n_y, v) || wide(reg::F, regs_.f, v))
    return v;
  switch (off) {
    case reg::ID: return ID_VALUE;
    case reg::VERSION: return uint32_t(PTP_VERSION_MAJOR) << 16 | uint32_t(PTP_VERSION_MINOR) << 8 | uint32_t(PTP_VERSION_PATCH);
    case reg::CAPS: return uint32_t(cfg_.units) | uint32_t(cfg_.lanes) << 8;
    case reg::FB_CAPACITY: return hw::FB_CAPACITY_SAMPLES;
    case reg::CTRL: return ctrl_ & ~ctrl::START;
    case reg::STATUS: return status_;
    case reg::IRQ_STATUS: return irq_status_;
    case reg::IRQ_ENABLE: return irq_enable_;
    case reg::PASSES: {
      hw::FrameCfg c;
      return setup_problem(c).empty() ? c.passes : 0;  // 0: no frame of this set-up can run
    }
    case reg::TILE_SAMPLES: return tile_samples_;
    case reg::FRAME_WS: return ws_;
    case reg::FRAME_HS: return hs_;
    case reg::T_SHIFT: return uint32_t(regs_.t_shift);
    case reg::K_MAX: return uint32_t(regs_.k_max);
    case reg::STREAM_FMT: return stream_fmt_word(fmt_);
    case reg::STREAM_BASE: return uint32_t(fmt_.base[0]);
    case reg::STREAM_BASE + 4: return uint32_t(fmt_.base[1]);
    case reg::STREAM_BASE + 8: return uint32_t(fmt_.base[2]);
    case reg::L_NEAR: return lo(regs_.l_near);
    case reg::L_NEAR + 4: return hi(regs_.l_near);
    case reg::CYCLES: return lo(int64_t(cycles_));
    case reg::CYCLES + 4: return hi(int64_t(cycles_));
    case reg::STREAM_BYTES: return lo(int64_t(stream_bytes_));
    case reg::STREAM_BYTES + 4: return hi(int64_t(stream_bytes_));
    case reg::ERROR_CODE: return error_code_;
    default: return 0;
  }
}

namespace {
bool mapped(uint32_t off) { return off < reg::END; }  // (the registers are contiguous)
bool read_only(uint32_t off) {
  switch (off) {
    case reg::ID: case reg::VERSION: case reg::CAPS: case reg::FB_CAPACITY: case reg::STATUS: case reg::PASSES:
    case reg::CYCLES: case reg::CYCLES + 4: case reg::STREAM_BYTES: case reg::STREAM_BYTES + 4: case reg::ERROR_CODE:
      return true;
    default: return false;
  }
}
const char* reg_name(uint32_t off) {
  switch (off) {
    case reg::ID: return "ID";
    case reg::VERSION: return "VERSION";
    case reg::CAPS: return "CAPS";
    case reg::FB_CAPACITY: return "FB_CAPACITY";
    case reg::STATUS: return "STATUS";
    case reg::PASSES: return "PASSES";
    case reg::CYCLES: case reg::CYCLES + 4: return "CYCLES";
    case reg::STREAM_BYTES: case reg::STREAM_BYTES + 4: return "STREAM_BYTES";
    case reg::ERROR_CODE: return "ERROR_CODE";
    default: return "register";
  }
}
}  // namespace

tlm_response_status Processor::reg_access(tlm_generic_payload& t) {
  const uint64_t a = t.get_address();
  if (t.get_data_length() != 4) {
    SC_REPORT_WARNING(MSG_ACCESS, ("registers take 4-byte accesses (" + std::to_string(t.get_data_length()) +
                                   " bytes at " + hex(a) + ")").c_str());
    return tlm::TLM_BURST_ERROR_RESPONSE;
  }
  if (a % 4 || !mapped(uint32_t(a))) {
    SC_REPORT_WARNING(MSG_ACCESS, ("no register at " + hex(a)).c_str());
    return tlm::TLM_ADDRESS_ERROR_RESPONSE;
  }
  const uint32_t off = uint32_t(a);
  if (t.is_read()) {
    const uint32_t v = reg_read(off);
    std::memcpy(t.get_data_ptr(), &v, 4);
    return tlm::TLM_OK_RESPONSE;
  }
  if (!t.is_write()) return tlm::TLM_COMMAND_ERROR_RESPONSE;
  if (read_only(off)) {
    SC_REPORT_WARNING(MSG_ACCESS, (std::string("write to the read-only register ") + reg_name(off) + " at " + hex(a)).c_str());
    return tlm::TLM_COMMAND_ERROR_RESPONSE;
  }
  uint32_t v;
  std::memcpy(&v, t.get_data_ptr(), 4);
  return reg_write(off, v);
}

tlm_response_status Processor::reg_write(uint32_t off, uint32_t v) {
  auto wide = [&](uint32_t base, int64_t* r) {
    if (off < base || off >= base + 24) return false;
    set_half(r[(off - base) / 8], (off - base) % 8 != 0, v);
    return true;
  };
  if (wide(reg::H, regs_.h) || wide(reg::N_Z, regs_.n_z) || wide(reg::N_Y, regs_.n_y) || wide(reg::F, regs_.f))
    return tlm::TLM_OK_RESPONSE;
  switch (off) {
    case reg::CTRL:
      ctrl_ = v & ctrl::WRITABLE & ~ctrl::START;
      if (v & ctrl::START) return start();
      return tlm::TLM_OK_RESPONSE;
    case reg::IRQ_STATUS: irq_status_ &= ~v; break;
    case reg::IRQ_ENABLE: irq_enable_ = v & 1u; break;
    case reg::TILE_SAMPLES: tile_samples_ = v; break;
    case reg::FRAME_WS: ws_ = v; break;
    case reg::FRAME_HS: hs_ = v; break;
    case reg::T_SHIFT: regs_.t_shift = int32_t(v); break;
    case reg::K_MAX: regs_.k_max = int32_t(v); break;
    case reg::STREAM_FMT:
      fmt_.n_v = int(v & 0xff);
      fmt_.n_off = int((v >> 8) & 0xf);
      fmt_.reuse_code = int((v >> 12) & 0x7);
      for (int k = 0; k < dp::RES_CLASSES; ++k) fmt_.res_w[k] = int((v >> (16 + 4 * k)) & 0xf);
      break;
    case reg::STREAM_BASE: fmt_.base[0] = int32_t(v); break;
    case reg::STREAM_BASE + 4: fmt_.base[1] = int32_t(v); break;
    case reg::STREAM_BASE + 8: fmt_.base[2] = int32_t(v); break;
    case reg::L_NEAR: set_half(regs_.l_near, false, v); break;
    case reg::L_NEAR + 4: set_half(regs_.l_near, true, v); break;
    default: break;
  }
  update_irq();
  return tlm::TLM_OK_RESPONSE;
}

// Register writes come from the initiators' processes; the interrupt line has one driver, this
// method, woken whenever IRQ_STATUS or IRQ_ENABLE may have changed.
void Processor::update_irq() { irq_ev_.notify(sc_core::SC_ZERO_TIME); }
void Processor::drive_irq() {
  const bool on = (irq_status_ & irq_enable_) != 0;
  if (on != irq_q_) {
    irq.write(on);
    irq_q_ = on;
  }
}

// ---- a frame ------------------------------------------------------------------------------------
// Why the registers as written are no frame the hardware can run (empty: they are, and c is it).
std::string Processor::setup_problem(hw::FrameCfg& c) const {
  if (ws_ % 2 || hs_ % 2 || ws_ == 0 || hs_ == 0 || ws_ > (1u << 30) || hs_ > (1u << 30))
    return "FRAME_WS and FRAME_HS must be even and positive (" + std::to_string(ws_) + " x " + std::to_string(hs_) + ")";
  if (regs_.k_max < 0 || regs_.k_max > dp::K_MAX_LIMIT)
    return "K_MAX must lie in 0.." + std::to_string(dp::K_MAX_LIMIT) + " (got " + std::to_string(regs_.k_max) + ")";
  if (regs_.l_near <= 0) return "L_NEAR must be positive";
  if (fmt_.n_v < 1 || fmt_.n_v > dp::N_V_MAX || fmt_.n_off < dp::N_OFF_MIN || fmt_.n_off > dp::N_OFF_MAX)
    return "STREAM_FMT: n_v must lie in 1.." + std::to_string(dp::N_V_MAX) + " and n_off in " +
           std::to_string(dp::N_OFF_MIN) + ".." + std::to_string(dp::N_OFF_MAX);
  if (!dp::residual_widths_valid(fmt_))
    return "STREAM_FMT: the four residual widths [31:16] must lie in 1.." + std::to_string(dp::N_RES_MAX) +
           " and the reuse code word [14:12] in 0.." + std::to_string(dp::CODE_WORDS - 1);
  dp::FrameRegs g = regs_;
  g.half_w = int32_t(ws_ / 2);
  g.half_h = int32_t(hs_ / 2);
  g.coverage_exact = (ctrl_ & ctrl::COVERAGE_EXACT) ? 1 : 0;
  try {
    c = cycle::frame_cfg(g, fmt_, tile_samples_, ctrl_ & ctrl::CLEAR_FIRST, ctrl_ & ctrl::READ_ALL);
  } catch (const Error& e) {
    return e.what();
  }
  return {};
}

tlm_response_status Processor::start() {
  if (status_ & status::BUSY) {
    error_code_ = error::BUSY;
    SC_REPORT_WARNING(MSG_ACCESS, "CTRL.START while a frame is running (refused)");
    return tlm::TLM_GENERIC_ERROR_RESPONSE;
  }
  hw::FrameCfg c;
  const std::string why = setup_problem(c);
  if (!why.empty()) {
    status_ = status::ERROR;
    error_code_ = error::CONFIG;
    SC_REPORT_ERROR(MSG_CONFIG, why.c_str());  // (a platform may demote it: then the response says it)
    return tlm::TLM_GENERIC_ERROR_RESPONSE;
  }
  cycle::CoreBase& k = *core_;
  fb_.width = int(ws_);
  fb_.height = int(hs_);
  fb_.S = 1;
  fb_.t_shift = regs_.t_shift;
  fb_.key.assign(c.total_samples, dp::FB_EMPTY);
  k.input().feed_bus();
  k.sleep_when_idle(!keep_clock_);
  k.readback().arm(&fb_);
  k.readback().pause_at_done = false;
  k.readback().stop_clock = keep_clock_ ? nullptr : &k.clock();
  k.config().write(c);
  k.reset().write(true);
  k.clock().start();
  release_ev_.notify(k.clock().period() * 3.0);  // a few clocks in reset
  status_ = status::BUSY;
  error_code_ = error::NONE;
  passes_ = c.passes;
  stream_bytes_ = 0;
  cycles_ = 0;
  t_start_ = sc_core::sc_time_stamp();
  return tlm::TLM_OK_RESPONSE;
}

void Processor::release() { core_->reset().write(false); }

void Processor::watch() {
  cycle::ReadbackSink& s = core_->readback();
  if (!(status_ & status::BUSY) || !s.done) return;
  cycles_ = uint64_t((s.t_done - s.t_release) / core_->clock().period() + 0.5);
  status_ = status::DONE;
  irq_status_ |= 1u;
  update_irq();
  done_ev_.notify(sc_core::SC_ZERO_TIME);
}

tlm_response_status Processor::stream_write(tlm_generic_payload& t) {
  if (!(status_ & status::BUSY)) {
    SC_REPORT_WARNING(MSG_ACCESS, "stream window written while no frame runs (CTRL.START first)");
    return tlm::TLM_GENERIC_ERROR_RESPONSE;
  }
  cycle::InputPort& p = core_->input();
  p.push(t.get_data_ptr(), t.get_data_length());
  stream_bytes_ += t.get_data_length();
  while (!p.drained()) sc_core::wait(p.drained_event());
  return tlm::TLM_OK_RESPONSE;
}

tlm_response_status Processor::fb_read(tlm_generic_payload& t, bool wait_rows) {
  const uint64_t off = t.get_address() - FB_BASE, n = t.get_data_length();
  if (off + n > uint64_t(fb_.key.size()) * 8) {
    if (wait_rows)
      SC_REPORT_WARNING(MSG_ACCESS, ("frame-buffer read past the frame (" + std::to_string(fb_.key.size()) +
                                     " samples) at " + hex(t.get_address())).c_str());
    return tlm::TLM_ADDRESS_ERROR_RESPONSE;
  }
  if (n == 0) return tlm::TLM_OK_RESPONSE;
  cycle::ReadbackSink& s = core_->readback();
  if (wait_rows && (status_ & status::BUSY)) {  // the rows it covers must be back from the RAM
    const uint64_t need_rows = (off + n - 1) / 8 / uint64_t(fb_.ws()) + 1;
    while (!s.done && s.rows_done < need_rows) sc_core::wait(s.progress_event());
  }
  uint8_t* dst = t.get_data_ptr();
  for (uint64_t i = 0; i < n; ++i) {
    const uint64_t a = off + i;
    dst[i] = uint8_t(fb_.key[a / 8] >> (8 * (a % 8)));
  }
  return tlm::TLM_OK_RESPONSE;
}

}  // namespace ptp::ip

#pragma once
// The special processor as SystemC IP: a TLM-2.0 target with a memory-mapped register file, a
// stream window and a frame-buffer window, and an interrupt at frame done (docs/hw.md "The
// register map"). Behind the map are the synthesizable modules of hw/modules clocked by the
// processor's own gated clock (it runs only while a frame is in flight, so a platform's
// sc_start() returns once everything is done).
//
// A frame, as the host drives it:
//   1. write the frame registers (FrameRegs, frame size, stream format; frame_register_writes()
//      lists them), optionally IRQ_ENABLE and the CTRL options, then CTRL.START;
//   2. write the stream's packets (stream_packets()) into the stream window, PASSES times
//      (a frame larger than the on-chip RAM is rendered in bands, the stream replayed per band);
//      a write returns when the processor has taken its bytes (back-pressure);
//   3. wait for the interrupt (or poll STATUS.DONE), read the frame buffer back from its window
//      (8 bytes per sample, little-endian: t << 32 | normal code), clear IRQ_STATUS.
// A bad access is answered through the response status (TLM_ADDRESS_ERROR_RESPONSE,
// TLM_COMMAND_ERROR_RESPONSE, TLM_BURST_ERROR_RESPONSE, TLM_BYTE_ENABLE_ERROR_RESPONSE,
// TLM_GENERIC_ERROR_RESPONSE) and reported as a warning under /ptp/ip/...; a frame set-up the
// hardware cannot run (CTRL.START with bad sizes) raises SC_REPORT_ERROR("/ptp/ip/config") and
// STATUS.ERROR. The platform's sc_report_handler settings apply to both.
#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <systemc>
#include <tlm>
#include <tlm_utils/simple_target_socket.h>

#include "hw/datapath/datapath.hpp"
#include "hw/datapath/decoder.hpp"
#include "hw/modules/channels.hpp"
#include "models/fb/framebuffer.hpp"

namespace ptp::cycle {
struct CoreBase;
}

namespace ptp::ip {

// ---- the register map (byte offsets from the target's base; docs/hw.md) -----------------------
// Registers are 32 bits wide and accessed as single aligned 32-bit words; 64-bit values are a
// _LO/_HI pair. RO: read-only (a write gets TLM_COMMAND_ERROR_RESPONSE), RW: read/write, W1C:
// write 1 to clear, WO bits read as 0.
namespace reg {
constexpr uint32_t ID = 0x000;            // RO  0x50545031 ("PTP1")
constexpr uint32_t VERSION = 0x004;       // RO  major << 16 | minor << 8 | patch of the package
constexpr uint32_t CAPS = 0x008;          // RO  units [7:0], splitter lanes [15:8]
constexpr uint32_t FB_CAPACITY = 0x00C;   // RO  samples the on-chip frame-buffer RAM holds (2^20)
constexpr uint32_t CTRL = 0x010;          // RW  see ctrl::
constexpr uint32_t STATUS = 0x014;        // RO  see status::
constexpr uint32_t IRQ_STATUS = 0x018;    // W1C bit 0: frame done (the interrupt is IRQ_STATUS & IRQ_ENABLE)
constexpr uint32_t IRQ_ENABLE = 0x01C;    // RW  bit 0: frame done
constexpr uint32_t PASSES = 0x020;        // RO  frame-buffer passes of the programmed frame (stream sends per frame)
constexpr uint32_t TILE_SAMPLES = 0x024;  // RW  samples per pass (0: as many whole even rows as the RAM holds)
constexpr uint32_t FRAME_WS = 0x028;      // RW  W*S: sample columns (even); FrameRegs::half_w = FRAME_WS / 2
constexpr uint32_t FRAME_HS = 0x02C;      // RW  H*S: sample rows (even); FrameRegs::half_h = FRAME_HS / 2
constexpr uint32_t T_SHIFT = 0x030;       // RW  FrameRegs::t_shift (signed)
constexpr uint32_t K_MAX = 0x034;         // RW  FrameRegs::k_max, deepest split (<= K_MAX_LIMIT)
constexpr uint32_t STREAM_FMT = 0x038;    // RW  n_v [7:0], n_off [11:8], reuse code word [14:12], res_w[0..3] [31:16] (4 bits each; the .uts header's formats)
constexpr uint32_t STREAM_BASE = 0x03C;   // RW  3 words: the stream's grid base x, y, z (signed)
constexpr uint32_t L_NEAR = 0x048;        // RW  _LO, _HI at +4: FrameRegs::l_near (format D)
constexpr uint32_t H = 0x050;             // RW  3 x 64 bits (x at 0x050, y at 0x058, z at 0x060), format H
constexpr uint32_t N_Z = 0x068;           // RW  3 x 64 bits, normal of β / p_sub, format PLANE
constexpr uint32_t N_Y = 0x080;           // RW  3 x 64 bits, normal of α / p_sub, format PLANE
constexpr uint32_t F = 0x098;             // RW  3 x 64 bits, normal of ε, format SCREEN
constexpr uint32_t CYCLES = 0x0B0;        // RO  64 bits: clocks of the last frame (reset release to frame done)
constexpr uint32_t STREAM_BYTES = 0x0B8;  // RO  64 bits: bytes the stream window took since START
constexpr uint32_t ERROR_CODE = 0x0C0;    // RO  why STATUS.ERROR is set (see error::), 0: none
constexpr uint32_t END = 0x0C4;           // first offset past the registers (the rest of the page is unmapped)
}  // namespace reg
namespace ctrl {
constexpr uint32_t START = 1u << 0;           // WO: start a frame with the registers as written (reads 0)
constexpr uint32_t CLEAR_FIRST = 1u << 1;     // sweep the RAM to empty before the first pass
constexpr uint32_t READ_ALL = 1u << 2;        // read back untouched runs of the RAM too
constexpr uint32_t COVERAGE_EXACT = 1u << 3;  // FrameRegs::coverage_exact: 0 bounding box (eq. 7), 1 exact (issue 13)
constexpr uint32_t WRITABLE = START | CLEAR_FIRST | READ_ALL | COVERAGE_EXACT;
}  // namespace ctrl
namespace status {
constexpr uint32_t BUSY = 1u << 0;   // a frame is running (START taken, frame done not yet reached)
constexpr uint32_t DONE = 1u << 1;   // the last frame is complete; its frame buffer is in the window
constexpr uint32_t ERROR = 1u << 2;  // the last START was refused (ERROR_CODE says why)
}  // namespace status
namespace error {
constexpr uint32_t NONE = 0, CONFIG = 1, BUSY = 2;
}
constexpr uint32_t ID_VALUE = 0x50545031;
// The windows (byte offsets from the target's base).
constexpr uint64_t REG_SIZE = 0x1000;
constexpr uint64_t STREAM_BASE = 0x0001'0000, STREAM_SIZE = 0x0001'0000;  // WO: packet bytes, in order
constexpr uint64_t FB_BASE = 0x1'0000'0000, FB_SIZE = uint64_t(8) << 32;  // RO: 8 bytes per sample
constexpr uint64_t ADDRESS_SPAN = FB_BASE + FB_SIZE;

struct Config {
  int units = 1;             // K special processors sharing the stream (1..16)
  int lanes = 4;             // splitter lanes (1, 2, 4, 8, 16)
  double clock_mhz = 200.0;  // the processor's clock
  bool rtl = false;          // the blocks that have RTL in hw/rtl/ run as Verilated RTL (1 lane; models/rtl)
};

// The host's side of the map: the register writes that load a frame (offset, value) ...
// The STREAM_FMT register's value for a stream format.
uint32_t stream_fmt_word(const dp::StreamFormat& fmt);
std::vector<std::pair<uint32_t, uint32_t>> frame_register_writes(const dp::FrameRegs& regs,
                                                                 const dp::StreamFormat& fmt);
// ... and the bytes of one pass of the stream as the processor's input packets (a descriptor beat
// and the words of each chunk the view lists, an end packet; docs/hw.md "The stream decoder").
std::vector<uint8_t> stream_packets(const dp::StreamView& stream);

class Processor : public sc_core::sc_module {
 public:
  tlm_utils::simple_target_socket<Processor> tsock;
  sc_core::sc_out<bool> irq;  // high while IRQ_STATUS & IRQ_ENABLE

  Processor(sc_core::sc_module_name name, const Config& cfg = {});
  ~Processor() override;

  // For testbenches and the cycle model: the core behind the map (counters, blocks).
  cycle::CoreBase& core() { return *core_; }
  // The whole frame buffer of the last frame, as the window shows it (ws x hs samples, S = 1).
  const FrameBuffer& frame_buffer() const { return fb_; }
  // The simulator's savings (docs/hw.md "What the simulator skips"): by default the clock stops
  // while the processor is empty and waits for the stream, and at frame done. keep_clock(true)
  // turns both off (to measure them); whoever starts the frame then stops the clock.
  void keep_clock(bool on) { keep_clock_ = on; }
  const sc_core::sc_event& done_event() const { return done_ev_; }

  SC_HAS_PROCESS(Processor);

 private:
  void b_transport(tlm::tlm_generic_payload& t, sc_core::sc_time& delay);
  unsigned int transport_dbg(tlm::tlm_generic_payload& t);
  tlm::tlm_response_status reg_access(tlm::tlm_generic_payload& t);
  tlm::tlm_response_status reg_write(uint32_t off, uint32_t v);
  tlm::tlm_response_status stream_write(tlm::tlm_generic_payload& t);
  tlm::tlm_response_status fb_read(tlm::tlm_generic_payload& t, bool wait_rows);
  uint32_t reg_read(uint32_t off) const;
  tlm::tlm_response_status start();
  std::string setup_problem(hw::FrameCfg& c) const;
  void release();  // SC_METHOD: reset released three clocks after START
  void watch();    // SC_METHOD: frame done
  void update_irq();
  void drive_irq();

  Config cfg_;
  std::unique_ptr<cycle::CoreBase> core_;
  FrameBuffer fb_;
  sc_core::sc_event release_ev_, done_ev_, irq_ev_;
  bool keep_clock_ = false, irq_q_ = false;
  // the register file
  dp::FrameRegs regs_{};
  dp::StreamFormat fmt_{};
  uint32_t ctrl_ = 0, status_ = 0, irq_status_ = 0, irq_enable_ = 0, tile_samples_ = 0, error_code_ = 0;
  uint32_t ws_ = 0, hs_ = 0, passes_ = 0;
  uint64_t cycles_ = 0, stream_bytes_ = 0;
  sc_core::sc_time t_start_;
};

}  // namespace ptp::ip

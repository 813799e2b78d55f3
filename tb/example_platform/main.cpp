// A platform of its own, built against the installed ptp package (docs/package.md): a host CPU
// (a TLM-2.0 initiator that plays the host from a prepared .uts), an interconnect that decodes
// addresses, a scratch memory, and the ptp processor IP. The host loads the frame registers
// through the processor's register map, writes the stream's packets into its stream window,
// waits for the frame-done interrupt, reads the frame buffer back through its window and prints
// its fb_sha256 (the same as `ptp render --uts FILE --model cycle`).
//   example_platform FILE.uts WIDTH HEIGHT
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <string>
#include <vector>

#include <systemc>
#include <tlm>
#include <tlm_utils/simple_initiator_socket.h>
#include <tlm_utils/simple_target_socket.h>

#include "host/camera.hpp"
#include "host/cull.hpp"
#include "host/scene.hpp"
#include "host/uts_file.hpp"
#include "models/fb/framebuffer.hpp"
#include "models/ip/processor_ip.hpp"
#include "models/util/sc_run.hpp"

using namespace sc_core;

// The platform's address map.
constexpr uint64_t RAM_BASE = 0x0, RAM_SIZE = 0x10000;
constexpr uint64_t PTP_BASE = uint64_t(1) << 40;

// An interconnect: one target socket, an initiator socket per slave, a fixed address map and a
// fixed delay per access; an unmapped address is answered with TLM_ADDRESS_ERROR_RESPONSE.
struct Router : sc_module {
  tlm_utils::simple_target_socket<Router> tsock;
  tlm_utils::simple_initiator_socket<Router> to_ram, to_ptp;
  explicit Router(sc_module_name n) : sc_module(n), tsock("tsock"), to_ram("to_ram"), to_ptp("to_ptp") {
    tsock.register_b_transport(this, &Router::b_transport);
  }
  void b_transport(tlm::tlm_generic_payload& t, sc_time& delay) {
    const uint64_t a = t.get_address();
    delay += sc_time(10, SC_NS);
    if (a >= RAM_BASE && a < RAM_BASE + RAM_SIZE) {
      t.set_address(a - RAM_BASE);
      to_ram->b_transport(t, delay);
    } else if (a >= PTP_BASE && a < PTP_BASE + ptp::ip::ADDRESS_SPAN) {
      t.set_address(a - PTP_BASE);
      to_ptp->b_transport(t, delay);
    } else {
      t.set_response_status(tlm::TLM_ADDRESS_ERROR_RESPONSE);
      return;
    }
    t.set_address(a);
  }
};

struct Ram : sc_module {
  tlm_utils::simple_target_socket<Ram> tsock;
  std::vector<uint8_t> mem = std::vector<uint8_t>(RAM_SIZE);
  explicit Ram(sc_module_name n) : sc_module(n), tsock("tsock") { tsock.register_b_transport(this, &Ram::b_transport); }
  void b_transport(tlm::tlm_generic_payload& t, sc_time& delay) {
    const uint64_t a = t.get_address(), n = t.get_data_length();
    if (a + n > mem.size()) return t.set_response_status(tlm::TLM_ADDRESS_ERROR_RESPONSE);
    if (t.is_write()) std::memcpy(&mem[a], t.get_data_ptr(), n);
    else std::memcpy(t.get_data_ptr(), &mem[a], n);
    delay += sc_time(5, SC_NS);
    t.set_response_status(tlm::TLM_OK_RESPONSE);
  }
};

// The host: everything it knows comes from the .uts file and the camera.
struct Cpu : sc_module {
  tlm_utils::simple_initiator_socket<Cpu> isock;
  sc_in<bool> irq;
  ptp::dp::FrameRegs regs;
  ptp::dp::StreamFormat fmt;
  std::vector<uint8_t> packets;
  ptp::FrameBuffer fb;
  bool ok = false;
  SC_HAS_PROCESS(Cpu);
  explicit Cpu(sc_module_name n) : sc_module(n), isock("isock"), irq("irq") { SC_THREAD(run); }

  void access(tlm::tlm_command cmd, uint64_t addr, uint8_t* data, unsigned n) {
    tlm::tlm_generic_payload t;
    t.set_command(cmd);
    t.set_address(addr);
    t.set_data_ptr(data);
    t.set_data_length(n);
    t.set_streaming_width(n);
    t.set_response_status(tlm::TLM_INCOMPLETE_RESPONSE);
    sc_time d = SC_ZERO_TIME;
    isock->b_transport(t, d);
    wait(d);
    if (!t.is_response_ok())
      SC_REPORT_ERROR("/example/cpu", ("access refused at " + std::to_string(addr) + ": " + t.get_response_string()).c_str());
  }
  void write32(uint64_t off, uint32_t v) { access(tlm::TLM_WRITE_COMMAND, PTP_BASE + off, reinterpret_cast<uint8_t*>(&v), 4); }
  uint32_t read32(uint64_t off) {
    uint32_t v = 0;
    access(tlm::TLM_READ_COMMAND, PTP_BASE + off, reinterpret_cast<uint8_t*>(&v), 4);
    return v;
  }

  void run() {
    namespace reg = ptp::ip::reg;
    if (read32(reg::ID) != ptp::ip::ID_VALUE) SC_REPORT_ERROR("/example/cpu", "no ptp processor at PTP_BASE");
    for (const auto& w : ptp::ip::frame_register_writes(regs, fmt)) write32(w.first, w.second);
    write32(reg::IRQ_ENABLE, 1);
    write32(reg::CTRL, ptp::ip::ctrl::START);
    const uint32_t passes = read32(reg::PASSES);
    constexpr unsigned BURST = 4096;
    for (uint32_t p = 0; p < passes; ++p)  // the stream once per frame-buffer band
      for (std::size_t off = 0; off < packets.size(); off += BURST) {
        const unsigned n = unsigned(std::min<std::size_t>(BURST, packets.size() - off));
        access(tlm::TLM_WRITE_COMMAND, PTP_BASE + ptp::ip::STREAM_BASE, &packets[off], n);
      }
    if (!irq.read()) wait(irq.posedge_event());
    std::vector<uint8_t> bytes(fb.key.size() * 8);
    for (std::size_t off = 0; off < bytes.size(); off += BURST) {
      const unsigned n = unsigned(std::min<std::size_t>(BURST, bytes.size() - off));
      access(tlm::TLM_READ_COMMAND, PTP_BASE + ptp::ip::FB_BASE + off, &bytes[off], n);
    }
    for (std::size_t i = 0; i < fb.key.size(); ++i) {
      uint64_t k = 0;
      for (int b = 7; b >= 0; --b) k = k << 8 | bytes[i * 8 + std::size_t(b)];
      fb.key[i] = k;
    }
    write32(reg::IRQ_STATUS, 1);
    ok = (read32(reg::STATUS) & ptp::ip::status::DONE) != 0 && !irq.read();
    uint32_t cycles = read32(reg::CYCLES);
    std::cout << "cycles " << cycles << "\n";
  }
};

int sc_main(int argc, char** argv) {
  if (argc != 4) {
    std::cerr << "usage: example_platform FILE.uts WIDTH HEIGHT\n";
    return 2;
  }
  Cpu cpu("cpu");
  Router bus("bus");
  Ram ram("ram");
  ptp::ip::Processor ptp_ip("ptp");
  sc_signal<bool> irq("irq");
  cpu.isock.bind(bus.tsock);
  bus.to_ram.bind(ram.tsock);
  bus.to_ptp.bind(ptp_ip.tsock);
  ptp_ip.irq(irq);
  cpu.irq(irq);
  try {
    // The host's preparation: the .uts, the default camera, the frame registers, the chunks the
    // frame needs (culling), the packets.
    const ptp::host::PreparedScene sc = ptp::host::read_uts(argv[1]);
    ptp::host::CameraSpec cam;
    cam.width = std::atoi(argv[2]);
    cam.height = std::atoi(argv[3]);
    ptp::host::place_default_camera(sc.bounds, sc.uts.d_min, cam);
    ptp::host::FrameOptions fo;
    fo.near = sc.uts.d_min / 8.0;
    fo.object_radius = sc.stream.radius;
    const ptp::host::Frame fr = ptp::host::make_frame(cam, sc.stream.xf, fo);
    const ptp::host::CulledStream culled = ptp::host::cull_chunks(sc.stream, fr, fo.near, {});
    cpu.regs = fr.regs;
    cpu.fmt = sc.stream.fmt;
    cpu.packets = ptp::ip::stream_packets(culled.view(sc.stream));
    cpu.fb.reset(cam.width, cam.height, fr.S);
  } catch (const std::exception& e) {
    std::cerr << "example_platform: " << e.what() << "\n";
    return 1;
  }
  try {
    // sc_start through ptp::sc_run (models/util/sc_run.hpp: keeps ASan builds right); returns when
    // nothing is left to do: the processor's clock stops at frame done
    ptp::sc_run();
  } catch (const std::exception& e) {  // an SC_REPORT_ERROR (its default action throws)
    std::cerr << "example_platform: " << e.what() << "\n";
    return 1;
  }
  if (!cpu.ok) {
    std::cerr << "example_platform: the frame did not complete\n";
    return 1;
  }
  std::cout << "fb_sha256 " << ptp::fb_sha256(cpu.fb) << "\n";
  return 0;
}

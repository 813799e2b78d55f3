// libFuzzer target: the .uts reader and the stream decoder. Any input must give a scene or a
// ptp::Error; a crash, a hang or a sanitizer report is a finding.
#include <cstddef>
#include <cstdint>
#include <sstream>
#include <string>

#include "host/encode.hpp"
#include "host/uts_file.hpp"
#include "models/util/error.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  std::istringstream in(std::string(reinterpret_cast<const char*>(data), size));
  try {
    const ptp::host::PreparedScene sc = ptp::host::read_uts(in, "fuzz.uts");
    // A file that passed validation must decode cleanly.
    (void)ptp::host::decode_triangles(sc.stream.view());
  } catch (const ptp::Error&) {
  }
  return 0;
}

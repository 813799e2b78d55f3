#pragma once
// The .uts file: a prepared UTS in its encoded form, with a versioned header (grid, formats,
// object transform, counts) and a SHA-256 checksum. Layout: docs/stream.md.
#include <istream>
#include <string>

#include "host/scene.hpp"

namespace ptp::host {

constexpr uint32_t UTS_VERSION = 6;  // 2: chunk bounds and normal cones, closed flag; 3: parallelogram residual steps;
                                     // 4: short strip lengths and starts attached to a recent triangle;
                                     // 5: the reuse's code word per stream, residual widths in any order;
                                     // 6: a reuse names a history triangle's third vertex (6 bits, no j)

void write_uts(const PreparedScene& sc, const std::string& path);  // atomic
// Reads and fully validates a .uts file (size, checksum, version, ranges, and a decode of the
// whole stream against its counts). Throws ptp::Error naming the problem.
PreparedScene read_uts(const std::string& path);
// The same from any seekable stream (`name` appears in the messages): the fuzzer's entry point.
PreparedScene read_uts(std::istream& in, const std::string& name);

}  // namespace ptp::host

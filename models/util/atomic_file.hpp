#pragma once
// Output files appear whole or not at all: data goes to a temporary file beside the target, which
// is renamed over it only after a successful write and close.
#include <functional>
#include <ostream>
#include <string>

namespace ptp {
// Calls fill(stream) on a temporary file, then renames it to path. Throws ptp::Error (and leaves
// no file) if the file cannot be created or written, or if fill throws.
void write_file_atomic(const std::string& path, const std::function<void(std::ostream&)>& fill);
}  // namespace ptp

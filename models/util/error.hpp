#pragma once
// One exception type for every user-facing problem (bad input, bad option, bad file). The CLI
// prints what() and exits non-zero; nothing else catches it.
#include <stdexcept>
#include <string>

namespace ptp {
struct Error : std::runtime_error {
  explicit Error(const std::string& what) : std::runtime_error(what) {}
};
}  // namespace ptp

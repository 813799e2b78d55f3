#pragma once
#include <string>

#ifndef PTP_SOURCE_DIR
#define PTP_SOURCE_DIR "."
#endif

namespace ptp::test {
// The shared meshes live beside the repository (../shared/meshes); never copied into it.
inline std::string shared_mesh(const std::string& name) {
  return std::string(PTP_SOURCE_DIR) + "/../shared/meshes/" + name;
}
}  // namespace ptp::test

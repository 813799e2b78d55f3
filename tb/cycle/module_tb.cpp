#include "tb/cycle/cycle_tb.hpp"
namespace ptp::cycle_tb {
nlohmann::json module_tb(const std::string& module, uint64_t, uint64_t, int) {
  return {{"module", module}, {"pass", false}, {"error", "not built yet"}};
}
}  // namespace ptp::cycle_tb

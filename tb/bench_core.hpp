#pragma once
#include <string>

#include <nlohmann/json.hpp>

namespace ptp {
struct BenchCoreOptions {
  uint64_t triangles = 10000000;
  int n_sub = 1;
  int width = 1024, height = 768;
  int threads = 0;
  int repeat = 3;
  std::string json;
};
// Fast-model throughput on a UTS-shaped stream: the default knot surface tessellated to at least
// `triangles` sub-pixel triangles in long strips, seen from D_min (eq. 15). Reports the best of
// `repeat` runs.
nlohmann::json bench_core(const BenchCoreOptions& opt);
}  // namespace ptp

# models/cycle: the cycle-accurate model over hw/modules (docs/hw.md), and its testbench executable.
add_library(ptp_cycle STATIC cycle_model.cpp vcd_tracer.cpp)
target_include_directories(ptp_cycle PUBLIC ${PTP_INCLUDE_INTERFACE})
target_link_libraries(ptp_cycle PUBLIC ptp_models ptp_hw_modules ptp_bus ptp_ip)

# ptp_cycle_tb: whole-frame runs against the fast model, per-module testbenches, the toy
# pipeline and the simulation-speed benchmark; the tests run it in child processes (one SystemC
# elaboration per process).
add_executable(ptp_cycle_tb
  ${PROJECT_SOURCE_DIR}/tb/cycle/cycle_tb.cpp
  ${PROJECT_SOURCE_DIR}/tb/cycle/module_tb.cpp
  ${PROJECT_SOURCE_DIR}/tb/cycle/toy.cpp
  ${PROJECT_SOURCE_DIR}/tb/cycle/ip_tb.cpp)
target_link_libraries(ptp_cycle_tb PRIVATE ptp_cycle ptp_host CLI11::CLI11 nlohmann_json::nlohmann_json)
set_target_properties(ptp_cycle_tb PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})

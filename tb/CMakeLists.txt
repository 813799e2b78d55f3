add_library(ptp_tb STATIC
  image.cpp
  render.cpp
  two_pass.cpp
  bench_core.cpp)
target_include_directories(ptp_tb PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(ptp_tb PUBLIC ptp_host ptp_models ptp_cycle nlohmann_json::nlohmann_json PNG::PNG)

add_executable(ptp main.cpp huge_pages.cpp)  # huge_pages.cpp: large buffers on transparent huge pages
target_link_libraries(ptp PRIVATE ptp_tb CLI11::CLI11)
# build/ptp: where the README's commands find it
set_target_properties(ptp PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
# ptp tables (docs/bus.md)
target_sources(ptp_tb PRIVATE tables.cpp tables_measured.cpp)
target_link_libraries(ptp_tb PUBLIC ptp_bus)
# ptp compare and render --reference: the exact Embree reference (docs/accuracy.md)
target_sources(ptp_tb PRIVATE compare.cpp)
target_link_libraries(ptp_tb PUBLIC ptp_exact)
# ptp sweep (docs/sweep.md)
target_sources(ptp_tb PRIVATE sweep.cpp plot.cpp)
# ptp opcount and ptp bench (docs/opcount.md)
target_link_libraries(ptp_tb PUBLIC ptp_cost)
# ptp opcount and ptp bench (docs/opcount.md)
target_sources(ptp_tb PRIVATE bench.cpp)

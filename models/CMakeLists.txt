# models/util: errors and atomic files, below everything else (its own CMakeLists.txt).
add_subdirectory(util)

add_library(ptp_models STATIC
  fb/framebuffer.cpp
  fast/fast_model.cpp
  reference/reference.cpp)
target_include_directories(ptp_models PUBLIC ${PTP_INCLUDE_INTERFACE})
target_link_libraries(ptp_models PUBLIC ptp_util ptp_datapath glm::glm Threads::Threads OpenSSL::Crypto)

# models/rtl: the Verilated hw/rtl/ blocks of --model rtl (its own CMakeLists.txt)
add_subdirectory(rtl)

# models/ip: the processor as a TLM-2.0 target with its register map (docs/hw.md "The register map")
add_library(ptp_ip STATIC ip/processor_ip.cpp)
target_include_directories(ptp_ip PUBLIC ${PTP_INCLUDE_INTERFACE})
target_link_libraries(ptp_ip PUBLIC ptp_models ptp_hw_modules ptp_rtl)
target_compile_definitions(ptp_ip PRIVATE PTP_VERSION_MAJOR=${PROJECT_VERSION_MAJOR}
                           PTP_VERSION_MINOR=${PROJECT_VERSION_MINOR} PTP_VERSION_PATCH=${PROJECT_VERSION_PATCH})

# models/cycle: the cycle-accurate model over hw/modules (docs/hw.md)
add_subdirectory(cycle)

# models/bus: TLM-2.0 bus models (docs/bus.md)
add_library(ptp_bus STATIC bus/bus_spec.cpp bus/bus_tlm.cpp)
target_include_directories(ptp_bus PUBLIC ${PTP_INCLUDE_INTERFACE})
target_link_libraries(ptp_bus PUBLIC ptp_util ptp_systemc nlohmann_json::nlohmann_json)
add_executable(ptp_bench_bus bus/bench_bus.cpp)
target_link_libraries(ptp_bench_bus PRIVATE ptp_bus)
set_target_properties(ptp_bench_bus PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})

# models/cost: operation counts, the classic BVH caster (docs/opcount.md)
add_subdirectory(cost)

# models/exact: the exact Embree reference and the error metrics (docs/accuracy.md)
add_subdirectory(exact)

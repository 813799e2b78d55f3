add_library(ptp_models STATIC
  util/atomic_file.cpp
  fb/framebuffer.cpp
  fast/fast_model.cpp
  reference/reference.cpp)
target_include_directories(ptp_models PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(ptp_models PUBLIC ptp_datapath glm::glm Threads::Threads OpenSSL::Crypto)

# models/cycle: the cycle-accurate model over hw/modules (docs/hw.md)
add_subdirectory(cycle)

# hw/datapath: the bit-accurate arithmetic, header-only, depends on nothing but integers.
add_library(ptp_datapath INTERFACE)
target_include_directories(ptp_datapath INTERFACE ${PROJECT_SOURCE_DIR})

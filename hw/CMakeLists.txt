# hw/datapath: the bit-accurate arithmetic, header-only, depends on nothing but integers.
add_library(ptp_datapath INTERFACE)
target_include_directories(ptp_datapath INTERFACE ${PTP_INCLUDE_INTERFACE})

# hw/modules: the synthesizable SystemC blocks of Fig. 3 (header-only; docs/hw.md).
add_library(ptp_hw_modules INTERFACE)
target_link_libraries(ptp_hw_modules INTERFACE ptp_datapath ptp_systemc)

# models/rtl: --model rtl, the blocks that have RTL in hw/rtl/ compiled by Verilator (--cc) and
# clocked from the SystemC clock (rtl_blocks.hpp; docs/hw.md "--model rtl"). Without Verilator the
# library still builds and the model refuses with a clear error. The Verilated code is compiled in
# an object library and folded into ptp_rtl, so the installed package (which exports ptp_rtl with
# ptp_cycle) carries no path of this build tree.
add_library(ptp_rtl_obj OBJECT rtl_blocks.cpp)
target_include_directories(ptp_rtl_obj PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(ptp_rtl_obj PRIVATE ptp_util ptp_hw_modules)
find_package(verilator HINTS /usr/share/verilator QUIET)
if(verilator_FOUND)
  target_compile_definitions(ptp_rtl_obj PRIVATE PTP_HAVE_VERILATOR=1)
  # -Wno-WIDTH: ICSC's narrow constants; -Wno-MULTIDRIVEN: the decoder's history cells, each on its own
  # clock port (scripts/synth/check_rtl.sh)
  verilate(ptp_rtl_obj SOURCES ${PROJECT_SOURCE_DIR}/hw/rtl/decoder.sv ${PROJECT_SOURCE_DIR}/scripts/synth/ptp_dec_fifo_ram.sv
           TOP_MODULE StreamDecoder PREFIX Vdecoder VERILATOR_ARGS -Wno-WIDTH -Wno-MULTIDRIVEN)
  verilate(ptp_rtl_obj SOURCES ${PROJECT_SOURCE_DIR}/hw/rtl/vertex_unit.sv TOP_MODULE VertexUnit
           PREFIX Vvertex_unit VERILATOR_ARGS -Wno-WIDTH)
  verilate(ptp_rtl_obj SOURCES ${PROJECT_SOURCE_DIR}/hw/rtl/index_unit.sv TOP_MODULE IndexUnit
           PREFIX Vindex_unit)
  verilate(ptp_rtl_obj SOURCES ${PROJECT_SOURCE_DIR}/hw/rtl/splitter.sv TOP_MODULE Splitter PREFIX Vsplitter
           VERILATOR_ARGS -Wno-WIDTH)
  verilate(ptp_rtl_obj SOURCES ${PROJECT_SOURCE_DIR}/hw/rtl/tn_unit.sv TOP_MODULE TNUnit PREFIX Vtn_unit
           VERILATOR_ARGS -Wno-WIDTH)
  verilate(ptp_rtl_obj SOURCES ${PROJECT_SOURCE_DIR}/hw/rtl/fact_unit.sv TOP_MODULE FactUnit PREFIX Vfact_unit
           VERILATOR_ARGS -Wno-WIDTH)
  # the input port's dispatcher and the frame-buffer writer (on its four bank macros' behavioural model),
  # K = 1 and K = 2 (--units 2)
  verilate(ptp_rtl_obj SOURCES ${PROJECT_SOURCE_DIR}/hw/rtl/dispatch.sv TOP_MODULE StreamDispatch PREFIX Vdispatch
           VERILATOR_ARGS -Wno-WIDTH)
  verilate(ptp_rtl_obj SOURCES ${PROJECT_SOURCE_DIR}/hw/rtl/dispatch_k2.sv TOP_MODULE StreamDispatch PREFIX Vdispatch_k2
           VERILATOR_ARGS -Wno-WIDTH)
  verilate(ptp_rtl_obj SOURCES ${PROJECT_SOURCE_DIR}/hw/rtl/fb_writer.sv ${PROJECT_SOURCE_DIR}/scripts/synth/ptp_fb_bank_ram.sv
           TOP_MODULE FbWriter PREFIX Vfb_writer VERILATOR_ARGS -Wno-WIDTH)
  verilate(ptp_rtl_obj SOURCES ${PROJECT_SOURCE_DIR}/hw/rtl/fb_writer_k2.sv ${PROJECT_SOURCE_DIR}/scripts/synth/ptp_fb_bank_ram.sv
           TOP_MODULE FbWriter PREFIX Vfb_writer_k2 VERILATOR_ARGS -Wno-WIDTH)
else()
  message(STATUS "Verilator not found: --model rtl is built without the RTL and refuses to run")
endif()
add_library(ptp_rtl STATIC $<TARGET_OBJECTS:ptp_rtl_obj>)
target_include_directories(ptp_rtl PUBLIC ${PTP_INCLUDE_INTERFACE})
target_link_libraries(ptp_rtl PUBLIC ptp_util ptp_hw_modules Threads::Threads)

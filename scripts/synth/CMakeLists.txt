# The synthesis designs of scripts/synth.sh: one ICSC design per Fig. 3 block (blocks.cpp,
# PTP_SYNTH_BLOCK). Configured by scripts/synth.sh with ICSC's environment (ICSC_HOME, LLVM_VER);
# not part of the project's normal build.
cmake_minimum_required(VERSION 3.13)
project(ptp_synth CXX)
find_package(SVC REQUIRED)
set(PTP_ROOT ${CMAKE_CURRENT_SOURCE_DIR}/../..)
set(PTP_SYNTH_LANES 1 CACHE STRING "splitter lanes of the synthesised blocks")
set(PTP_SYNTH_UNITS 1 CACHE STRING "units K of the synthesised fb_writer and top")
# name:block[:K[:U]], K the restoring steps per stage of the pipelined divider pair (ray_index_pipeP:
# P = 15 / K + 1 register stages, hw/modules/ray_index_pipe.hpp), U the units of a Top (default
# PTP_SYNTH_UNITS: top_k2 is the Top with two units, dispatch_k2 the dispatcher with two outputs,
# fb_writer_k2 the writer with two unit inputs)
foreach(pair vertex_unit:1 index_unit:2 splitter:3 tn_unit:4 fact_unit:5 ray_index:6
        ray_index_pipe4:7:5 ray_index_pipe6:7:3 ray_index_pipe16:7:1 fb_bank:8
        fb_writer:9 fb_writer_k2:9:1:2 decoder:10 top:11 top_k2:11:1:2 dispatch:12 dispatch_k2:12:1:2)
  string(REPLACE ":" ";" p ${pair})
  list(GET p 0 name)
  list(GET p 1 id)
  list(LENGTH p n)
  set(k 1)
  set(units ${PTP_SYNTH_UNITS})
  if(n GREATER 2)
    list(GET p 2 k)
  endif()
  if(n GREATER 3)
    list(GET p 3 units)
  endif()
  add_executable(${name} blocks.cpp)
  target_include_directories(${name} PUBLIC ${PTP_ROOT})
  target_compile_definitions(${name} PUBLIC PTP_SYNTH_BLOCK=${id} PTP_SYNTH_LANES=${PTP_SYNTH_LANES}
                             PTP_SYNTH_UNITS=${units}
                             PTP_SYNTH_DIV_K=${k})
  svc_target(${name} ELAB_TOP tb.dut)
endforeach()

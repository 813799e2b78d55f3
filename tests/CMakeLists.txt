include(Catch)

file(GLOB PTP_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
add_executable(ptp_tests main.cpp ${PTP_TEST_SOURCES})
target_link_libraries(ptp_tests PRIVATE ptp_tb Catch2::Catch2)
target_compile_definitions(ptp_tests PRIVATE PTP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
catch_discover_tests(ptp_tests WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})

# ptp_tests_core: the suite's tests that need neither SystemC nor the ptp binary (datapath,
# formats, stress, property, mesh loading, streams and .uts files, bus JSON), for the sanitizer
# stage of scripts/test.sh (scripts/test-sanitize.sh --core; docs/robustness.md). Not built by
# default: the full suite above holds the same tests.
add_executable(ptp_tests_core EXCLUDE_FROM_ALL main.cpp test_datapath.cpp test_formats.cpp test_stress.cpp
               test_fixed_vs_double.cpp test_mesh.cpp test_stream.cpp test_encode_history.cpp test_bus_spec.cpp
               ${PROJECT_SOURCE_DIR}/models/bus/bus_spec.cpp)
target_link_libraries(ptp_tests_core PRIVATE ptp_host ptp_models nlohmann_json::nlohmann_json Catch2::Catch2)
target_compile_definitions(ptp_tests_core PRIVATE PTP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# The command line: bad input gets a clear message and a non-zero exit.
set(PTP_BIN $<TARGET_FILE:ptp>)
# PASS_REGULAR_EXPRESSION alone ignores the exit code; the wrapper script checks both.
function(ptp_cli_fails name regex)
  string(JOIN "|" joined ${ARGN})
  add_test(NAME cli.${name}
           COMMAND ${CMAKE_COMMAND} -DBIN=${PTP_BIN} -DREGEX=${regex} -DARGS=${joined}
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/expect_failure.cmake
           WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
endfunction()
ptp_cli_fails(odd_width "must be even" render --width 101 --height 100)
ptp_cli_fails(odd_height "must be even" render --width 100 --height 75)
ptp_cli_fails(zero_size "must be positive" render --width 0 --height 100)
ptp_cli_fails(fov_zero "field of view" render --fov 0)
ptp_cli_fails(fov_180 "field of view" render --fov 180)
ptp_cli_fails(supersample_not_square "N_sub must be" render --supersample 8)
ptp_cli_fails(supersample_not_pow2 "N_sub must be" render --supersample 9)
ptp_cli_fails(missing_mesh "nonexistent" render --mesh /nonexistent/nothing.obj)
ptp_cli_fails(unknown_model "unknown --model" render --model warp)
ptp_cli_fails(bad_eye "--eye expects" render --eye 1,2)
ptp_cli_fails(up_parallel "parallel" render --up 0,0,1)
ptp_cli_fails(unknown_flag "extraneous|not expected|following argument" render --frobnicate)
ptp_cli_fails(missing_uts "cannot open" render --uts /nonexistent/x.uts)
ptp_cli_fails(not_a_uts "not a .uts file" render --uts ${PROJECT_SOURCE_DIR}/README.md)
ptp_cli_fails(mesh_and_uts "not both" render --mesh a.obj --uts b.uts)
ptp_cli_fails(prepare_needs_out "required|--out" prepare)
ptp_cli_fails(bad_refine "pn or flat" render --refine bogus)
ptp_cli_fails(bad_m "M must lie" render --m 1)
ptp_cli_fails(bad_dmin "D_min must be positive" render --dmin -1)
ptp_cli_fails(bad_offset_bits "offset bits" render --offset-bits 40)
ptp_cli_fails(bad_max_split "max-split" render --max-split 12)
ptp_cli_fails(negative_threads "threads" render --threads -1)
ptp_cli_fails(gz_mesh "decompress" render --mesh ${PROJECT_SOURCE_DIR}/../shared/meshes/conference.ply.gz)
ptp_cli_fails(negative_near "--near must be" render --near -1)
ptp_cli_fails(levels_zero "--levels must lie" render --levels 0 --width 64 --height 48)
ptp_cli_fails(frames_zero "--frames must lie" render --frames 0 --width 64 --height 48)
ptp_cli_fails(deform_huge "--deform must lie" render --deform 0.5)
ptp_cli_fails(tables_bad_row "rows 1..7" tables --measured --rows 9)
ptp_cli_fails(tables_rows_alone "needs --measured" tables --rows 1)
ptp_cli_fails(missing_scene "cannot open scene" render --scene /nonexistent/scene.json)
ptp_cli_fails(scene_not_json "not valid JSON" render --scene ${PROJECT_SOURCE_DIR}/README.md)
ptp_cli_fails(scene_and_mesh "--scene or --mesh" render --scene ${PROJECT_SOURCE_DIR}/scripts/scenes/knots_and_bunny.json --mesh a.obj)
ptp_cli_fails(bad_frame_pattern "exactly one %d" render --frames 2 --width 64 --height 48 --png out_%s.png)
ptp_cli_fails(occlusion_defer_negative "--occlusion-defer must be" render --width 64 --height 48 --occlusion-defer -1)
ptp_cli_fails(occlusion_both "excludes" render --width 64 --height 48 --occlusion --no-occlusion)

# Three fidelities, one answer: tlm and cycle give fast's frame buffer and counters.
function(ptp_same_fb name model)
  string(JOIN "|" joined ${ARGN})
  add_test(NAME same_fb.${name}
           COMMAND ${CMAKE_COMMAND} -DBIN=${PTP_BIN} -DMODEL=${model} -DNAME=${name} -DARGS=${joined}
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/expect_same_fb.cmake
           WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
endfunction()
ptp_same_fb(tlm_default tlm --width 128 --height 96)
ptp_same_fb(tlm_default_at tlm --width 128 --height 96 --supersample 4 --timing at)
ptp_same_fb(cycle_default cycle --width 128 --height 96)
ptp_same_fb(cycle_default_nsub4 cycle --width 128 --height 96 --supersample 4 --units 2)
ptp_same_fb(tlm_exact tlm --width 128 --height 96 --supersample 4 --coverage exact)
ptp_same_fb(cycle_exact cycle --width 128 --height 96 --coverage exact)
ptp_same_fb(cycle_exact_nsub4 cycle --width 128 --height 96 --supersample 4 --units 2 --coverage exact)
ptp_same_fb(cycle_bunny cycle --mesh ${PROJECT_SOURCE_DIR}/../shared/meshes/stanford_bunny.obj --width 96 --height 72)
# --model cycle is co-simulated with the bus model (LT by default): AT, units, other buses, a mesh
ptp_same_fb(cycle_bus_at cycle --width 96 --height 72 --supersample 4 --timing at --bus pcie16 --units 2)
# occlusion culling (issue 16): a two-pass frame (the occluder pass, then the rest) and a scene of
# several objects, each draw and pass one hardware frame, clock by clock
ptp_same_fb(cycle_two_pass cycle --width 128 --height 96 --occlusion --occlusion-defer 0)
ptp_same_fb(tlm_two_pass tlm --width 128 --height 96 --occlusion --occlusion-defer 0 --supersample 4)
ptp_same_fb(cycle_scene cycle --scene ${PROJECT_SOURCE_DIR}/scripts/scenes/knots_and_bunny.json --frames 1 --width 96 --height 72 --occlusion --occlusion-defer 0)
ptp_same_fb(cycle_bus_teapot cycle --mesh ${PROJECT_SOURCE_DIR}/../shared/meshes/utah_teapot.obj --width 96 --height 72 --timing at --bus agp8x --units 3)

# Fuzz targets: replayed over the seed corpus and the regression inputs on every build; with
# -DPTP_FUZZ=ON (clang) also built as libFuzzer binaries (scripts/fuzz.sh).
foreach(target uts mesh scene)
  add_executable(ptp_fuzz_replay_${target} fuzz/fuzz_${target}.cpp fuzz/replay_main.cpp)
  target_link_libraries(ptp_fuzz_replay_${target} PRIVATE ptp_host)
  file(GLOB corpus CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/corpus/${target}/*)
  add_test(NAME fuzz_replay.${target} COMMAND ptp_fuzz_replay_${target} ${corpus})
  if(PTP_FUZZ)
    add_executable(ptp_fuzz_${target} fuzz/fuzz_${target}.cpp)
    target_link_libraries(ptp_fuzz_${target} PRIVATE ptp_host)
    target_link_options(ptp_fuzz_${target} PRIVATE -fsanitize=fuzzer)
  endif()
endforeach()

# The bus JSON loader (load_bus): bus_spec.cpp compiled in directly, without the SystemC models.
add_executable(ptp_fuzz_replay_bus fuzz/fuzz_bus.cpp fuzz/replay_main.cpp ${PROJECT_SOURCE_DIR}/models/bus/bus_spec.cpp)
target_include_directories(ptp_fuzz_replay_bus PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(ptp_fuzz_replay_bus PRIVATE nlohmann_json::nlohmann_json)
file(GLOB corpus_bus CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/corpus/bus/*)
add_test(NAME fuzz_replay.bus COMMAND ptp_fuzz_replay_bus ${corpus_bus})
if(PTP_FUZZ)
  add_executable(ptp_fuzz_bus fuzz/fuzz_bus.cpp ${PROJECT_SOURCE_DIR}/models/bus/bus_spec.cpp)
  target_include_directories(ptp_fuzz_bus PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_libraries(ptp_fuzz_bus PRIVATE nlohmann_json::nlohmann_json)
  target_link_options(ptp_fuzz_bus PRIVATE -fsanitize=fuzzer)
endif()

# tests/test_cycle.cpp runs the cycle model in child processes of ptp_cycle_tb (SystemC
# elaborates once per process).
add_dependencies(ptp_tests ptp_cycle_tb)
target_compile_definitions(ptp_tests PRIVATE PTP_CYCLE_TB="$<TARGET_FILE:ptp_cycle_tb>")

# ptp sweep (docs/sweep.md): tests/test_sweep.cpp runs the real binary; bad values exit before any run.
add_dependencies(ptp_tests ptp)
target_compile_definitions(ptp_tests PRIVATE PTP_BIN="$<TARGET_FILE:ptp>")
ptp_cli_fails(sweep_unknown_bus "unknown bus|nosuchbus" sweep --buses pcie16,nosuchbus --out sweep_bad)
ptp_cli_fails(sweep_jobs_zero "--jobs must be at least 1" sweep --jobs 0 --out sweep_bad)
ptp_cli_fails(sweep_empty_list "--buses needs at least one value" sweep --buses , --out sweep_bad)
ptp_cli_fails(sweep_empty_item "--scenes: empty item" sweep --scenes default,,x.obj --out sweep_bad)
ptp_cli_fails(sweep_bad_distance "--distances: 'far' is not a number" sweep --distances 1,far --out sweep_bad)
ptp_cli_fails(sweep_negative_distance "must be positive" sweep --distances -2 --out sweep_bad)
ptp_cli_fails(sweep_bad_units "--units: 0 must lie in 1..16" sweep --units 0 --out sweep_bad)
ptp_cli_fails(sweep_units_not_integer "--units: '1.5' is not an integer" sweep --units 1.5 --out sweep_bad)
ptp_cli_fails(sweep_bad_timing "lt|at" sweep --timing lt,xx --out sweep_bad)
ptp_cli_fails(sweep_bad_supersample "N_sub must be" sweep --supersample 1,8 --out sweep_bad)
ptp_cli_fails(sweep_fast_model "--model must be tlm or cycle" sweep --model fast --out sweep_bad)
ptp_cli_fails(sweep_missing_scene "cannot open" sweep --scenes /nonexistent/x.obj --out sweep_bad)
ptp_cli_fails(sweep_duplicate "listed twice" sweep --buses agp8x,agp8x --out sweep_bad)
ptp_cli_fails(sweep_odd_width "must be even" sweep --width 63 --out sweep_bad)
ptp_cli_fails(sweep_collect_nothing "cannot open" sweep --collect /nonexistent/dir)

# ptp_property: the fixed-vs-double property test at any length (scripts/property_run.sh)
add_executable(ptp_property property_main.cpp)
target_link_libraries(ptp_property PRIVATE ptp_host ptp_models)

# The exact reference and ptp compare (docs/accuracy.md): bad input fails before any work.
ptp_cli_fails(compare_missing "cannot open frame buffer" compare /nonexistent/a.fb /nonexistent/b.fb)
ptp_cli_fails(compare_needs_two "required|B" compare only_one.fb)
ptp_cli_fails(reference_unknown "unknown reference" render --reference bogus)
ptp_cli_fails(reference_needs_source "needs the source surface" render --uts x.uts --compare truth)
ptp_cli_fails(diff_png_needs_pair "needs --reference or --compare" render --diff-png d)
ptp_cli_fails(truth_factor_small "truth-factor" render --compare truth --truth-factor 0.5)

# The CMake package (docs/package.md): install into a temporary prefix, build the out-of-tree
# example platform against it and check its frame (a broken export fails here).
# Under PTP_SANITIZE the installed libraries are instrumented: the example is built with the same
# sanitizers, or it cannot link their runtimes (scripts/test-sanitize.sh --all runs this test too).
string(JOIN " " package_cxx_flags ${PTP_SANITIZE_FLAGS})
add_test(NAME package.example_platform
         COMMAND ${CMAKE_COMMAND} -DBUILD=${PROJECT_BINARY_DIR} -DSRC=${PROJECT_SOURCE_DIR}
                 -DWORK=${CMAKE_CURRENT_BINARY_DIR}/package_test -DBIN=${PTP_BIN} -DLIBDIR=${CMAKE_INSTALL_LIBDIR}
                 -DLAUNCHER=${CMAKE_CXX_COMPILER_LAUNCHER} "-DCXX_FLAGS=${package_cxx_flags}"
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/package_test.cmake)
set_tests_properties(package.example_platform PROPERTIES TIMEOUT 600)

# The generated RTL (hw/rtl/, scripts/synth.sh; docs/hw.md "Through a real synthesizer"): the hash
# of the hw/ sources in every file's header, Verilator lint (scripts/synth/check_rtl.sh), and, with
# Verilator found (scripts/install-deps.sh installs it), the RTL of dp::ray_index_hw, one-clock
# (rtl.ray_index) and pipelined (rtl.ray_index_pipe), one bank (rtl.fb_bank) and the vertex, index,
# t/normal and intersection-fact units and the splitter (rtl.vertex_unit, rtl.index_unit, rtl.tn_unit,
# rtl.fact_unit, rtl.splitter),
# simulated against the C++ datapath.
add_test(NAME rtl.check COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/synth/check_rtl.sh ${PROJECT_SOURCE_DIR})
# The pipelined divider pair's SystemC wrapper (hw/modules/ray_index_pipe.hpp) under Debian's
# SystemC against dp::ray_index_hw, latency and stalls included; its own process (one elaboration).
add_executable(ptp_sc_ray_index_pipe sc_ray_index_pipe.cpp)
target_include_directories(ptp_sc_ray_index_pipe PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(ptp_sc_ray_index_pipe PRIVATE ptp_hw_modules)
add_test(NAME sc.ray_index_pipe COMMAND ptp_sc_ray_index_pipe)
# One frame-buffer bank as a RAM macro with its read-modify-write port (hw/modules/fb_bank_ram.hpp).
add_executable(ptp_sc_fb_bank sc_fb_bank.cpp)
target_include_directories(ptp_sc_fb_bank PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(ptp_sc_fb_bank PRIVATE ptp_hw_modules)
add_test(NAME sc.fb_bank COMMAND ptp_sc_fb_bank)
# Yosys 0.55 (npm, scripts/install-deps.sh) synthesises every hw/rtl/*.sv and its cost must match
# docs/hw.md's table (scripts/synth/yosys_check.sh); skipped only when Yosys is not installed.
add_test(NAME rtl.yosys COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/synth/yosys_check.sh ${PROJECT_SOURCE_DIR})
set_tests_properties(rtl.yosys PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 2400)
find_package(verilator HINTS /usr/share/verilator QUIET)
if(verilator_FOUND)
  add_executable(ptp_rtl_tests main.cpp rtl_ray_index.cpp rtl_ray_index_pipe.cpp rtl_fb_bank.cpp rtl_fact_unit.cpp
                 rtl_vertex_index.cpp rtl_tn_unit.cpp rtl_splitter.cpp)
  target_include_directories(ptp_rtl_tests PRIVATE ${PROJECT_SOURCE_DIR})
  target_compile_definitions(ptp_rtl_tests PRIVATE PTP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  target_link_libraries(ptp_rtl_tests PRIVATE ptp_host nlohmann_json::nlohmann_json Catch2::Catch2)
  verilate(ptp_rtl_tests SOURCES ${PROJECT_SOURCE_DIR}/hw/rtl/ray_index.sv TOP_MODULE RayIndex PREFIX Vray_index)
  # the pipelined pair at 4 and 16 register stages (hw/modules/ray_index_pipe.hpp)
  foreach(p 4 16)
    verilate(ptp_rtl_tests SOURCES ${PROJECT_SOURCE_DIR}/hw/rtl/ray_index_pipe${p}.sv TOP_MODULE RayIndexPipe
             PREFIX Vray_index_pipe${p})
  endforeach()
  # one frame-buffer bank: the generated port logic with the RAM macro's behavioural model
  verilate(ptp_rtl_tests SOURCES ${PROJECT_SOURCE_DIR}/hw/rtl/fb_bank.sv ${PROJECT_SOURCE_DIR}/scripts/synth/ptp_fb_bank_ram.sv
           TOP_MODULE FbBank PREFIX Vfb_bank)
  # Fig. 3's intersection-fact block (FactUnit<1>); -Wno-WIDTH: ICSC's narrow constants (check_rtl.sh)
  verilate(ptp_rtl_tests SOURCES ${PROJECT_SOURCE_DIR}/hw/rtl/fact_unit.sv TOP_MODULE FactUnit PREFIX Vfact_unit
           VERILATOR_ARGS -Wno-WIDTH)
  add_test(NAME rtl.fact_unit COMMAND ptp_rtl_tests "rtl: hw/rtl/fact_unit.sv*")
  # Fig. 3's vertex and index units (VertexUnit, IndexUnit), against dp::stage1 and dp::ray_index_hw
  verilate(ptp_rtl_tests SOURCES ${PROJECT_SOURCE_DIR}/hw/rtl/vertex_unit.sv TOP_MODULE VertexUnit PREFIX Vvertex_unit
           VERILATOR_ARGS -Wno-WIDTH)
  verilate(ptp_rtl_tests SOURCES ${PROJECT_SOURCE_DIR}/hw/rtl/index_unit.sv TOP_MODULE IndexUnit PREFIX Vindex_unit)
  add_test(NAME rtl.vertex_unit COMMAND ptp_rtl_tests "rtl: hw/rtl/vertex_unit.sv*")
  add_test(NAME rtl.index_unit COMMAND ptp_rtl_tests "rtl: hw/rtl/index_unit.sv*")
  # Fig. 3's t/normal unit (TNUnit<1>), against dp::nearest_vertex, dp::t_param and dp::normal_code
  verilate(ptp_rtl_tests SOURCES ${PROJECT_SOURCE_DIR}/hw/rtl/tn_unit.sv TOP_MODULE TNUnit PREFIX Vtn_unit
           VERILATOR_ARGS -Wno-WIDTH)
  add_test(NAME rtl.tn_unit COMMAND ptp_rtl_tests "rtl: hw/rtl/tn_unit.sv*")
  # Fig. 3's splitter with the triangle assembly (Splitter<1>), against the software split
  # (dp::split_grid_scalar, split_triangle's child order) on the default scene's frames at N_sub 4, 16
  verilate(ptp_rtl_tests SOURCES ${PROJECT_SOURCE_DIR}/hw/rtl/splitter.sv TOP_MODULE Splitter PREFIX Vsplitter
           VERILATOR_ARGS -Wno-WIDTH)
  add_test(NAME rtl.splitter COMMAND ptp_rtl_tests "rtl: hw/rtl/splitter.sv*")
  add_test(NAME rtl.ray_index COMMAND ptp_rtl_tests "rtl: hw/rtl/ray_index.sv*")
  add_test(NAME rtl.fb_bank COMMAND ptp_rtl_tests "rtl: hw/rtl/fb_bank.sv*")
  add_test(NAME rtl.ray_index_pipe COMMAND ptp_rtl_tests "rtl: hw/rtl/ray_index_pipe*")
  # --model rtl (models/rtl: the blocks of hw/rtl/ Verilated into the cycle model's pipeline): fast's
  # frame buffer and counters, and the one-lane cycle model's clocks and every stage's activity
  # (expect_same_fb.cmake with CLOCKED), on the default scene and two shared meshes at N_sub 1 and 4
  function(ptp_same_rtl name)
    string(JOIN "|" joined --lanes 1 --width 160 --height 120 ${ARGN})
    add_test(NAME same_fb.${name}
             COMMAND ${CMAKE_COMMAND} -DBIN=${PTP_BIN} "-DMODEL=cycle|rtl" -DCLOCKED=1 -DNAME=${name} -DARGS=${joined}
                     "-DRTL_BLOCKS=dispatch|decoder|vertex|index|splitter|tn|fact|fb"
                     -P ${CMAKE_CURRENT_SOURCE_DIR}/expect_same_fb.cmake
             WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  endfunction()
  set(meshes ${PROJECT_SOURCE_DIR}/../shared/meshes)
  foreach(n 1 4)
    ptp_same_rtl(rtl_default_nsub${n} --supersample ${n})
    ptp_same_rtl(rtl_bunny_nsub${n} --mesh ${meshes}/stanford_bunny.obj --supersample ${n})
    ptp_same_rtl(rtl_teapot_nsub${n} --mesh ${meshes}/utah_teapot.obj --supersample ${n})
  endforeach()
  ptp_same_rtl(rtl_exact_nsub4 --supersample 4 --coverage exact)  # (the remainders the fact unit's exact test reads)
  # two units: the K = 2 dispatcher and writer (hw/rtl/dispatch_k2.sv, fb_writer_k2.sv) against the
  # cycle model with --units 2 (the dispatcher's choice of unit shows in every stage's counts)
  foreach(n 1 4)
    ptp_same_rtl(rtl_k2_default_nsub${n} --units 2 --supersample ${n})
  endforeach()
  ptp_same_rtl(rtl_k2_bunny_nsub4 --units 2 --mesh ${meshes}/stanford_bunny.obj --supersample 4)
  # the dispatcher's and the writer's RTL serve one or two units: --model rtl refuses more, naming why
  ptp_cli_fails(rtl_units "frame-buffer writer serve one or two units" render --model rtl --units 3 --width 64 --height 48)
  # the stream decoder (StreamDecoder on its FIFO macro's behavioural model) on real encoded streams,
  # against the software decoder and, clock for clock, the SystemC module: its own process (one
  # SystemC elaboration), so ptp_rtl_tests stays SystemC-free
  add_executable(ptp_rtl_decoder main.cpp rtl_decoder.cpp)
  target_include_directories(ptp_rtl_decoder PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_libraries(ptp_rtl_decoder PRIVATE ptp_host ptp_hw_modules Catch2::Catch2)
  verilate(ptp_rtl_decoder SOURCES ${PROJECT_SOURCE_DIR}/hw/rtl/decoder.sv ${PROJECT_SOURCE_DIR}/scripts/synth/ptp_dec_fifo_ram.sv
           TOP_MODULE StreamDecoder PREFIX Vdecoder VERILATOR_ARGS -Wno-WIDTH -Wno-MULTIDRIVEN)
  add_test(NAME rtl.decoder COMMAND ptp_rtl_decoder "rtl: hw/rtl/decoder.sv*")
  # the frame-buffer writer (FbWriter<1> on its four bank macros' behavioural model) on tiled passes,
  # against the software frame buffer and, clock for clock, the SystemC module (its own process too)
  add_executable(ptp_rtl_fb_writer main.cpp rtl_fb_writer.cpp)
  target_include_directories(ptp_rtl_fb_writer PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_libraries(ptp_rtl_fb_writer PRIVATE ptp_host ptp_hw_modules Catch2::Catch2)
  verilate(ptp_rtl_fb_writer SOURCES ${PROJECT_SOURCE_DIR}/hw/rtl/fb_writer.sv ${PROJECT_SOURCE_DIR}/scripts/synth/ptp_fb_bank_ram.sv
           TOP_MODULE FbWriter PREFIX Vfb_writer VERILATOR_ARGS -Wno-WIDTH)
  add_test(NAME rtl.fb_writer COMMAND ptp_rtl_fb_writer "rtl: hw/rtl/fb_writer.sv*")
  # the input port's dispatcher at K = 1 and 2 (StreamDispatch; -Wno-WIDTH: ICSC's narrow constants), against the packet protocol and,
  # clock for clock, the SystemC module (its own process too)
  add_executable(ptp_rtl_dispatch main.cpp rtl_dispatch.cpp)
  target_include_directories(ptp_rtl_dispatch PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_libraries(ptp_rtl_dispatch PRIVATE ptp_hw_modules Catch2::Catch2)
  verilate(ptp_rtl_dispatch SOURCES ${PROJECT_SOURCE_DIR}/hw/rtl/dispatch.sv TOP_MODULE StreamDispatch PREFIX Vdispatch
           VERILATOR_ARGS -Wno-WIDTH)
  verilate(ptp_rtl_dispatch SOURCES ${PROJECT_SOURCE_DIR}/hw/rtl/dispatch_k2.sv TOP_MODULE StreamDispatch PREFIX Vdispatch_k2
           VERILATOR_ARGS -Wno-WIDTH)
  add_test(NAME rtl.dispatch COMMAND ptp_rtl_dispatch "rtl: hw/rtl/dispatch.sv*")
else()
  message(STATUS "Verilator not found: the RTL simulation test (rtl.ray_index) is not built")
  # --model rtl refuses, naming what is missing (models/rtl built without the RTL)
  ptp_cli_fails(rtl_without_verilator "this build has no Verilator" render --model rtl --width 64 --height 48)
endif()

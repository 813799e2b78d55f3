include(Catch)

file(GLOB PTP_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
add_executable(ptp_tests main.cpp ${PTP_TEST_SOURCES})
target_link_libraries(ptp_tests PRIVATE ptp_tb Catch2::Catch2)
target_compile_definitions(ptp_tests PRIVATE PTP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
catch_discover_tests(ptp_tests WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})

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

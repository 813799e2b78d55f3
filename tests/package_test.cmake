# The installed package, end to end (docs/package.md): install this build into a temporary
# prefix, check that nothing installed names the source or build tree, build the out-of-tree
# example platform (tb/example_platform) against the prefix alone, and require that it renders a
# prepared .uts of the default scene to the same fb_sha256 as `ptp render --model cycle`.
# -DBUILD=<build dir> -DSRC=<source dir> -DWORK=<scratch dir> -DBIN=<ptp> [-DLAUNCHER=ccache]
function(run what)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "${what} failed (${rc}):\n${out}\n${err}")
  endif()
  set(OUT "${out}" PARENT_SCOPE)
endfunction()

file(REMOVE_RECURSE ${WORK})
file(MAKE_DIRECTORY ${WORK})
set(prefix ${WORK}/prefix)
run("cmake --install" ${CMAKE_COMMAND} --install ${BUILD} --prefix ${prefix})

foreach(f ptpConfig.cmake ptpConfigVersion.cmake ptpTargets.cmake)
  if(NOT EXISTS ${prefix}/lib/cmake/ptp/${f})
    message(FATAL_ERROR "the install has no lib/cmake/ptp/${f}")
  endif()
endforeach()
file(GLOB_RECURSE installed ${prefix}/include/* ${prefix}/lib/cmake/*)
foreach(f IN LISTS installed)
  file(READ ${f} text)
  foreach(tree ${SRC} ${BUILD})
    string(FIND "${text}" "${tree}" at)
    if(NOT at EQUAL -1)
      message(FATAL_ERROR "${f} names the tree it was built from (${tree})")
    endif()
  endforeach()
endforeach()

set(uts ${WORK}/scene.uts)
run("ptp prepare" ${BIN} prepare --width 128 --height 96 -o ${uts})
run("ptp render --model cycle" ${BIN} render --uts ${uts} --width 128 --height 96 --model cycle
    --png ${WORK}/cycle.png --json ${WORK}/cycle.json)
file(READ ${WORK}/cycle.json summary)
string(JSON want GET "${summary}" fb_sha256)

set(cfg -S ${SRC}/tb/example_platform -B ${WORK}/build -DCMAKE_PREFIX_PATH=${prefix} -DCMAKE_BUILD_TYPE=Release)
if(LAUNCHER)
  list(APPEND cfg -DCMAKE_CXX_COMPILER_LAUNCHER=${LAUNCHER})
endif()
run("configuring the example against the package" ${CMAKE_COMMAND} ${cfg})
run("building the example" ${CMAKE_COMMAND} --build ${WORK}/build)
run("running the example" ${WORK}/build/example_platform ${uts} 128 96)
string(REGEX MATCH "fb_sha256 ([0-9a-f]+)" m "${OUT}")
if(NOT CMAKE_MATCH_1 STREQUAL want)
  message(FATAL_ERROR "the example's fb_sha256 '${CMAKE_MATCH_1}' differs from ptp render --model cycle's ${want}\n${OUT}")
endif()
message(STATUS "example platform: fb_sha256 ${want}, as ptp render --model cycle")

add_library(ptp_host STATIC
  camera.cpp
  uts.cpp
  encode.cpp
  uts_file.cpp
  mesh.cpp
  remesh.cpp
  uts_grid.cpp
  default_scene.cpp
  scene.cpp
  uts_reeval.cpp
  cull.cpp
  occlusion.cpp
  scene_json.cpp)
target_include_directories(ptp_host PUBLIC ${PTP_INCLUDE_INTERFACE})
target_link_libraries(ptp_host PUBLIC ptp_models glm::glm OpenMeshCore OpenSSL::Crypto nlohmann_json::nlohmann_json)
# CGAL (Debian libcgal-dev, header-only) in host/remesh.cpp alone: the flag its interval arithmetic
# needs stays on that file, and CGAL_NO_GMP keeps it off GMP/MPFR, so nothing more is linked and
# the exported ptp::host needs nothing new (its exact fallback uses Boost.Multiprecision).
set(PTP_REMESH_OPTIONS -frounding-math)
if(PTP_SANITIZE)
  # CGAL 5.5's MP_Float (its exact type without GMP) checks a postcondition by shifting a negative
  # limb left (/usr/include/CGAL/MP_Float.h:170, MP_Float::split): undefined before C++20, what
  # GCC defines as two's complement, and UBSan's shift-base report. Found by test-sanitize.sh
  # --all; that one check is off for this one file, every other check stays on here and everywhere.
  list(APPEND PTP_REMESH_OPTIONS -fno-sanitize=shift-base)
endif()
set_source_files_properties(remesh.cpp PROPERTIES COMPILE_OPTIONS "${PTP_REMESH_OPTIONS}" COMPILE_DEFINITIONS "CGAL_NO_GMP=1")

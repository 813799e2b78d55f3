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
  cull.cpp
  scene_json.cpp)
target_include_directories(ptp_host PUBLIC ${PTP_INCLUDE_INTERFACE})
target_link_libraries(ptp_host PUBLIC ptp_models glm::glm OpenMeshCore OpenSSL::Crypto nlohmann_json::nlohmann_json)
# CGAL (Debian libcgal-dev, header-only) in host/remesh.cpp alone: the flag its interval arithmetic
# needs stays on that file, and CGAL_NO_GMP keeps it off GMP/MPFR, so nothing more is linked and
# the exported ptp::host needs nothing new (its exact fallback uses Boost.Multiprecision).
set_source_files_properties(remesh.cpp PROPERTIES COMPILE_OPTIONS "-frounding-math" COMPILE_DEFINITIONS "CGAL_NO_GMP=1")

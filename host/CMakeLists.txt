# The host's stages in the order of the data path (README "Layout").
add_library(ptp_host STATIC
  mesh.cpp            # the mesh every stage shares, and its measures
  mesh_prescan.cpp    # 1. mesh input: the file checked before OpenMesh reads it
  mesh_load.cpp       #    ... read through OpenMesh, cleaned and counted
  uts.cpp             # 2. UTS construction: the parameters of eqs. (1), (15)-(19)
  uts_refine.cpp      #    ... edge refinement (the default UTS)
  remesh.cpp          #    ... the near-equilateral UTS: CGAL remeshing at a coarse edge
  uts_grid.cpp        #    ... and the regular grids on PN patches
  uts_reeval.cpp      #    ... re-evaluated for a moving surface
  encode.cpp          # 3.-4. quantisation to the object grid, strips, chunks, offset encoding
  encode_history.cpp  #    ... the decoder's history as the encoder indexes it (attached starts)
  uts_file.cpp        #    ... the .uts file
  cull.cpp            # 5. culling: frustum and facing
  occlusion.cpp       #    ... occlusion in two passes
  camera.cpp          # 6. scenes: camera and frame registers
  default_scene.cpp   #    ... the generated default scene
  scene.cpp           #    ... a scene prepared for the processor
  scene_json.cpp)     #    ... the scene file
target_include_directories(ptp_host PUBLIC ${PTP_INCLUDE_INTERFACE})
target_link_libraries(ptp_host PUBLIC ptp_util ptp_models glm::glm OpenMeshCore OpenSSL::Crypto nlohmann_json::nlohmann_json)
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

add_library(ptp_host STATIC
  camera.cpp
  uts.cpp
  encode.cpp
  uts_file.cpp
  mesh.cpp
  default_scene.cpp
  scene.cpp
  cull.cpp
  scene_json.cpp)
target_include_directories(ptp_host PUBLIC ${PTP_INCLUDE_INTERFACE})
target_link_libraries(ptp_host PUBLIC ptp_models glm::glm OpenMeshCore OpenSSL::Crypto nlohmann_json::nlohmann_json)

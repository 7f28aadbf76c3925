# glTF import/export tests. They need the importer library (formats/gltf).
if(NOT TARGET radm_gltf)
  return()
endif()
add_executable(radm_gltf_probe gltf_probe.c)
target_link_libraries(radm_gltf_probe PRIVATE radm_gltf)
radm_defaults(radm_gltf_probe)

# radm_gltf: glTF in and out: the importer into the scene model (radm_scene,
# scene/), the baked glTF's writer and checks, SHA-256. C++ only in the thin
# shim around tinygltf, Draco and OpenImageIO; everything else (and the
# headers) is C, meshoptimizer's decoding included (its C API). Internal and static; only what reads or writes glTF links it.
set(RADM_GLTF_SOURCES src/gltf_json.cpp src/scene_import.cpp src/meshopt_views.cpp src/meshopt_decode.c src/sha256.c
                      src/radm_ref.c src/limits.c)
add_library(radm_gltf STATIC ${RADM_GLTF_SOURCES})
target_include_directories(radm_gltf PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(radm_gltf PUBLIC radm_scene radm_container PRIVATE TinyGLTF::TinyGLTF draco::draco
                      meshoptimizer::meshoptimizer PkgConfig::OIIO nlohmann_json::nlohmann_json m)
radm_defaults(radm_gltf)

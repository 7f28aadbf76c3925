# radm_gltf: glTF in and out. C++ only in the thin shim around tinygltf,
# Draco and OpenImageIO; everything else (and the header) is C.
set(RADM_GLTF_SOURCES src/gltf_json.cpp src/scene.c src/scene_import.cpp src/sha256.c src/radm_ref.c src/limits.c)
add_library(radm_gltf STATIC ${RADM_GLTF_SOURCES})
# radm/light.h: the one light type, installed with the runtime (types only)
target_include_directories(radm_gltf PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include ${PROJECT_SOURCE_DIR}/runtime/include)
target_link_libraries(radm_gltf PUBLIC radm_container PRIVATE TinyGLTF::TinyGLTF draco::draco
                      PkgConfig::OIIO nlohmann_json::nlohmann_json m)
radm_defaults(radm_gltf)

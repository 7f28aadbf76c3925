# radm_gltf: glTF in and out. C++ only in the thin shim around tinygltf,
# Draco and OpenImageIO; everything else (and the header) is C.
file(GLOB RADM_GLTF_SOURCES CONFIGURE_DEPENDS
  ${CMAKE_CURRENT_SOURCE_DIR}/src/*.c ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
if(RADM_GLTF_SOURCES)
  add_library(radm_gltf STATIC ${RADM_GLTF_SOURCES})
  target_include_directories(radm_gltf PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
  target_link_libraries(radm_gltf PUBLIC radm_container PRIVATE TinyGLTF::TinyGLTF draco::draco
                        PkgConfig::OIIO nlohmann_json::nlohmann_json m)
  radm_defaults(radm_gltf)
endif()

# radm_scene: the scene model (radm_scene.h): world-space triangles,
# materials with their textures and cut-outs, lights, cameras, and the C
# lookups on them (albedo, emission, solidity). The glTF importer
# (formats/gltf, radm_gltf) fills it; the bake, the ray tracer and the
# renderers read it and link this alone. Internal and static, never
# installed; C only. The lights are radm/light.h, the runtime's installed
# type (types only: nothing of the runtime library is linked).
add_library(radm_scene STATIC src/scene.c)
target_include_directories(radm_scene PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                           ${PROJECT_SOURCE_DIR}/runtime/include)
target_link_libraries(radm_scene PUBLIC radm_container PRIVATE m)
radm_defaults(radm_scene)

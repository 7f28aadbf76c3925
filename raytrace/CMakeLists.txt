# radm_raytrace: the one Embree 3 scene of a radm_scene's triangles (the
# device, the scene, the cut-out filter) and its first-hit and occlusion
# queries, for the bake (in voxel units) and the renderers (in world units).
# Internal and static, never installed; its include folder holds
# radm_raytrace.h alone.
add_library(radm_raytrace STATIC src/raytrace.c)
target_include_directories(radm_raytrace PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(radm_raytrace PUBLIC radm_scene embree)
radm_defaults(radm_raytrace)

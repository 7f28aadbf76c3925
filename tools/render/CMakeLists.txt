# radm_render: the ray-cast display of a baked scene and the path tracer
# (Embree 3, through radm_raytrace) over the scene model (radm_scene); the
# glTF importer's library (radm_gltf) only for the baked glTF's .radm
# (baked.c). The GL backend of `radm render` uses the runtime's GL path
# through the headless context of tools/glcontext.
set(RADM_RENDER_SOURCES src/baked.c src/compare.c src/patchcmp.c src/patchref.c src/pathtrace.c src/rt.c
    src/transfer_eval.c)
add_library(radm_render STATIC ${RADM_RENDER_SOURCES})
target_include_directories(radm_render PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(radm_render PUBLIC radm_container radm_runtime radm_scene
                      PRIVATE radm_gltf radm_bake radm_raytrace Threads::Threads m)
if(TARGET radm_runtime_gl)
  target_link_libraries(radm_render PUBLIC radm_runtime_gl)
endif()
radm_defaults(radm_render)
if(TARGET radm_runtime_gl)
  target_compile_definitions(radm_render PRIVATE RADM_RENDER_HAVE_RUNTIME=1)
endif()
# The headless EGL context of the tools (tools/CMakeLists.txt), so
# `radm render --backend gl` can make one.
if(TARGET radm_gl_context)
  target_link_libraries(radm_render PUBLIC radm_gl_context)
  target_compile_definitions(radm_render PUBLIC RADM_RENDER_HAVE_GL_CONTEXT=1)
endif()

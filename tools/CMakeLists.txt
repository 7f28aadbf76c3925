# The headless EGL context of the tools and tests (the runtime library never
# makes contexts: engines pass their own getProcAddress).
if(TARGET radm_runtime_gl AND TARGET PkgConfig::EGL)
  add_library(radm_gl_context STATIC radm/gl_context.c)
  target_include_directories(radm_gl_context PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/radm)
  target_link_libraries(radm_gl_context PUBLIC radm_container PkgConfig::EGL)
  radm_defaults(radm_gl_context)
endif()
add_subdirectory(render)     # radm_render: ray-cast display and the path tracer (Embree)
add_subdirectory(report)     # radm_report: variants, classical baseline, plots
add_subdirectory(bench)      # radm_synth: synthetic .radm files for radm bench and the tests
add_subdirectory(radm)
add_subdirectory(scenegen)   # radm-scenegen: the generated test scenes

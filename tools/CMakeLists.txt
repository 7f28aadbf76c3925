# The headless EGL context of the tools and tests (tools/glcontext).
if(TARGET radm_runtime_gl AND TARGET PkgConfig::EGL)
  add_subdirectory(glcontext)
endif()
add_subdirectory(render)     # radm_render: ray-cast display and the path tracer (Embree)
add_subdirectory(report)     # radm_report: variants, classical baseline, plots
add_subdirectory(bench)      # radm_synth: synthetic .radm files for radm bench and the tests
add_subdirectory(radm)
add_subdirectory(scenegen)   # radm-scenegen: the generated test scenes

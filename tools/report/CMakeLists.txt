# radm_report: the evidence behind `radm report` and `radm demo`: the
# classical baseline (CPU OpenBLAS and GL), the variant runner and the
# report writer, and a small raster plotter with its own bitmap font.
# The variant runner (run/) runs the bake pipeline of bake/ (radm_pipeline.h).
set(RADM_REPORT_SOURCES src/classical_cpu.c src/classical_gl.c src/figures.c src/font.c src/plot.c
  src/report_util.c src/report_write.c run/report_run.c)
add_library(radm_report STATIC ${RADM_REPORT_SOURCES})
target_include_directories(radm_report PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                           PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
# Its headers need the container's types alone; what the sources use is
# private: the bake pipeline and its reference solver, the scene model (not
# the glTF importer: the caller loads the scene), the renderer, images, the
# CPU runtime, OpenBLAS.
target_link_libraries(radm_report PUBLIC radm_container
                      PRIVATE radm_bake radm_scene radm_render radm_image radm_runtime
                      PkgConfig::OPENBLAS Threads::Threads m)
# The GL rows (the classical baseline on GL, the GL runtime's variants): the
# GL runtime, the headless EGL context (tools/glcontext) and libepoxy, when
# the tree builds them.
if(TARGET radm_runtime_gl AND TARGET radm_gl_context AND TARGET PkgConfig::EPOXY)
  target_link_libraries(radm_report PRIVATE radm_runtime_gl radm_gl_context PkgConfig::EPOXY)
  target_compile_definitions(radm_report PRIVATE RADM_REPORT_HAVE_GL=1)
endif()
radm_defaults(radm_report)

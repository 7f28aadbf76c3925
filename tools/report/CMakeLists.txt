# radm_report: the evidence behind `radm report` and `radm demo`: the
# classical baseline (CPU OpenBLAS and GL), the variant runner and the
# report writer, and a small raster plotter with its own bitmap font.
# The variant runner (run/) runs the bake pipeline of bake/ (radm/pipeline.h).
set(RADM_REPORT_SOURCES src/classical_cpu.c src/classical_gl.c src/figures.c src/font.c src/plot.c
  src/report_util.c src/report_write.c run/report_run.c)
add_library(radm_report STATIC ${RADM_REPORT_SOURCES})
target_include_directories(radm_report PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                           PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(radm_report PUBLIC radm_container PRIVATE PkgConfig::OPENBLAS Threads::Threads m)
foreach(lib radm_render radm_image radm_runtime radm_runtime_gl radm_bake radm_gltf)
  if(TARGET ${lib})
    target_link_libraries(radm_report PUBLIC ${lib})
  endif()
endforeach()
if(TARGET PkgConfig::EPOXY)
  target_link_libraries(radm_report PUBLIC PkgConfig::EPOXY)
endif()
if(TARGET PkgConfig::EGL)
  target_link_libraries(radm_report PUBLIC PkgConfig::EGL)
endif()
# The headless GL context (tools/radm/gl_context.c): its own target when the
# tree has one, else radm_render carries it (RADM_RENDER_HAVE_GL_CONTEXT).
if(TARGET radm_gl_context AND TARGET PkgConfig::EPOXY)
  target_link_libraries(radm_report PUBLIC radm_gl_context)
  target_compile_definitions(radm_report PRIVATE RADM_REPORT_HAVE_GL=1)
endif()
radm_defaults(radm_report)

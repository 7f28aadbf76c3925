# Render tests: the path tracer (known answers, determinism, noise estimate),
# image files (PNG/EXR round trips through OpenImageIO), and the `radm
# pathtrace` / `radm render` commands as a user runs them.
if(TARGET radm_render AND TARGET radm_image AND TARGET radm_test_scenes)
  radm_add_test(render_pathtrace SOURCES test_render_pathtrace.c
                LIBS radm_render radm_test_scenes LABELS render TIMEOUT 300)
  target_include_directories(render_pathtrace PRIVATE ${PROJECT_SOURCE_DIR}/tests/bake)
endif()
if(TARGET radm_image)
  radm_add_test(render_image_io SOURCES test_render_image_io.c LIBS radm_image LABELS render)
endif()

if(TARGET radm_image)
  add_executable(radm_test_imgdiff imgdiff.c)
  target_link_libraries(radm_test_imgdiff PRIVATE radm_image radm_container m)
  radm_defaults(radm_test_imgdiff)
endif()

# The commands end to end (render_cli.cmake).
if(TARGET radm_tool AND TARGET radm_test_imgdiff)
  set(RADM_RENDER_CLI -DRADM=$<TARGET_FILE:radm_tool> -DIMGDIFF=$<TARGET_FILE:radm_test_imgdiff>
      -DSCENE=${PROJECT_SOURCE_DIR}/examples/cornell/cornell.gltf
      -DBAKE_REFERENCE=${RADM_TEST_DATA}/render/cornell-bake-64.exr)
  add_test(NAME render_cli_pathtrace COMMAND ${CMAKE_COMMAND} ${RADM_RENDER_CLI} -DPART=pathtrace
           -DWORK=${CMAKE_CURRENT_BINARY_DIR}/cli_pathtrace -P ${CMAKE_CURRENT_SOURCE_DIR}/render_cli.cmake)
  set_tests_properties(render_cli_pathtrace PROPERTIES LABELS render TIMEOUT 300)
  if(TRUE)
    add_test(NAME render_cli_baked COMMAND ${CMAKE_COMMAND} ${RADM_RENDER_CLI} -DPART=render
             -DWORK=${CMAKE_CURRENT_BINARY_DIR}/cli_render -P ${CMAKE_CURRENT_SOURCE_DIR}/render_cli.cmake)
    set_tests_properties(render_cli_baked PROPERTIES LABELS render TIMEOUT 300)
    if(TARGET PkgConfig::EGL)
      add_test(NAME render_cli_gl COMMAND ${CMAKE_COMMAND} ${RADM_RENDER_CLI} -DPART=gl
               -DWORK=${CMAKE_CURRENT_BINARY_DIR}/cli_gl -P ${CMAKE_CURRENT_SOURCE_DIR}/render_cli.cmake)
      # Mesa's software rasteriser through EGL's surfaceless platform: what CI has.
      set_tests_properties(render_cli_gl PROPERTIES LABELS "render;gl" TIMEOUT 300
                           ENVIRONMENT "LIBGL_ALWAYS_SOFTWARE=1;EGL_PLATFORM=surfaceless")
    endif()
  endif()
endif()

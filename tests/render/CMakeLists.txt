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

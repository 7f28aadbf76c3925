# `radm view` under a virtual X server (xvfb-run, Debian xvfb + xauth) with
# Mesa's llvmpipe: screenshots of the baked Cornell box (the cornell_baked
# fixture of tests/fixtures). Where xvfb-run is missing: a failure under
# CI=true, "Skipped" (exit 77) elsewhere.
if(NOT TARGET radm_tool OR NOT TARGET radm_image OR NOT TARGET PkgConfig::GLFW)
  return()
endif()
find_program(RADM_XVFB_RUN xvfb-run)
set(xvfb "${RADM_XVFB_RUN}")
if(NOT RADM_XVFB_RUN)
  set(xvfb "")
endif()
radm_add_test(view_screenshot SOURCES test_view.c LIBS radm_image radm_container LABELS view TIMEOUT 300)
target_compile_definitions(view_screenshot PRIVATE
  RADM_VIEW_TOOL="$<TARGET_FILE:radm_tool>" RADM_VIEW_XVFB_RUN="${xvfb}"
  RADM_VIEW_SCENE="${RADM_FIXTURE_DIR}/cornell.gltf")
add_dependencies(view_screenshot radm_tool)
# ASAN_OPTIONS (sanitizer builds only): Mesa's GLX path leaks 112 bytes in
# two blocks whose allocation frames have no frame pointers (LeakSanitizer
# shows them unsymbolised, so no suppression can name them); radm's own
# allocations were checked leak-free by hand (see the commit). The rest of
# AddressSanitizer and UBSan stays on.
set_tests_properties(view_screenshot PROPERTIES
  FIXTURES_REQUIRED cornell_baked SKIP_RETURN_CODE 77
  ENVIRONMENT "LIBGL_ALWAYS_SOFTWARE=1;ASAN_OPTIONS=detect_leaks=0")

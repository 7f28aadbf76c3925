# Report tests: the classical baseline against the transfer it must equal,
# the plotter's PNGs, `radm report --quick` and `radm demo` end to end.
if(NOT TARGET radm_report)
  return()
endif()
radm_add_test(report_plot SOURCES test_report_plot.c LIBS radm_report radm_image LABELS report)
# The classical baseline on the CPU and on GL (a headless context of its own).
if(TARGET radm_bake AND TARGET radm_gltf AND TARGET radm_gl_context)
  radm_add_test(report_classical SOURCES test_report_classical.c
                LIBS radm_report radm_bake radm_gltf radm_gl_context radm_container Threads::Threads
                LABELS report TIMEOUT 300)
  set_tests_properties(report_classical PROPERTIES
                       ENVIRONMENT "LIBGL_ALWAYS_SOFTWARE=1;EGL_PLATFORM=surfaceless")
endif()
if(TARGET radm_tool)
  add_test(NAME report_cli COMMAND ${CMAKE_COMMAND} -DRADM=$<TARGET_FILE:radm_tool>
           -DSCENE=${PROJECT_SOURCE_DIR}/examples/cornell/cornell.gltf
           -DOUT=${CMAKE_CURRENT_BINARY_DIR}/report-quick
           -P ${CMAKE_CURRENT_SOURCE_DIR}/report_cli.cmake)
  set_tests_properties(report_cli PROPERTIES LABELS "report;slow" TIMEOUT 180
                       ENVIRONMENT "LIBGL_ALWAYS_SOFTWARE=1;EGL_PLATFORM=surfaceless")
  add_test(NAME demo_cli COMMAND ${CMAKE_COMMAND} -DRADM=$<TARGET_FILE:radm_tool>
           -DOUT=${CMAKE_CURRENT_BINARY_DIR}/demo-quick -P ${CMAKE_CURRENT_SOURCE_DIR}/demo_cli.cmake)
  set_tests_properties(demo_cli PROPERTIES LABELS "report;slow" TIMEOUT 300
                       ENVIRONMENT "LIBGL_ALWAYS_SOFTWARE=1;EGL_PLATFORM=surfaceless")
endif()

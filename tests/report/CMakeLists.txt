# Report tests: the classical baseline against the transfer it must equal,
# the plotter's PNGs, and `radm report --quick` end to end.
if(NOT TARGET radm_report)
  return()
endif()
radm_add_test(report_plot SOURCES test_report_plot.c LIBS radm_report radm_image LABELS report)
if(TARGET radm_bake AND TARGET radm_gltf)
  radm_add_test(report_classical SOURCES test_report_classical.c
                LIBS radm_report radm_bake radm_gltf radm Threads::Threads LABELS report TIMEOUT 300)
  set_tests_properties(report_classical PROPERTIES
                       ENVIRONMENT "LIBGL_ALWAYS_SOFTWARE=1;EGL_PLATFORM=surfaceless")
endif()

# The .radm container: round trip, truncation, bit flips, absurd sizes, golden
# files, the reference decoder, the CLI verdicts, and the fuzz-input replay.
add_library(radm_container_testkit STATIC synth.c golden.c)
target_link_libraries(radm_container_testkit PUBLIC radm_container radm_synth)
radm_defaults(radm_container_testkit)

radm_add_test(test_container SOURCES test_container.c LIBS radm_container_testkit radm_container LABELS container)
radm_add_test(test_container_golden SOURCES test_container_golden.c LIBS radm_container_testkit radm_container LABELS container)

# Writes tests/data/radm/: radm_container_gen_golden ${RADM_TEST_DATA}/radm
add_executable(radm_container_gen_golden gen_golden.c)
target_link_libraries(radm_container_gen_golden PRIVATE radm_container_testkit radm_container)
radm_defaults(radm_container_gen_golden)

add_executable(radm_container_fuzz_replay fuzz_replay.c ${PROJECT_SOURCE_DIR}/formats/radm/fuzz/fuzz_parse.c)
target_link_libraries(radm_container_fuzz_replay PRIVATE radm_container)
radm_defaults(radm_container_fuzz_replay)
add_test(NAME container_fuzz_replay
         COMMAND radm_container_fuzz_replay ${PROJECT_SOURCE_DIR}/formats/radm/fuzz/seeds
                 ${PROJECT_SOURCE_DIR}/formats/radm/fuzz/crashes ${RADM_TEST_DATA}/radm)
set_tests_properties(container_fuzz_replay PROPERTIES LABELS container)

# The reference decoder (Python 3, standard library only) against the library.
radm_add_test(test_container_reference SOURCES test_container_reference.c
              LIBS radm_container_testkit radm_container LABELS container)
target_compile_definitions(test_container_reference PRIVATE
  RADM_PYTHON="${Python3_EXECUTABLE}"
  RADM_REFERENCE="${PROJECT_SOURCE_DIR}/formats/radm/reference/radm_ref.py")
if(RADM_FIXTURE_DIR)
  set_tests_properties(test_container_reference PROPERTIES FIXTURES_REQUIRED cornell_small
    ENVIRONMENT "RADM_REFERENCE_TEST_FILE=${RADM_FIXTURE_DIR}/cornell-small.radm")
endif()
# The reference's own verdict on every golden file (0 valid, 1 rejected).
file(GLOB RADM_GOLDEN_FILES CONFIGURE_DEPENDS ${RADM_TEST_DATA}/radm/*.radm)
foreach(f ${RADM_GOLDEN_FILES})
  get_filename_component(stem ${f} NAME_WE)
  set(want 1)
  if(stem MATCHES "^valid_|^worked_example")
    set(want 0)
  endif()
  add_test(NAME container_ref_verdict_${stem}
           COMMAND ${CMAKE_COMMAND} -DCMD=${Python3_EXECUTABLE}
                   -DARGS=${PROJECT_SOURCE_DIR}/formats/radm/reference/radm_ref.py|check|${f}
                   -DWANT=${want} -P ${CMAKE_CURRENT_SOURCE_DIR}/expect_exit.cmake)
  set_tests_properties(container_ref_verdict_${stem} PROPERTIES LABELS container)
endforeach()

# `radm validate` exit codes on the golden files, and `radm info --json`.
if(TARGET radm_tool)
  file(GLOB RADM_GOLDEN_FILES CONFIGURE_DEPENDS ${RADM_TEST_DATA}/radm/*.radm)
  foreach(f ${RADM_GOLDEN_FILES})
    get_filename_component(stem ${f} NAME_WE)
    set(want 1)
    if(stem MATCHES "^valid_|^worked_example")
      set(want 0)
    endif()
    add_test(NAME container_validate_${stem}
             COMMAND ${CMAKE_COMMAND} -DCMD=$<TARGET_FILE:radm_tool> -DARGS=validate|${f}
                     -DWANT=${want} -P ${CMAKE_CURRENT_SOURCE_DIR}/expect_exit.cmake)
    set_tests_properties(container_validate_${stem} PROPERTIES LABELS container)
  endforeach()
  add_test(NAME container_validate_json
           COMMAND ${CMAKE_COMMAND} -DCMD=$<TARGET_FILE:radm_tool>
                   -DARGS=validate|--json|${RADM_TEST_DATA}/radm/valid_rgb.radm|${RADM_TEST_DATA}/radm/patch_unsorted.radm
                   -DWANT=1 -DEXPECT=\"where\":\"spec.6.2..section.PTCH.*\"valid\":false
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/expect_exit.cmake)
  add_test(NAME container_info_json
           COMMAND ${CMAKE_COMMAND} -DCMD=$<TARGET_FILE:radm_tool>
                   -DARGS=info|--json|${RADM_TEST_DATA}/radm/valid_rgb.radm
                   -DWANT=0 -DEXPECT=\"file_bytes\":7680.*\"patches\":40.*\"channels\":3,\"bounces\":3.*\"sections\":.*\"name\":\"META\"
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/expect_exit.cmake)
  set_tests_properties(container_validate_json container_info_json PROPERTIES LABELS container)
endif()

# Parse/validate throughput (not a test): radm_container_bench_parse [MiB]
add_executable(radm_container_bench_parse bench_parse.c)
target_link_libraries(radm_container_bench_parse PRIVATE radm_container_testkit radm_container)
radm_defaults(radm_container_bench_parse)

# SPEC.md's appendix is the worked example file, byte for byte.
add_test(NAME spec_worked_example_dump
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/spec_dump.py
                 ${PROJECT_SOURCE_DIR}/formats/radm/SPEC.md ${RADM_TEST_DATA}/radm/worked_example.radm)
set_tests_properties(spec_worked_example_dump PROPERTIES LABELS container)

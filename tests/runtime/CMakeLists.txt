# Runtime tests: the CPU runtime against the container's entry decode, the GL
# runtime against the CPU one under Mesa llvmpipe (headless EGL), and the
# benchmarks (label "bench": run them by hand, see docs/BENCHMARKS.md).
radm_add_test(runtime_cpu SOURCES test_runtime_cpu.c LIBS radm_runtime radm_synth radm_container Threads::Threads)
target_include_directories(runtime_cpu PRIVATE ${PROJECT_SOURCE_DIR}/runtime/src) # volume_faces.h
# the face lists are hidden in the library: the test compiles its own copy
target_sources(runtime_cpu PRIVATE $<TARGET_OBJECTS:radm_runtime_shared>)
# The same program on the portable kernel (the AVX2 one is the default where the CPU has it).
add_test(NAME runtime_cpu_portable COMMAND runtime_cpu)
set_tests_properties(runtime_cpu_portable PROPERTIES ENVIRONMENT "RADM_TEST_PORTABLE=1")
if(RADM_FIXTURE_DIR)
  set_tests_properties(runtime_cpu runtime_cpu_portable PROPERTIES FIXTURES_REQUIRED cornell_baked)
  set_property(TEST runtime_cpu APPEND PROPERTY ENVIRONMENT "RADM_RUNTIME_TEST_FILES=${RADM_FIXTURE_DIR}/cornell.radm")
  set_property(TEST runtime_cpu_portable APPEND PROPERTY ENVIRONMENT "RADM_RUNTIME_TEST_FILES=${RADM_FIXTURE_DIR}/cornell.radm")
endif()

# Tests of the runtime's internals (declared in runtime/src/runtime_internal.h,
# hidden in the library): the program compiles the runtime's sources in.
function(radm_runtime_internal_test name source)
  radm_add_test(${name}
                SOURCES ${source} ${PROJECT_SOURCE_DIR}/runtime/src/direct.c
                        ${PROJECT_SOURCE_DIR}/runtime/src/runtime.c ${PROJECT_SOURCE_DIR}/runtime/src/volume.c
                        $<TARGET_OBJECTS:radm_runtime_shared>
                LIBS radm_container Threads::Threads LABELS runtime)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/runtime/src ${PROJECT_SOURCE_DIR}/runtime/include)
endfunction()
# The direct-light helper's fast shadow march against a plain one on random
# grids (radm_direct_plain_).
radm_runtime_internal_test(runtime_direct_march test_direct_march.c)
# The receivers' per-frame gather (its AVX2 and FMA loop and the plain one,
# radm_volume_portable_) against float64.
radm_runtime_internal_test(runtime_volume_gather test_volume_gather.c)

if(TARGET radm_runtime_gl AND TARGET radm_gl_context AND TARGET PkgConfig::EPOXY)
  radm_add_test(runtime_gl SOURCES test_runtime_gl.c
                LIBS radm_runtime_gl radm_runtime radm_synth radm_container radm_gl_context PkgConfig::EPOXY Threads::Threads
                LABELS gl TIMEOUT 300)
  # Mesa's software rasteriser through EGL's surfaceless platform: what CI has.
  set_tests_properties(runtime_gl PROPERTIES ENVIRONMENT "LIBGL_ALWAYS_SOFTWARE=1;EGL_PLATFORM=surfaceless")
  # and on the baked Cornell box (GL and CPU within 1e-3 there)
  if(RADM_FIXTURE_DIR)
    set_tests_properties(runtime_gl PROPERTIES FIXTURES_REQUIRED cornell_baked
      ENVIRONMENT "LIBGL_ALWAYS_SOFTWARE=1;EGL_PLATFORM=surfaceless;RADM_RUNTIME_TEST_FILES=${RADM_FIXTURE_DIR}/cornell.radm")
  endif()
endif()

# The GL runtime against a classical GL solver, and the irradiance volume's
# cost (docs/BENCHMARKS.md; the CPU runtime's benchmark is `radm bench runtime`).
if(TARGET radm_report AND TARGET radm_runtime_gl AND TARGET radm_gl_context AND TARGET PkgConfig::EPOXY)
  add_executable(radm_bench_gl bench_gl.c)
  target_link_libraries(radm_bench_gl PRIVATE radm_runtime_gl radm_runtime radm_synth radm_container radm_gl_context radm_report PkgConfig::EPOXY Threads::Threads m)
  radm_defaults(radm_bench_gl)
  add_executable(radm_bench_volume bench_volume.c)
  target_link_libraries(radm_bench_volume PRIVATE radm_runtime_gl radm_runtime radm_container radm_gl_context PkgConfig::EPOXY m)
  radm_defaults(radm_bench_volume)
endif()

# The error of a GPU whose BC1 rule is not the file's (docs/BENCHMARKS.md,
# "BC1 decoder rules"); as a test on the baked box: the file's own rule gives
# exactly its frame, every other a difference.
add_executable(radm_bench_direct bench_direct.c)
target_link_libraries(radm_bench_direct PRIVATE radm_runtime radm_container)
radm_defaults(radm_bench_direct)

add_executable(radm_bench_rules bench_rules.c)
target_link_libraries(radm_bench_rules PRIVATE radm_runtime radm_container m)
radm_defaults(radm_bench_rules)
if(RADM_FIXTURE_DIR)
  add_test(NAME runtime_rule_pairs COMMAND radm_bench_rules --check ${RADM_FIXTURE_DIR}/cornell.radm)
  set_tests_properties(runtime_rule_pairs PROPERTIES FIXTURES_REQUIRED cornell_baked LABELS runtime)
endif()

# `radm bench runtime`, small (bench_cli.cmake); synth_write makes the file
# over its patch limit.
if(TARGET radm_tool)
  add_executable(radm_synth_write synth_write.c)
  target_link_libraries(radm_synth_write PRIVATE radm_synth radm_container)
  radm_defaults(radm_synth_write)
  add_test(NAME bench_cli COMMAND ${CMAKE_COMMAND} -DRADM=$<TARGET_FILE:radm_tool>
           -DSYNTH_WRITE=$<TARGET_FILE:radm_synth_write> -DWORK=${CMAKE_CURRENT_BINARY_DIR}/bench-cli
           -DSEEDS=${PROJECT_SOURCE_DIR}/formats/radm/fuzz/seeds -DBAD=${PROJECT_SOURCE_DIR}/tests/data/radm
           -P ${CMAKE_CURRENT_SOURCE_DIR}/bench_cli.cmake)
  set_tests_properties(bench_cli PROPERTIES LABELS runtime TIMEOUT 300
                       ENVIRONMENT "LIBGL_ALWAYS_SOFTWARE=1;EGL_PLATFORM=surfaceless")
endif()

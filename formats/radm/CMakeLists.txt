# radm_container (libradm_container): the .radm container (spec: SPEC.md
# beside this file). Depends on nothing but libc and libm; installed for
# engines, shared with a soname by default (RADM_SHARED_LIBS).
set(RADM_CONTAINER_SOURCES src/bc1.c src/container.c src/entry.c src/io.c src/logcode.c src/result.c src/version.c src/writer.c)
configure_file(include/radm/version.h.in ${CMAKE_CURRENT_BINARY_DIR}/include/radm/version.h @ONLY)
radm_installed_library(radm_container container ${RADM_CONTAINER_SOURCES})
target_include_directories(radm_container PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(radm_container PRIVATE m)
install(DIRECTORY include/radm DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} PATTERN "*.in" EXCLUDE)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/include/radm/version.h DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/radm)

# libFuzzer target for the parser (clang, -DRADM_FUZZ=ON); the saved inputs
# are replayed under ctest by tests/container (test container_fuzz_replay_corpus).
if(RADM_FUZZ)
  add_executable(radm_fuzz_parse fuzz/fuzz_parse.c)
  target_link_libraries(radm_fuzz_parse PRIVATE radm_container)
  target_compile_options(radm_fuzz_parse PRIVATE -fsanitize=fuzzer)
  target_link_options(radm_fuzz_parse PRIVATE -fsanitize=fuzzer)
  radm_defaults(radm_fuzz_parse)
endif()

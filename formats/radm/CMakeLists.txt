# libradm: the .radm container (spec: SPEC.md beside this file).
# Depends on nothing but libc (and libm); installed for engines.
file(GLOB RADM_CONTAINER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.c)
add_library(radm ${RADM_CONTAINER_SOURCES})
target_include_directories(radm PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(radm PRIVATE m)
radm_defaults(radm)
install(TARGETS radm EXPORT radmTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/radm DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})

# libFuzzer target for the parser (clang, -DRADM_FUZZ=ON); the saved inputs
# are replayed under ctest by tests/container (test container_fuzz_replay_corpus).
if(RADM_FUZZ)
  add_executable(radm_fuzz_parse fuzz/fuzz_parse.c)
  target_link_libraries(radm_fuzz_parse PRIVATE radm)
  target_compile_options(radm_fuzz_parse PRIVATE -fsanitize=fuzzer)
  target_link_options(radm_fuzz_parse PRIVATE -fsanitize=fuzzer)
  radm_defaults(radm_fuzz_parse)
endif()

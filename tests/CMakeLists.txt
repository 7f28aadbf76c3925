# Tests: one folder per area, each with its own CMakeLists.txt; the small
# harness in harness/ gives every C test the same CHECK macros and summary.
add_library(radm_test_harness INTERFACE)
target_include_directories(radm_test_harness INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/harness)
set(RADM_TEST_DATA ${CMAKE_CURRENT_SOURCE_DIR}/data)
# Python 3 (standard library only) drives the end-to-end suites and the
# spec's reference decoder: no tests without it, rather than fewer.
find_package(Python3 COMPONENTS Interpreter)
if(NOT Python3_Interpreter_FOUND)
  message(FATAL_ERROR "radm: python3 not found (the tests need it). Install the Debian package "
                      "'python3' (apt-get install python3) or run: bash scripts/setup.sh")
endif()
set(RADM_SOURCE_ROOT ${PROJECT_SOURCE_DIR})
# Where tests/fixtures bakes the files other areas share (set before any
# area is read, so each can name them whatever the folder order).
if(TARGET radm_tool)
  set(RADM_FIXTURE_DIR ${CMAKE_CURRENT_BINARY_DIR}/fixtures)
endif()

# radm_add_test(NAME SOURCES... [LIBS ...] [LABELS ...]): a C test program
# run by ctest from the build folder, with RADM_TEST_DATA and RADM_SOURCE_ROOT
# defined for it.
function(radm_add_test name)
  cmake_parse_arguments(T "" "TIMEOUT" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE radm_test_harness ${T_LIBS} m)
  target_compile_definitions(${name} PRIVATE
    RADM_TEST_DATA="${RADM_TEST_DATA}" RADM_SOURCE_ROOT="${RADM_SOURCE_ROOT}"
    RADM_BINARY_ROOT="${PROJECT_BINARY_DIR}")
  radm_defaults(${name})
  add_test(NAME ${name} COMMAND ${name} WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  # 77: an optional tool was missing outside CI (check.h REQUIRE); under
  # CI=true the same test fails instead.
  set_tests_properties(${name} PROPERTIES SKIP_RETURN_CODE 77)
  if(T_LABELS)
    set_tests_properties(${name} PROPERTIES LABELS "${T_LABELS}")
  endif()
  if(T_TIMEOUT)
    set_tests_properties(${name} PROPERTIES TIMEOUT ${T_TIMEOUT})
  endif()
endfunction()

# One folder per area; fixtures/ holds the bakes other tests share (ctest fixtures).
foreach(dir bake bake_cli cli compress container distributed fixtures format gltf gltf_transform install render report runtime scenes
            stability view web)
  add_subdirectory(${dir})
endforeach()

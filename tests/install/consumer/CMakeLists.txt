# A consumer of radm (tests/install), the two ways a CMake project takes it:
#   find_package(radm) from an installed prefix (-DCMAKE_PREFIX_PATH=PREFIX), or
#   add_subdirectory of the source tree (-DRADM_SOURCE=...), libraries only.
# Either way it links the targets radm::container and radm::runtime.
cmake_minimum_required(VERSION 3.25)
project(radm_consumer LANGUAGES C)
if(DEFINED RADM_SOURCE)
  set(RADM_BUILD_TOOLS OFF CACHE BOOL "" FORCE)
  set(RADM_BUILD_TESTS OFF CACHE BOOL "" FORCE)
  add_subdirectory(${RADM_SOURCE} radm)
else()
  find_package(radm REQUIRED CONFIG)
  if(DEFINED RADM_EXPECT_PREFIX)
    file(REAL_PATH "${radm_DIR}" found)
    file(REAL_PATH "${RADM_EXPECT_PREFIX}" want)
    string(FIND "${found}" "${want}/" at)
    if(NOT at EQUAL 0)
      message(FATAL_ERROR "find_package(radm) found ${radm_DIR}, not the package under ${RADM_EXPECT_PREFIX}")
    endif()
  endif()
endif()
add_executable(radm_consumer main.c)
target_link_libraries(radm_consumer PRIVATE radm::runtime radm::container)

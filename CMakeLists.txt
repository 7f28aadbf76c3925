# radm: precomputed multi-bounce radiosity as a GPU-ready asset.
# Layout (see docs/ARCHITECTURE.md):
#   formats/  the .radm container library (libc only) and the glTF I/O shim
#   bake/     voxel patches, form factors, transfer, compression
#   runtime/  the CPU and OpenGL runtime (container library + GL only)
#   tools/    the `radm` command line and the scene generator
#   tests/    unit, golden, fuzz-replay and end-to-end tests
cmake_minimum_required(VERSION 3.25)
project(radm VERSION 0.1.0 LANGUAGES C CXX
        DESCRIPTION "Precomputed radiosity transfer in a compact BC1 container")

set(CMAKE_C_STANDARD 11)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

option(RADM_WERROR "Treat compiler warnings as errors" OFF)
option(RADM_BUILD_TESTS "Build the tests (ctest)" ON)
option(RADM_BUILD_TOOLS "Build the radm command line and the bake library" ON)
option(RADM_BUILD_GL "Build the OpenGL runtime library" ON)
set(RADM_SANITIZE "" CACHE STRING "Sanitizers to build with, e.g. address,undefined")
option(RADM_FUZZ "Build libFuzzer targets (needs clang)" OFF)

include(GNUInstallDirs)
include(cmake/RadmDefaults.cmake)
include(cmake/RadmDeps.cmake)

# Sanitizers apply to everything built here, through a property-free route that
# leaves the caller's global flags alone.
if(RADM_SANITIZE)
  add_compile_options(-fsanitize=${RADM_SANITIZE} -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=${RADM_SANITIZE})
endif()
if(RADM_FUZZ)
  if(NOT CMAKE_C_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "RADM_FUZZ needs clang: configure with -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ (Debian package: clang)")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

add_subdirectory(formats)
if(RADM_BUILD_GL)
  add_subdirectory(runtime)
endif()
if(RADM_BUILD_TOOLS)
  add_subdirectory(bake)
  add_subdirectory(tools)
endif()

if(RADM_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

# --- install: headers, libraries, pkg-config and the CMake package ----------
include(CMakePackageConfigHelpers)
install(EXPORT radmTargets NAMESPACE radm:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/radm)
configure_package_config_file(cmake/radmConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/radmConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/radm)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/radmConfigVersion.cmake
  COMPATIBILITY SameMajorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/radmConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/radmConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/radm)
# The .pc files name the prefix relative to where they are installed, so the
# tree stays usable after `cmake --install --prefix P` to any P.
file(RELATIVE_PATH RADM_PC_RELATIVE_PREFIX
     ${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_LIBDIR}/pkgconfig ${CMAKE_INSTALL_PREFIX})
string(REGEX REPLACE "/$" "" RADM_PC_RELATIVE_PREFIX "${RADM_PC_RELATIVE_PREFIX}")
configure_file(cmake/radm.pc.in ${CMAKE_CURRENT_BINARY_DIR}/radm.pc @ONLY)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/radm.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)
if(RADM_BUILD_GL)
  configure_file(cmake/radm-gl.pc.in ${CMAKE_CURRENT_BINARY_DIR}/radm-gl.pc @ONLY)
  install(FILES ${CMAKE_CURRENT_BINARY_DIR}/radm-gl.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)
endif()

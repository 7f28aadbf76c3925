# radm: precomputed multi-bounce radiosity as a GPU-ready asset.
# Layout (see docs/ARCHITECTURE.md):
#   formats/  the .radm container library (libc only) and the glTF I/O shim
#   scene/    the scene model (radm_scene) the importer fills and the rest reads
#   raytrace/ the one Embree scene of the imported triangles (bake and renderers)
#   bake/     voxel patches, form factors, transfer, compression
#   runtime/  the CPU and OpenGL runtime libraries (container library + GL only)
#   tools/    the `radm` command line and the scene generator
#   tests/    unit, golden, fuzz-replay and end-to-end tests
cmake_minimum_required(VERSION 3.25)
# C only: the installed libraries (container, runtimes) need nothing else;
# the tools and the bake add C++ for their thin shims (below).
project(radm VERSION 0.2.0 LANGUAGES C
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
option(RADM_SHARED_LIBS "Build the installed libraries shared (with a soname); OFF: static" ON)
set(RADM_SANITIZE "" CACHE STRING "Sanitizers to build with, e.g. address,undefined")
option(RADM_FUZZ "Build libFuzzer targets (needs clang)" OFF)

if(RADM_BUILD_TOOLS)
  enable_language(CXX) # tinygltf, Draco, OpenImageIO and libsquish shims only
elseif(RADM_BUILD_TESTS)
  message(STATUS "radm: RADM_BUILD_TOOLS=OFF, so no tests (they drive the radm command)")
  set(RADM_BUILD_TESTS OFF)
endif()

include(GNUInstallDirs)
# Installed executables find the shared libraries of their own prefix
# wherever it is moved ($ORIGIN: bin/ and libexec/radm/ beside lib/).
set(CMAKE_INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR};$ORIGIN/../../${CMAKE_INSTALL_LIBDIR}")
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
add_subdirectory(runtime)
if(RADM_BUILD_TOOLS)
  add_subdirectory(scene)
  add_subdirectory(raytrace)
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
# The soname changes with every minor version while the major one is 0
# (lib*.so.0.MINOR), so the package accepts only the same 0.MINOR then.
if(PROJECT_VERSION_MAJOR EQUAL 0)
  set(radm_compat SameMinorVersion)
else()
  set(radm_compat SameMajorVersion)
endif()
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/radmConfigVersion.cmake
  COMPATIBILITY ${radm_compat})
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/radmConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/radmConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/radm)
# The .pc files name the prefix relative to where they are installed, so the
# tree stays usable after `cmake --install --prefix P` to any P.
file(RELATIVE_PATH RADM_PC_RELATIVE_PREFIX
     ${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_LIBDIR}/pkgconfig ${CMAKE_INSTALL_PREFIX})
string(REGEX REPLACE "/$" "" RADM_PC_RELATIVE_PREFIX "${RADM_PC_RELATIVE_PREFIX}")
# Shared libraries carry their own dependencies (libm, libpthread); static
# ones name them in Libs so that `pkg-config --libs` alone links either way.
if(RADM_SHARED_LIBS)
  set(RADM_PC_PRIVATE_M "Libs.private: -lm")
  set(RADM_PC_PRIVATE_M_THREADS "Libs.private: -lm -lpthread")
  set(RADM_PC_LIBS_M "")
  set(RADM_PC_LIBS_M_THREADS "")
else()
  set(RADM_PC_PRIVATE_M "")
  set(RADM_PC_PRIVATE_M_THREADS "")
  set(RADM_PC_LIBS_M " -lm")
  set(RADM_PC_LIBS_M_THREADS " -lm -lpthread")
endif()
set(RADM_PC_FILES radm-container radm-runtime)
if(RADM_BUILD_GL)
  list(APPEND RADM_PC_FILES radm-runtime-gl)
endif()
foreach(pc ${RADM_PC_FILES})
  configure_file(cmake/${pc}.pc.in ${CMAKE_CURRENT_BINARY_DIR}/${pc}.pc @ONLY)
  install(FILES ${CMAKE_CURRENT_BINARY_DIR}/${pc}.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)
endforeach()

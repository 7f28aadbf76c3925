# The install tree (docs/CLI.md, "Build and install"): `cmake --install` into a fresh prefix has
# bin/radm, the headers, the three libraries, their .pc files and the CMake package, and a small
# program outside the project builds and runs against it, once through
# find_package(radm) and once through pkg-config.
if(NOT TARGET radm_tool)
  return()
endif()
set(extra "")
if(RADM_SANITIZE)
  string(APPEND extra " -fsanitize=${RADM_SANITIZE}")
endif()
if(RADM_FUZZ)
  string(APPEND extra " -fsanitize=fuzzer-no-link")
endif()
add_test(NAME install_tree
         COMMAND ${CMAKE_COMMAND}
           -DBUILD_DIR=${PROJECT_BINARY_DIR}
           -DPREFIX=${CMAKE_CURRENT_BINARY_DIR}/prefix
           -DWORK=${CMAKE_CURRENT_BINARY_DIR}/consumers
           -DCONSUMER=${CMAKE_CURRENT_SOURCE_DIR}/consumer
           -DCC=${CMAKE_C_COMPILER}
           -DGENERATOR=${CMAKE_GENERATOR}
           "-DEXTRA_FLAGS=${extra}"
           -P ${CMAKE_CURRENT_SOURCE_DIR}/install_check.cmake)
set_tests_properties(install_tree PROPERTIES LABELS install TIMEOUT 300)

# An engine reads radm-runtime.pc with plain pkg-config; after `--prefix P` it must
# still point into P (the .pc has to be relocatable, not name the prefix of
# configure time).
add_test(NAME install_pkgconfig_relocatable
         COMMAND ${CMAKE_COMMAND}
           -DBUILD_DIR=${PROJECT_BINARY_DIR}
           -DPREFIX=${CMAKE_CURRENT_BINARY_DIR}/prefix-pc
           -DWORK=${CMAKE_CURRENT_BINARY_DIR}/consumer-pc
           -DCONSUMER=${CMAKE_CURRENT_SOURCE_DIR}/consumer
           -DCC=${CMAKE_C_COMPILER}
           -DGENERATOR=${CMAKE_GENERATOR}
           "-DEXTRA_FLAGS=${extra}"
           -DMODE=relocatable-pc
           -P ${CMAKE_CURRENT_SOURCE_DIR}/install_check.cmake)
set_tests_properties(install_pkgconfig_relocatable PROPERTIES LABELS install TIMEOUT 120)

# A project that takes radm by add_subdirectory, libraries only: C only (no
# C++ compiler named), the aliases radm::container and radm::runtime, and
# that build's install with plain pkg-config.
add_test(NAME install_subdirectory_c_only
         COMMAND ${CMAKE_COMMAND}
           -DBUILD_DIR=${PROJECT_BINARY_DIR}
           -DPREFIX=${CMAKE_CURRENT_BINARY_DIR}/prefix-sub
           -DWORK=${CMAKE_CURRENT_BINARY_DIR}/consumer-sub
           -DCONSUMER=${CMAKE_CURRENT_SOURCE_DIR}/consumer
           -DSOURCE=${PROJECT_SOURCE_DIR}
           -DCC=${CMAKE_C_COMPILER}
           -DGENERATOR=${CMAKE_GENERATOR}
           "-DEXTRA_FLAGS=${extra}"
           -DMODE=subdirectory
           -P ${CMAKE_CURRENT_SOURCE_DIR}/install_check.cmake)
set_tests_properties(install_subdirectory_c_only PROPERTIES LABELS install TIMEOUT 300)

# The engine example (examples/engine/, docs/ENGINE.md) built against an
# installed prefix by pkg-config alone and run headless under llvmpipe: 300
# frames of a moving light through the GL runtime, checked against the CPU
# runtime, on a file for llvmpipe's BC1 rule and one for another rule.
if(RADM_FIXTURE_DIR AND TARGET radm_runtime_gl)
  add_test(NAME install_engine_example
           COMMAND ${CMAKE_COMMAND}
             -DBUILD_DIR=${PROJECT_BINARY_DIR}
             -DPREFIX=${CMAKE_CURRENT_BINARY_DIR}/prefix-engine
             -DWORK=${CMAKE_CURRENT_BINARY_DIR}/engine
             -DCONSUMER=${CMAKE_CURRENT_SOURCE_DIR}/consumer
             -DSOURCE=${PROJECT_SOURCE_DIR}
             -DCC=${CMAKE_C_COMPILER}
             -DGENERATOR=${CMAKE_GENERATOR}
             "-DEXTRA_FLAGS=${extra}"
             "-DFILES=${RADM_FIXTURE_DIR}/cornell.radm|${RADM_FIXTURE_DIR}/cornell-small.radm"
             -DMODE=engine-example
             -P ${CMAKE_CURRENT_SOURCE_DIR}/install_check.cmake)
  set_tests_properties(install_engine_example PROPERTIES LABELS "install;gl" TIMEOUT 300
    FIXTURES_REQUIRED "cornell_baked;cornell_small" ENVIRONMENT "LIBGL_ALWAYS_SOFTWARE=1;EGL_PLATFORM=surfaceless")
endif()

# Export discipline (radm/export.h): each shared library's dynamic symbols are exactly the
# RADM_API declarations of its installed headers.
if(RADM_SHARED_LIBS)
  set(_c ${PROJECT_SOURCE_DIR}/formats/radm/include/radm)
  add_test(NAME exports_container
           COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/exports.py $<TARGET_FILE:radm_container>
                   ${_c}/bc1.h ${_c}/container.h ${_c}/logcode.h ${_c}/result.h
                   ${PROJECT_BINARY_DIR}/formats/radm/include/radm/version.h)
  add_test(NAME exports_runtime
           COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/exports.py $<TARGET_FILE:radm_runtime>
                   ${PROJECT_SOURCE_DIR}/runtime/include/radm/runtime.h)
  set_tests_properties(exports_container exports_runtime PROPERTIES LABELS install)
  if(TARGET radm_runtime_gl)
    add_test(NAME exports_runtime_gl
             COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/exports.py $<TARGET_FILE:radm_runtime_gl>
                     ${PROJECT_SOURCE_DIR}/runtime/include/radm/runtime_gl.h)
    set_tests_properties(exports_runtime_gl PROPERTIES LABELS install)
  endif()
endif()

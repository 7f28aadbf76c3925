# install_check.cmake: `cmake --install` of the build into a fresh prefix,
# then the tree docs/CLI.md promises, then two consumers built against that
# prefix only: one with find_package(radm), one with pkg-config.
#
#   cmake -DBUILD_DIR=... -DPREFIX=... -DWORK=... -DCONSUMER=... -DCC=...
#         -DGENERATOR=... [-DEXTRA_FLAGS=...] [-DSOURCE=...]
#         [-DMODE=full|relocatable-pc|subdirectory] -P install_check.cmake
#
# MODE full (the default) does all of it, reading the .pc with pkgconf's
# --define-prefix; MODE relocatable-pc checks only that plain `pkg-config`
# (as an engine's build runs it, with PKG_CONFIG_PATH=PREFIX/lib/pkgconfig)
# points into PREFIX when the tree was installed with --prefix, and that
# `pkg-config --cflags --libs` alone links; MODE subdirectory builds the
# consumer with add_subdirectory(SOURCE), libraries only, with no C++
# compiler (CMAKE_CXX_COMPILER names none), then installs that build and
# links the GL runtime's example against it by pkg-config.
foreach(v BUILD_DIR PREFIX WORK CONSUMER CC GENERATOR)
  if(NOT DEFINED ${v})
    message(FATAL_ERROR "install_check.cmake: -D${v}= missing")
  endif()
endforeach()
separate_arguments(extra UNIX_COMMAND "${EXTRA_FLAGS}")
if(NOT DEFINED MODE)
  set(MODE full)
endif()

function(run what)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "${what} failed (${rc}):\n${ARGN}\n${out}\n${err}")
  endif()
  set(run_out "${out}" PARENT_SCOPE)
endfunction()

file(REMOVE_RECURSE "${PREFIX}" "${WORK}")
find_program(PKG_CONFIG pkg-config REQUIRED)

if(MODE STREQUAL "engine-example")
  # examples/engine/ against the installed prefix, with exactly the line
  # docs/ENGINE.md gives, then run headless on each -DFILES= .radm
  run("cmake --install" ${CMAKE_COMMAND} --install "${BUILD_DIR}" --prefix "${PREFIX}")
  file(GLOB pcdir "${PREFIX}/lib*/pkgconfig")
  set(ENV{PKG_CONFIG_PATH} "${pcdir}")
  run("pkg-config (engine)" ${PKG_CONFIG} --cflags --libs radm-runtime-gl radm-runtime egl)
  separate_arguments(pcflags UNIX_COMMAND "${run_out}")
  file(GLOB sources "${SOURCE}/examples/engine/*.c")
  file(MAKE_DIRECTORY "${WORK}")
  run("engine example build" ${CC} ${extra} ${sources} ${pcflags} -o "${WORK}/engine")
  file(GLOB libdir "${PREFIX}/lib*")
  set(ENV{LD_LIBRARY_PATH} "${libdir}")
  string(REPLACE "|" ";" FILES "${FILES}") # the files, |-separated (a ; would split the argument)
  foreach(f ${FILES})
    run("engine example on ${f}" "${WORK}/engine" "${f}" 300)
    message(STATUS "${run_out}")
  endforeach()
  return()
endif()

if(MODE STREQUAL "subdirectory")
  run("consumer configure (add_subdirectory, C only)" ${CMAKE_COMMAND} -S "${CONSUMER}" -B "${WORK}/sub"
      -G "${GENERATOR}" -DCMAKE_C_COMPILER=${CC} -DCMAKE_CXX_COMPILER=/nonexistent/c++
      -DCMAKE_BUILD_TYPE=Release "-DCMAKE_C_FLAGS=${EXTRA_FLAGS}" "-DCMAKE_EXE_LINKER_FLAGS=${EXTRA_FLAGS}"
      "-DCMAKE_SHARED_LINKER_FLAGS=${EXTRA_FLAGS}" -DRADM_SOURCE=${SOURCE} -DCMAKE_INSTALL_PREFIX=${PREFIX})
  run("consumer build (add_subdirectory)" ${CMAKE_COMMAND} --build "${WORK}/sub")
  run("consumer run (add_subdirectory)" "${WORK}/sub/radm_consumer")
  message(STATUS "add_subdirectory consumer: ${run_out}")
  # that libraries-only build installs the libraries, headers and .pc files
  run("cmake --install (libraries only)" ${CMAKE_COMMAND} --install "${WORK}/sub/radm" --prefix "${PREFIX}")
  file(GLOB pcdir "${PREFIX}/lib*/pkgconfig")
  set(ENV{PKG_CONFIG_PATH} "${pcdir}")
  set(ENV{PKG_CONFIG_LIBDIR} "${pcdir}")
  foreach(pc radm-container radm-runtime-gl radm-runtime)
    run("pkg-config ${pc} (libraries only)" ${PKG_CONFIG} --cflags --libs ${pc})
  endforeach()
  separate_arguments(pcflags UNIX_COMMAND "${run_out}")
  run("consumer build (libraries-only prefix, pkg-config)" ${CC} ${extra} "${CONSUMER}/main.c" -o "${WORK}/pc-lib"
      ${pcflags} -Wl,-rpath,${PREFIX}/lib)
  run("consumer run (libraries-only prefix)" "${WORK}/pc-lib")
  return()
endif()

run("cmake --install" ${CMAKE_COMMAND} --install "${BUILD_DIR}" --prefix "${PREFIX}")

if(MODE STREQUAL "relocatable-pc")
  file(GLOB pcdir "${PREFIX}/lib*/pkgconfig")
  set(ENV{PKG_CONFIG_PATH} "${pcdir}")
  set(ENV{PKG_CONFIG_LIBDIR} "${pcdir}")
  run("pkg-config radm-runtime" ${PKG_CONFIG} --cflags --libs radm-runtime)
  string(FIND "${run_out}" "${PREFIX}" at)
  if(at EQUAL -1)
    message(FATAL_ERROR "pkg-config --cflags --libs radm-runtime on a tree installed with --prefix ${PREFIX} "
            "gives '${run_out}', which points elsewhere: the .pc names the configure-time prefix. "
            "Fix: in cmake/radm-*.pc.in write prefix=\${pcfiledir}/../.. "
            "(pkgconf expands it to the .pc's folder) instead of @CMAKE_INSTALL_PREFIX@.")
  endif()
  separate_arguments(pcflags UNIX_COMMAND "${run_out}")
  file(MAKE_DIRECTORY "${WORK}")
  # exactly the documented line: nothing added after pkg-config's flags but
  # the run path (the prefix is not a system one)
  run("consumer build (plain pkg-config)" ${CC} ${extra} "${CONSUMER}/main.c" -o "${WORK}/radm_consumer" ${pcflags}
      -Wl,-rpath,${PREFIX}/lib)
  run("consumer run (plain pkg-config)" "${WORK}/radm_consumer")
  message(STATUS "plain pkg-config consumer: ${run_out}")
  # the libraries carry a soname with the version
  foreach(lib radm_container radm_runtime radm_runtime_gl)
    file(GLOB so "${PREFIX}/lib*/lib${lib}.so")
    if(NOT so)
      message(FATAL_ERROR "no ${PREFIX}/lib/lib${lib}.so")
    endif()
    run("readelf ${lib}" readelf -d ${so})
    if(NOT run_out MATCHES "Library soname: \\[lib${lib}\\.so\\.[0-9]")
      message(FATAL_ERROR "lib${lib}.so has no versioned soname:\n${run_out}")
    endif()
  endforeach()
  return()
endif()

# The tree.
set(missing "")
foreach(pattern bin/radm include/radm/result.h include/radm/version.h include/radm/runtime.h
                include/radm/runtime_gl.h lib*/libradm_container.so.* lib*/libradm_runtime.so.*
                lib*/libradm_runtime_gl.so.* lib*/pkgconfig/radm-container.pc lib*/pkgconfig/radm-runtime.pc
                lib*/pkgconfig/radm-runtime-gl.pc
                lib*/cmake/radm/radmConfig.cmake lib*/cmake/radm/radmConfigVersion.cmake
                share/radm/examples/cornell/cornell.gltf share/radm/examples/cornell/cornell.bin)
  file(GLOB found "${PREFIX}/${pattern}")
  if(NOT found)
    list(APPEND missing ${pattern})
  endif()
endforeach()
if(missing)
  file(GLOB_RECURSE tree RELATIVE "${PREFIX}" "${PREFIX}/*")
  message(FATAL_ERROR "install tree lacks: ${missing}\nit has: ${tree}")
endif()
# The package's version check: while the major version is 0 the soname
# changes with the minor one, so find_package(radm 0.MINOR+1) must refuse it.
file(GLOB version_file "${PREFIX}/lib*/cmake/radm/radmConfigVersion.cmake")
file(READ "${version_file}" version_text)
string(REGEX MATCH "set\\(PACKAGE_VERSION \"([0-9]+)\\.([0-9]+)\\.[0-9]+\"\\)" _ "${version_text}")
set(have_major ${CMAKE_MATCH_1})
set(have_minor ${CMAKE_MATCH_2})
if(have_major STREQUAL "")
  message(FATAL_ERROR "${version_file} names no PACKAGE_VERSION")
endif()
math(EXPR next_minor "${have_minor} + 1")
foreach(want "${have_major}.${have_minor}" "${have_major}.${next_minor}")
  set(PACKAGE_FIND_VERSION "${want}")
  string(REPLACE "." ";" parts "${want}")
  list(GET parts 0 PACKAGE_FIND_VERSION_MAJOR)
  list(GET parts 1 PACKAGE_FIND_VERSION_MINOR)
  set(PACKAGE_FIND_VERSION_PATCH 0)
  set(PACKAGE_FIND_VERSION_COUNT 2)
  unset(PACKAGE_VERSION_COMPATIBLE)
  include("${version_file}")
  if(want STREQUAL "${have_major}.${have_minor}")
    set(expect TRUE)
  elseif(have_major EQUAL 0)
    set(expect FALSE)
  else()
    set(expect TRUE)
  endif()
  if(NOT "${PACKAGE_VERSION_COMPATIBLE}" STREQUAL "${expect}")
    message(FATAL_ERROR "radmConfigVersion.cmake says ${PACKAGE_VERSION_COMPATIBLE} for find_package(radm ${want}) "
            "(the package is ${have_major}.${have_minor}; expected ${expect})")
  endif()
endforeach()
run("installed radm --version" "${PREFIX}/bin/radm" --version)
if(NOT run_out MATCHES "^radm [0-9]+\\.[0-9]+\\.[0-9]+")
  message(FATAL_ERROR "installed radm --version printed: ${run_out}")
endif()
# the heavy commands run libexec/radm/radm-full, which finds the prefix's
# shared libraries through its run path
run("installed radm bake --help (radm-full)" "${PREFIX}/bin/radm" bake --help)
if(NOT run_out MATCHES "usage: radm bake")
  message(FATAL_ERROR "installed radm bake --help printed: ${run_out}")
endif()
# `radm demo` takes the prefix's own copy of the built-in scene, not the
# source tree this build came from
run("installed radm demo --help" "${PREFIX}/bin/radm" demo --help)
if(NOT run_out MATCHES "the built-in scene here: ${PREFIX}/[^\n]*share/radm/examples/cornell/cornell.gltf")
  message(FATAL_ERROR "installed radm demo takes a scene outside ${PREFIX}:\n${run_out}")
endif()
file(GLOB full "${PREFIX}/libexec/radm/radm-full")
if(NOT full)
  message(FATAL_ERROR "no ${PREFIX}/libexec/radm/radm-full")
endif()

# Consumer 1: find_package(radm) through CMAKE_PREFIX_PATH.
run("consumer configure (find_package)" ${CMAKE_COMMAND} -S "${CONSUMER}" -B "${WORK}/cmake"
    -G "${GENERATOR}" -DCMAKE_C_COMPILER=${CC} -DCMAKE_BUILD_TYPE=Release
    "-DCMAKE_C_FLAGS=${EXTRA_FLAGS}" "-DCMAKE_EXE_LINKER_FLAGS=${EXTRA_FLAGS}"
    -DCMAKE_PREFIX_PATH=${PREFIX} -DRADM_EXPECT_PREFIX=${PREFIX}
    -DCMAKE_FIND_USE_PACKAGE_REGISTRY=OFF -DCMAKE_FIND_USE_SYSTEM_PACKAGE_REGISTRY=OFF)
run("consumer build (find_package)" ${CMAKE_COMMAND} --build "${WORK}/cmake")
run("consumer run (find_package)" "${WORK}/cmake/radm_consumer")
message(STATUS "find_package consumer: ${run_out}")

# Consumer 2: pkg-config. The .pc is written for CMAKE_INSTALL_PREFIX at
# configure time; --define-prefix (pkgconf) relocates it to where it lies,
# as it does for any tree installed with --prefix.
file(GLOB pcdir "${PREFIX}/lib*/pkgconfig")
set(ENV{PKG_CONFIG_PATH} "${pcdir}")
set(ENV{PKG_CONFIG_LIBDIR} "${pcdir}")
run("pkg-config radm-runtime" ${PKG_CONFIG} --define-prefix --cflags --libs radm-runtime)
separate_arguments(pcflags UNIX_COMMAND "${run_out}")
string(FIND "${run_out}" "${PREFIX}" at)
if(at EQUAL -1)
  message(FATAL_ERROR "pkg-config radm-runtime does not point into ${PREFIX}: ${run_out}")
endif()
file(MAKE_DIRECTORY "${WORK}/pc")
run("consumer build (pkg-config)" ${CC} ${extra} "${CONSUMER}/main.c" -o "${WORK}/pc/radm_consumer" ${pcflags}
    -Wl,-rpath,${PREFIX}/lib)
run("consumer run (pkg-config)" "${WORK}/pc/radm_consumer")
message(STATUS "pkg-config consumer: ${run_out}")

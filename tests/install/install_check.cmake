# install_check.cmake: `cmake --install` of the build into a fresh prefix,
# then the tree docs/CLI.md promises, then two consumers built against that
# prefix only: one with find_package(radm), one with pkg-config.
#
#   cmake -DBUILD_DIR=... -DPREFIX=... -DWORK=... -DCONSUMER=... -DCC=...
#         -DGENERATOR=... [-DEXTRA_FLAGS=...] [-DMODE=full|relocatable-pc]
#         -P install_check.cmake
#
# MODE full (the default) does all of it, reading the .pc with pkgconf's
# --define-prefix; MODE relocatable-pc checks only that plain `pkg-config`
# (as an engine's build runs it, with PKG_CONFIG_PATH=PREFIX/lib/pkgconfig)
# points into PREFIX when the tree was installed with --prefix.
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
run("cmake --install" ${CMAKE_COMMAND} --install "${BUILD_DIR}" --prefix "${PREFIX}")

find_program(PKG_CONFIG pkg-config REQUIRED)
if(MODE STREQUAL "relocatable-pc")
  file(GLOB pcdir "${PREFIX}/lib*/pkgconfig")
  set(ENV{PKG_CONFIG_PATH} "${pcdir}")
  set(ENV{PKG_CONFIG_LIBDIR} "${pcdir}")
  run("pkg-config radm" ${PKG_CONFIG} --cflags --libs radm)
  string(FIND "${run_out}" "${PREFIX}" at)
  if(at EQUAL -1)
    message(FATAL_ERROR "pkg-config --cflags --libs radm on a tree installed with --prefix ${PREFIX} "
            "gives '${run_out}', which points elsewhere: radm.pc names the configure-time prefix. "
            "Fix: in cmake/radm.pc.in (and radm-gl.pc.in) write prefix=\${pcfiledir}/../.. "
            "(pkgconf expands it to the .pc's folder) instead of @CMAKE_INSTALL_PREFIX@.")
  endif()
  separate_arguments(pcflags UNIX_COMMAND "${run_out}")
  file(MAKE_DIRECTORY "${WORK}")
  run("consumer build (plain pkg-config)" ${CC} ${extra} "${CONSUMER}/main.c" -o "${WORK}/radm_consumer" ${pcflags} -lm)
  run("consumer run (plain pkg-config)" "${WORK}/radm_consumer")
  message(STATUS "plain pkg-config consumer: ${run_out}")
  return()
endif()

# The tree.
set(missing "")
foreach(pattern bin/radm include/radm/result.h lib*/libradm.* lib*/pkgconfig/radm.pc
                lib*/cmake/radm/radmConfig.cmake lib*/cmake/radm/radmConfigVersion.cmake)
  file(GLOB found "${PREFIX}/${pattern}")
  if(NOT found)
    list(APPEND missing ${pattern})
  endif()
endforeach()
if(missing)
  file(GLOB_RECURSE tree RELATIVE "${PREFIX}" "${PREFIX}/*")
  message(FATAL_ERROR "install tree lacks: ${missing}\nit has: ${tree}")
endif()
run("installed radm --version" "${PREFIX}/bin/radm" --version)
if(NOT run_out MATCHES "^radm [0-9]+\\.[0-9]+\\.[0-9]+")
  message(FATAL_ERROR "installed radm --version printed: ${run_out}")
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
run("pkg-config radm" ${PKG_CONFIG} --define-prefix --cflags --libs radm)
separate_arguments(pcflags UNIX_COMMAND "${run_out}")
string(FIND "${run_out}" "${PREFIX}" at)
if(at EQUAL -1)
  message(FATAL_ERROR "pkg-config radm does not point into ${PREFIX}: ${run_out}")
endif()
file(MAKE_DIRECTORY "${WORK}/pc")
run("consumer build (pkg-config)" ${CC} ${extra} "${CONSUMER}/main.c" -o "${WORK}/pc/radm_consumer" ${pcflags} -lm)
run("consumer run (pkg-config)" "${WORK}/pc/radm_consumer")
message(STATUS "pkg-config consumer: ${run_out}")

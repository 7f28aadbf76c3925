# Every dependency is found here, each with the Debian 12 package that provides
# it, so a missing one stops configuration with a message saying what to install
# (scripts/setup.sh installs them all).
find_package(PkgConfig QUIET)

macro(radm_missing what debpkg)
  message(FATAL_ERROR "radm: ${what} not found. Install the Debian package '${debpkg}' "
                      "(apt-get install ${debpkg}) or run: bash scripts/setup.sh")
endmacro()

find_package(Threads REQUIRED)

if(RADM_BUILD_GL OR RADM_BUILD_TOOLS)
  # The runtime and the tools take GL's entry points through a
  # getProcAddress, so they need the Khronos headers only, not a GL library
  # (FindOpenGL would also demand GLVND's libOpenGL.so: libopengl-dev).
  find_path(RADM_GLCOREARB_INCLUDE_DIR GL/glcorearb.h)
  if(NOT RADM_GLCOREARB_INCLUDE_DIR)
    radm_missing("OpenGL headers (GL/glcorearb.h)" "libgl-dev")
  endif()
endif()

if(RADM_BUILD_TOOLS)
  if(NOT PKG_CONFIG_FOUND)
    radm_missing("pkg-config" "pkg-config")
  endif()
  find_package(TinyGLTF QUIET)
  if(NOT TARGET TinyGLTF::TinyGLTF)
    radm_missing("tinygltf (TinyGLTFConfig.cmake)" "libtinygltf-dev")
  endif()
  find_package(nlohmann_json 3 QUIET)
  if(NOT nlohmann_json_FOUND)
    radm_missing("nlohmann-json" "nlohmann-json3-dev")
  endif()
  find_package(draco QUIET)
  if(NOT TARGET draco::draco)
    radm_missing("Draco (draco-config.cmake)" "libdraco-dev")
  endif()
  find_package(meshoptimizer QUIET)
  if(NOT TARGET meshoptimizer::meshoptimizer)
    radm_missing("meshoptimizer (meshoptimizerConfig.cmake)" "libmeshoptimizer-dev")
  endif()
  # pkg-config, not OpenImageIOConfig.cmake: on Debian 12 the CMake target
  # names /usr/include/opencv4 (absent without libopencv-dev) and fails.
  pkg_check_modules(OIIO QUIET IMPORTED_TARGET OpenImageIO)
  if(NOT OIIO_FOUND)
    radm_missing("OpenImageIO (OpenImageIO.pc)" "libopenimageio-dev")
  endif()
  find_package(OpenEXR QUIET)
  if(NOT TARGET OpenEXR::OpenEXR)
    radm_missing("OpenEXR" "libopenexr-dev")
  endif()
  find_package(embree 3 QUIET)
  if(NOT embree_FOUND)
    radm_missing("Embree 3" "libembree-dev")
  endif()
  pkg_check_modules(OPENBLAS QUIET IMPORTED_TARGET openblas)
  if(NOT OPENBLAS_FOUND)
    radm_missing("OpenBLAS (openblas.pc)" "libopenblas-dev")
  endif()
  pkg_check_modules(EPOXY QUIET IMPORTED_TARGET epoxy)
  if(NOT EPOXY_FOUND)
    radm_missing("libepoxy (epoxy.pc)" "libepoxy-dev")
  endif()
  pkg_check_modules(EGL QUIET IMPORTED_TARGET egl)
  if(NOT EGL_FOUND)
    radm_missing("EGL (egl.pc)" "libegl-dev")
  endif()
  pkg_check_modules(GLFW QUIET IMPORTED_TARGET glfw3)
  if(NOT GLFW_FOUND)
    radm_missing("GLFW 3 (glfw3.pc)" "libglfw3-dev")
  endif()
  # Not through libsquish.pc: Debian 12's has an empty prefix (-I/include).
  find_path(SQUISH_INCLUDE_DIR squish.h)
  find_library(SQUISH_LIBRARY squish)
  if(NOT SQUISH_INCLUDE_DIR OR NOT SQUISH_LIBRARY)
    radm_missing("libsquish (squish.h, libsquish)" "libsquish-dev")
  endif()
  add_library(PkgConfig::SQUISH INTERFACE IMPORTED)
  set_target_properties(PkgConfig::SQUISH PROPERTIES
    INTERFACE_INCLUDE_DIRECTORIES ${SQUISH_INCLUDE_DIR}
    INTERFACE_LINK_LIBRARIES ${SQUISH_LIBRARY})
  find_path(STB_DXT_INCLUDE_DIR stb_dxt.h PATH_SUFFIXES stb)
  if(NOT STB_DXT_INCLUDE_DIR)
    radm_missing("stb_dxt.h" "libstb-dev")
  endif()
endif()

# The distributed bake (`mpirun -n P radm bake --distributed`): MPI and
# ScaLAPACK, for the separate radm-mpi executable only, so a plain build and
# the plain radm need neither. AUTO builds it when both are installed, ON
# requires them, OFF leaves it out.
set(RADM_MPI AUTO CACHE STRING "Build radm-mpi, the distributed bake (AUTO, ON, OFF)")
set_property(CACHE RADM_MPI PROPERTY STRINGS AUTO ON OFF)
set(RADM_HAVE_MPI OFF)
if(RADM_BUILD_TOOLS AND NOT RADM_MPI STREQUAL "OFF")
  find_package(MPI QUIET COMPONENTS C)
  pkg_check_modules(SCALAPACK QUIET IMPORTED_TARGET scalapack-openmpi)
  if(MPI_C_FOUND AND SCALAPACK_FOUND)
    set(RADM_HAVE_MPI ON)
  elseif(RADM_MPI STREQUAL "ON")
    if(NOT MPI_C_FOUND)
      radm_missing("MPI (mpi.h, libmpi)" "libopenmpi-dev")
    endif()
    radm_missing("ScaLAPACK (scalapack-openmpi.pc)" "libscalapack-openmpi-dev")
  else()
    message(STATUS "radm: no MPI + ScaLAPACK (libopenmpi-dev, libscalapack-openmpi-dev): radm-mpi not built")
  endif()
endif()

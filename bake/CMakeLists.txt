# radm_bake: the voxel model (radm_raytrace, Embree: what each face sees), form factors,
# transfer (OpenBLAS), the float64 reference solver, and compression into the
# container. Its input is the scene model (radm_scene), not the glTF importer.
set(RADM_BAKE_SOURCES
  src/bake.c src/formfactor.c src/linalg.c src/patches.c src/pipeline.c src/receivers.c src/reference.c
  src/sender.c src/surface.c src/transfer.c src/voxgrid.c
  src/compress/bc1enc.c src/compress/compress.c src/compress/reorder.c src/compress/squish_shim.cpp
  src/compress/stb_dxt_impl.c)

# Debian's libsquish.pc has an empty prefix, so its Cflags name "/include",
# which does not exist and makes CMake refuse to generate; drop that entry.
if(TARGET PkgConfig::SQUISH)
  get_target_property(_radm_squish_inc PkgConfig::SQUISH INTERFACE_INCLUDE_DIRECTORIES)
  if(_radm_squish_inc)
    list(FILTER _radm_squish_inc EXCLUDE REGEX "^/include/?$")
    set_target_properties(PkgConfig::SQUISH PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${_radm_squish_inc}")
  endif()
endif()

add_library(radm_bake STATIC ${RADM_BAKE_SOURCES})
target_include_directories(radm_bake PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                           PRIVATE ${STB_DXT_INCLUDE_DIR})
# radm_runtime: the CPU runtime, through which the pipeline measures the file it wrote
target_link_libraries(radm_bake PUBLIC radm_container radm_scene radm_runtime PRIVATE radm_raytrace PkgConfig::OPENBLAS
                      PkgConfig::SQUISH Threads::Threads m)
radm_defaults(radm_bake)

# radm_distributed: the bake across MPI ranks on ScaLAPACK's grid, for the
# radm-mpi executable alone (radm_distributed.h; RADM_MPI in cmake/RadmDeps.cmake).
if(RADM_HAVE_MPI AND TARGET radm_bake)
  add_library(radm_distributed STATIC distributed/distributed.c)
  target_include_directories(radm_distributed PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/distributed/include)
  target_link_libraries(radm_distributed PUBLIC radm_bake MPI::MPI_C PRIVATE PkgConfig::SCALAPACK
                        PkgConfig::OPENBLAS Threads::Threads m)
  radm_defaults(radm_distributed)
endif()

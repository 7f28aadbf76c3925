# The distributed bake (radm-mpi under mpirun, oversubscribed on one
# machine): distributed.py checks that the output validates, that its
# decoded transfer is within 1% (relative Frobenius) of the single-process
# bake at P = 1, 2 and 4, that the same P gives the same bytes, and that a
# refused or killed rank fails the whole run with nothing written.
# Without MPI in this build (RADM_MPI, cmake/RadmDeps.cmake) there is no
# radm-mpi and nothing to test here; CI builds with it.
if(NOT TARGET radm_mpi)
  return()
endif()
add_executable(radm_transfer_diff transfer_diff.c)
target_link_libraries(radm_transfer_diff PRIVATE radm_container radm_test_harness m)
radm_defaults(radm_transfer_diff)
find_program(RADM_MPIRUN mpirun)
if(NOT RADM_MPIRUN)
  message(FATAL_ERROR "radm: radm-mpi is built but mpirun is not found: install the Debian package 'openmpi-bin'")
endif()
set(DIST_CMD ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/distributed.py
    --radm $<TARGET_FILE:radm_tool> --mpirun ${RADM_MPIRUN} --diff $<TARGET_FILE:radm_transfer_diff>
    --scene ${PROJECT_SOURCE_DIR}/examples/cornell/cornell.gltf)
foreach(case agree bytes failures)
  add_test(NAME distributed_${case} COMMAND ${DIST_CMD} --work ${CMAKE_CURRENT_BINARY_DIR}/${case} ${case})
  set_tests_properties(distributed_${case} PROPERTIES LABELS "distributed" TIMEOUT 600)
endforeach()

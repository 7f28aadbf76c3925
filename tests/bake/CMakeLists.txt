# Bake tests: scenes are built in memory (scenes.c), never loaded from files.
if(TARGET radm_bake)
  add_library(radm_test_scenes STATIC scenes.c)
  target_link_libraries(radm_test_scenes PUBLIC radm_scene m)
  radm_defaults(radm_test_scenes)

  radm_add_test(test_bake_formfactor SOURCES test_bake_formfactor.c
                LIBS radm_bake radm_test_scenes)
  radm_add_test(test_bake_patches SOURCES test_bake_patches.c
                LIBS radm_bake radm_test_scenes)
  radm_add_test(test_bake_transfer SOURCES test_bake_transfer.c
                LIBS radm_bake radm_test_scenes)
  radm_add_test(test_bake_receivers SOURCES test_bake_receivers.c
                LIBS radm_bake radm_test_scenes)
endif()

# The benchmark program (docs/BENCHMARKS.md "Bake"); built, not run by ctest.
if(TARGET radm_bake)
  add_executable(bench_bake bench_bake.c)
  target_link_libraries(bench_bake PRIVATE radm_bake radm_test_scenes m)
  radm_defaults(bench_bake)
endif()

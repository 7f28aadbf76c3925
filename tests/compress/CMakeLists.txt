# Compression tests (bake/src/compress) and the compression benchmark.
if(TARGET radm_bake)
  radm_add_test(compress_bc1 SOURCES test_bc1.c LIBS radm_bake radm_container LABELS compress)
  radm_add_test(compress_pipeline SOURCES test_compress.c LIBS radm_bake radm_container LABELS compress)
  # Not a test: `radm_bench_compress N...` prints the docs/BENCHMARKS.md table.
  add_executable(radm_bench_compress bench_compress.c)
  target_link_libraries(radm_bench_compress PRIVATE radm_bake radm_container PkgConfig::OPENBLAS m)
  target_compile_definitions(radm_bench_compress PRIVATE SYNTH_CBLAS)
  radm_defaults(radm_bench_compress)
  # Not a test: `radm_bench_bc1 [--blocks K] [N]` times the BC1 encoders on
  # real blocks (ENCODER_NOTES.md).
  add_executable(radm_bench_bc1 bench_bc1.c)
  target_link_libraries(radm_bench_bc1 PRIVATE radm_bake radm_container PkgConfig::OPENBLAS Threads::Threads m)
  target_compile_definitions(radm_bench_bc1 PRIVATE SYNTH_CBLAS)
  radm_defaults(radm_bench_bc1)
endif()

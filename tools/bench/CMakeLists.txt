# radm_synth: synthetic .radm files with the real layout (random BC1 blocks,
# absent tiles, sparse part, permutation), for `radm bench` and the runtime
# tests: a benchmark at any size without a bake.
add_library(radm_synth STATIC src/synth.c)
target_include_directories(radm_synth PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(radm_synth PUBLIC radm_container PRIVATE m)
radm_defaults(radm_synth)

# radm-scenegen: writes the built-in Cornell box and the stress scenes of the
# tests as glTF 2.0 from the measured data (examples/cornell/README.md). A developer tool;
# not installed.
add_executable(radm_scenegen scenegen.c)
set_target_properties(radm_scenegen PROPERTIES OUTPUT_NAME radm-scenegen)
target_link_libraries(radm_scenegen PRIVATE radm_container m)
radm_defaults(radm_scenegen)

# The generated scenes (tools/scenegen): each kind is clean under the Khronos
# glTF-Validator, the committed Cornell box equals the generator's output, two
# runs give the same bytes, and the geometry facts hold (scenegen_geometry.c).
if(NOT TARGET radm_scenegen)
  return()
endif()
set(SCENEGEN $<TARGET_FILE:radm_scenegen>)
set(SCENE_CHECK sh ${CMAKE_CURRENT_SOURCE_DIR}/scene_check.sh)
set(SCENE_OUT ${CMAKE_CURRENT_BINARY_DIR}/out)

# scene_validate(NAME FILE ARGS...): generate FILE with ARGS, validate it.
function(scene_validate name file)
  add_test(NAME scenes_validate_${name}
           COMMAND ${SCENE_CHECK} validate ${SCENEGEN} ${PROJECT_SOURCE_DIR} ${SCENE_OUT} ${file} -- ${ARGN})
  set_tests_properties(scenes_validate_${name} PROPERTIES SKIP_RETURN_CODE 77 LABELS scenes)
endfunction()

scene_validate(cornell            cornell.gltf            cornell)
scene_validate(cornell_mm         cornell_mm.gltf         cornell --scale 0.001)
scene_validate(cornell_large      cornell_large.gltf      cornell --scale 10000)
scene_validate(cornell_grey       cornell_grey.gltf       cornell --grey)
scene_validate(cornell_albedo     cornell_albedo.gltf     cornell --albedo 0.5 --emission 2)
scene_validate(cornell_point      cornell_point.gltf      cornell --light point)
scene_validate(cornell_embed      cornell_embed.gltf      cornell --embed)
scene_validate(cornell_glb        cornell.glb             cornell)
scene_validate(closed_box_0_9     closed_box_0_9.gltf     closed-box --albedo 0.9)
scene_validate(closed_box_0_99    closed_box_0_99.gltf    closed-box --albedo 0.99)
scene_validate(closed_box_0_999   closed_box_0_999.gltf   closed-box --albedo 0.999)
scene_validate(closed_box_point   closed_box_point.glb    closed-box --light point --size 3)
scene_validate(two_rooms          two_rooms.gltf          two-rooms)
scene_validate(two_rooms_glb      two_rooms.glb           two-rooms --wall 0.0001 --scale 0.01)
scene_validate(single_quad        single_quad.gltf        single-quad)
scene_validate(box_n_1            box_n_1.gltf            box-n --n 1)
scene_validate(box_n_3            box_n_3.gltf            box-n --n 3 --light point)
scene_validate(box_n_6            box_n_6.gltf            box-n --n 6 --light emissive)
scene_validate(black              black.gltf              black)

add_test(NAME scenes_cornell_committed
         COMMAND ${SCENE_CHECK} committed ${SCENEGEN} ${PROJECT_SOURCE_DIR} ${SCENE_OUT}/committed)
add_test(NAME scenes_determinism
         COMMAND ${SCENE_CHECK} determinism ${SCENEGEN} ${PROJECT_SOURCE_DIR} ${SCENE_OUT}/determinism)
add_test(NAME scenes_validator_rejects
         COMMAND ${SCENE_CHECK} rejects ${SCENEGEN} ${PROJECT_SOURCE_DIR} ${SCENE_OUT}/rejects)
set_tests_properties(scenes_validator_rejects PROPERTIES SKIP_RETURN_CODE 77)
set_tests_properties(scenes_cornell_committed scenes_determinism scenes_validator_rejects
                     PROPERTIES LABELS scenes)

# The generator's exit codes: usage errors are 2, --help is 0.
function(scene_status name code)
  add_test(NAME scenes_status_${name}
           COMMAND ${SCENE_CHECK} status ${SCENEGEN} ${PROJECT_SOURCE_DIR} ${SCENE_OUT} ${code} -- ${ARGN})
  set_tests_properties(scenes_status_${name} PROPERTIES LABELS scenes)
endfunction()
scene_status(unknown_kind 2 no-such-kind -o ${SCENE_OUT}/x.gltf)
scene_status(bad_option   2 cornell --frobnicate -o ${SCENE_OUT}/x.gltf)
scene_status(bad_albedo   2 closed-box --albedo 1.5 -o ${SCENE_OUT}/x.gltf)
scene_status(bad_suffix   2 cornell -o ${SCENE_OUT}/x.obj)
scene_status(no_output    2 cornell)
scene_status(unwritable   1 cornell -o ${SCENE_OUT}/no/such/dir/x.gltf)
add_test(NAME scenes_help COMMAND ${SCENEGEN} --help)
set_tests_properties(scenes_help PROPERTIES PASS_REGULAR_EXPRESSION "^usage: radm-scenegen KIND" LABELS scenes)

radm_add_test(scenes_geometry SOURCES scenegen_geometry.c LIBS radm_container LABELS scenes)
target_include_directories(scenes_geometry PRIVATE ${PROJECT_SOURCE_DIR}/tools/scenegen)

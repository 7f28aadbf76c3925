# The glTF-Transform extension for RADM_radiosity_transfer
# (formats/gltf/extension/RADM_radiosity_transfer/gltf-transform/): its script API
# (gltf_transform_api: node --test on the package's test/extension.test.mjs) and the
# gltf-transform CLI with its config file end to end (gltf_transform_<case>:
# gltf_transform_cli.py; a bake, the command, radm validate, radm render against the
# unprocessed bake). They need node and tools/node's npm packages seen from the package
# through its node_modules link, which scripts/setup.sh makes: under CI=true a missing one
# fails the test with the hint, elsewhere the test is Skipped (tests/harness/require.sh).
if(NOT TARGET radm_tool OR NOT TARGET radm_image)
  return() # radm_image: tests/render builds radm_test_imgdiff with it
endif()
set(GT_PKG ${PROJECT_SOURCE_DIR}/formats/gltf/extension/RADM_radiosity_transfer/gltf-transform)
set(GT_WORK ${CMAKE_CURRENT_BINARY_DIR})
find_program(RADM_NODE node)
if(NOT RADM_NODE)
  set(RADM_NODE node) # require.sh reports it missing at test time
endif()
set(GT_HINT "run bash scripts/setup.sh (Debian nodejs + npm, npm ci in tools/node, and the link ${GT_PKG}/node_modules to it)")
set(GT_REQUIRE sh ${PROJECT_SOURCE_DIR}/tests/harness/require.sh -c ${RADM_NODE} "${GT_HINT}"
    -p ${GT_PKG}/node_modules/@gltf-transform/cli/bin/cli.js "${GT_HINT}" --)

add_test(NAME gltf_transform_api
         COMMAND ${GT_REQUIRE} ${CMAKE_COMMAND} -E env RADM=$<TARGET_FILE:radm_tool>
                 CORNELL=${PROJECT_SOURCE_DIR}/examples/cornell/cornell.gltf WORK=${GT_WORK}/api
                 ${RADM_NODE} --test ${GT_PKG}/test/extension.test.mjs)
set_tests_properties(gltf_transform_api PROPERTIES LABELS gltf_transform SKIP_RETURN_CODE 77 TIMEOUT 300)

set(GT_CLI ${GT_REQUIRE} ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/gltf_transform_cli.py
    --radm $<TARGET_FILE:radm_tool> --imgdiff $<TARGET_FILE:radm_test_imgdiff> --node ${RADM_NODE}
    --gltf-transform ${GT_PKG}/node_modules/@gltf-transform/cli/bin/cli.js
    --config ${GT_PKG}/gltf-transform.config.mjs --make-scenes ${GT_PKG}/test/make_scenes.mjs
    --cornell ${PROJECT_SOURCE_DIR}/examples/cornell/cornell.gltf --work ${GT_WORK}/cli)
add_test(NAME gltf_transform_setup COMMAND ${GT_CLI} setup)
set_tests_properties(gltf_transform_setup PROPERTIES FIXTURES_SETUP gltf_transform LABELS gltf_transform
                     SKIP_RETURN_CODE 77 TIMEOUT 300)

# The cases (gltf_transform_cli.py's CASES). meshopt, quantize and optimize (which ends in
# meshopt) write EXT_meshopt_compression and KHR_mesh_quantization, which the importer reads.
foreach(case copy draco prune dedup weld reorder resize join flatten center simplify optimize_draco
             optimize_draco_bumps glb glb_draco glb_to_gltf meshopt quantize optimize)
  add_test(NAME gltf_transform_${case} COMMAND ${GT_CLI} ${case})
  set_tests_properties(gltf_transform_${case} PROPERTIES FIXTURES_REQUIRED gltf_transform LABELS gltf_transform
                       SKIP_RETURN_CODE 77 TIMEOUT 300)
endforeach()

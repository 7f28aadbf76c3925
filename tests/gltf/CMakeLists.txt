# glTF import/export tests. They need the importer library (formats/gltf).
if(NOT TARGET radm_gltf)
  return()
endif()

# gltf_probe FILE...: radm_scene_load on each file, one line each; exit 1 on
# any rejection. Used by the rejection tests so that they do not depend on
# `radm info` being wired to the importer.
add_executable(radm_gltf_probe gltf_probe.c)
target_link_libraries(radm_gltf_probe PRIVATE radm_gltf)
radm_defaults(radm_gltf_probe)

# libFuzzer target (clang, -DRADM_FUZZ=ON): `radm_fuzz_gltf -max_len=65536
# /usr/share/assimp/models/glTF2/...`. gltf_mutate replays truncations and
# mutations of real files under the normal test runner.
if(RADM_FUZZ)
  add_executable(radm_fuzz_gltf fuzz_gltf_import.c)
  target_link_libraries(radm_fuzz_gltf PRIVATE radm_gltf)
  target_compile_options(radm_fuzz_gltf PRIVATE -fsanitize=fuzzer)
  target_link_options(radm_fuzz_gltf PRIVATE -fsanitize=fuzzer)
  radm_defaults(radm_fuzz_gltf)
endif()

# The fuzz target's entry point replayed in the normal build (under ASan in
# CI's sanitizer pass) on its seeds (tests/gltf/fuzz/seeds: the hostile files
# of issue 27 and small valid ones), the inputs a campaign saved
# (fuzz/crashes) and Debian's binary box.
add_executable(radm_gltf_fuzz_replay ${PROJECT_SOURCE_DIR}/tests/container/fuzz_replay.c fuzz_gltf_import.c)
target_link_libraries(radm_gltf_fuzz_replay PRIVATE radm_gltf)
radm_defaults(radm_gltf_fuzz_replay)
add_test(NAME gltf_fuzz_replay
         COMMAND radm_gltf_fuzz_replay ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/seeds ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/crashes
                 /usr/share/assimp/models/glTF2/BoxTextured-glTF-Binary)
set_tests_properties(gltf_fuzz_replay PROPERTIES LABELS gltf)

radm_add_test(gltf_sha256 SOURCES test_sha256.c LIBS radm_gltf LABELS gltf)
radm_add_test(gltf_mutate SOURCES test_gltf_mutate.c LIBS radm_gltf LABELS gltf TIMEOUT 600)
radm_add_test(gltf_import SOURCES test_gltf_import.c LIBS radm_gltf radm_container LABELS gltf TIMEOUT 120)

set(ASSIMP_GLTF /usr/share/assimp/models/glTF2)
set(GLTF_NODE_DIR ${PROJECT_SOURCE_DIR}/tools/node)
find_program(RADM_NODE node)
if(NOT RADM_NODE)
  set(RADM_NODE node) # require.sh reports it missing at test time
endif()
# The optional tools, checked when the test runs (tests/harness/require.sh):
# a failure under CI=true, "Skipped" elsewhere; the tests always exist.
set(REQUIRE sh ${PROJECT_SOURCE_DIR}/tests/harness/require.sh)
set(NPM_HINT "run bash scripts/setup.sh (Debian nodejs + npm, then npm ci in tools/node)")
set(REQUIRE_NODE -c ${RADM_NODE} "${NPM_HINT}")
set(REQUIRE_ASSIMP -p ${ASSIMP_GLTF} "apt-get install assimp-testmodels, or run bash scripts/setup.sh")

# A Draco copy of the Cornell box, made by glTF-Transform in the test set-up
# (the fixture), imported by gltf_import's test_cornell_draco.
add_test(NAME gltf_cornell_draco_make
         COMMAND ${REQUIRE} ${REQUIRE_NODE} -p ${GLTF_NODE_DIR}/node_modules/.bin/gltf-transform "${NPM_HINT}" --
                 ${RADM_NODE} ${GLTF_NODE_DIR}/node_modules/.bin/gltf-transform draco
                 ${PROJECT_SOURCE_DIR}/examples/cornell/cornell.gltf
                 ${CMAKE_CURRENT_BINARY_DIR}/cornell-draco.gltf)
set_tests_properties(gltf_cornell_draco_make PROPERTIES FIXTURES_SETUP gltf_cornell_draco LABELS gltf
                     SKIP_RETURN_CODE 77)
set_tests_properties(gltf_import PROPERTIES FIXTURES_REQUIRED gltf_cornell_draco)

# EXT_meshopt_compression and KHR_mesh_quantization: copies of the Cornell
# box, Debian's BoxTextured and 2CylinderEngine made by glTF-Transform and
# gltfpack (meshopt_make.cmake, the fixture), compared by gltf_meshopt with their
# originals; the same test encodes its own streams with libmeshoptimizer
# (every mode and filter, and the hostile files the CLI test below reads).
add_test(NAME gltf_meshopt_make
         COMMAND ${REQUIRE} ${REQUIRE_NODE} -p ${GLTF_NODE_DIR}/node_modules/.bin/gltf-transform "${NPM_HINT}"
                 ${REQUIRE_ASSIMP} -c gltfpack "apt-get install gltfpack, or run bash scripts/setup.sh" --
                 ${CMAKE_COMMAND} -DNODE=${RADM_NODE} -DGLTFPACK=gltfpack
                 -DGLTF_TRANSFORM=${GLTF_NODE_DIR}/node_modules/.bin/gltf-transform
                 -DLOSSLESS=${GLTF_NODE_DIR}/meshopt-lossless.mjs
                 -DCORNELL=${PROJECT_SOURCE_DIR}/examples/cornell/cornell.gltf -DASSIMP=${ASSIMP_GLTF}
                 -DOUT=${CMAKE_CURRENT_BINARY_DIR}/meshopt-tools -P ${CMAKE_CURRENT_SOURCE_DIR}/meshopt_make.cmake)
set_tests_properties(gltf_meshopt_make PROPERTIES FIXTURES_SETUP gltf_meshopt_tools LABELS gltf SKIP_RETURN_CODE 77)
radm_add_test(gltf_meshopt SOURCES test_gltf_meshopt.c LIBS radm_gltf meshoptimizer::meshoptimizer LABELS gltf
              TIMEOUT 120)
# the decoder's own header (formats/gltf/src/meshopt_decode.h) for its unit tests
target_include_directories(gltf_meshopt PRIVATE ${PROJECT_SOURCE_DIR}/formats/gltf/src)
set_tests_properties(gltf_meshopt PROPERTIES FIXTURES_REQUIRED gltf_meshopt_tools FIXTURES_SETUP gltf_meshopt_files)

# The npm packages' engines admit Debian 12's Node.js (tools/node/check-engines.cjs).
add_test(NAME npm_engines
         COMMAND ${REQUIRE} ${REQUIRE_NODE} -p ${GLTF_NODE_DIR}/node_modules/semver "${NPM_HINT}" --
                 ${RADM_NODE} ${GLTF_NODE_DIR}/check-engines.cjs)
set_tests_properties(npm_engines PROPERTIES LABELS gltf SKIP_RETURN_CODE 77)

# The baked-glTF writer and the extension checks (radm_validate_gltf lives in
# tools/radm/gltf_cli.c; it is compiled into this test with the CLI helpers).
if(TARGET radm_cli)
  radm_add_test(gltf_write SOURCES test_gltf_write.c ${PROJECT_SOURCE_DIR}/tools/radm/gltf_cli.c
                LIBS radm_gltf radm_cli radm_container LABELS gltf TIMEOUT 120)
  target_include_directories(gltf_write PRIVATE ${PROJECT_SOURCE_DIR}/tools/radm)
  set_tests_properties(gltf_write PROPERTIES FIXTURES_SETUP gltf_baked)
  # The Khronos validator on what gltf_write wrote: zero errors, zero warnings.
  add_test(NAME gltf_write_validator
           COMMAND ${REQUIRE} ${REQUIRE_NODE} -p ${GLTF_NODE_DIR}/node_modules/gltf-validator "${NPM_HINT}" --
                   ${RADM_NODE} ${GLTF_NODE_DIR}/validate.mjs
                   ${CMAKE_CURRENT_BINARY_DIR}/baked/cornell-baked.gltf
                   ${CMAKE_CURRENT_BINARY_DIR}/baked/box-baked.glb
                   ${CMAKE_CURRENT_BINARY_DIR}/baked/box-embedded.glb)
  # The extension's JSON schema (ajv) on its example and on what was written.
  add_test(NAME gltf_extension_schema
           COMMAND ${REQUIRE} ${REQUIRE_NODE} -p ${GLTF_NODE_DIR}/node_modules/ajv "${NPM_HINT}" --
                   ${RADM_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/schema_check.cjs
                   ${PROJECT_SOURCE_DIR}/formats/gltf/extension/RADM_radiosity_transfer/schema
                   ${GLTF_NODE_DIR}/node_modules
                   ${CMAKE_CURRENT_BINARY_DIR}/baked/box-baked.gltf
                   ${CMAKE_CURRENT_BINARY_DIR}/baked/box-embedded.glb)
  set_tests_properties(gltf_write_validator gltf_extension_schema PROPERTIES
                       FIXTURES_REQUIRED gltf_baked LABELS gltf SKIP_RETURN_CODE 77)
endif()

# `radm info` on the assimp files: right counts for the valid ones, exit 1
# and a message naming the file for the broken ones. Only once the
# integrator has wired the glTF half in (RADM_HAVE_GLTF_CLI).
if(TARGET radm_tool AND TARGET radm_full)
  get_target_property(_defs radm_full COMPILE_DEFINITIONS)
  if(_defs MATCHES "RADM_HAVE_GLTF_CLI")
    foreach(bad IndexOutOfRange/IndexOutOfRange.gltf MissingBin/BoxTextured.gltf
                BoxWithInfinites-glTF-Binary/BoxWithInfinites.glb SchemaFailures/sceneWrongType.gltf
                RecursiveNodes/RecursiveNodes.gltf IncorrectVertexArrays/Cube.gltf
                wrongTypes/badArray.gltf wrongTypes/badUint.gltf)
      string(REGEX REPLACE "[/.]" "_" tname ${bad})
      add_test(NAME gltf_info_rejects_${tname}
               COMMAND ${REQUIRE} ${REQUIRE_ASSIMP} -- ${CMAKE_COMMAND} -DRADM=$<TARGET_FILE:radm_tool> -DFILE=${ASSIMP_GLTF}/${bad}
                       -P ${CMAKE_CURRENT_SOURCE_DIR}/info_rejects.cmake)
      set_tests_properties(gltf_info_rejects_${tname} PROPERTIES LABELS gltf SKIP_RETURN_CODE 77)
    endforeach()
    # glTF 1.0 (assimp-testmodels' glTF folder): one line that says so.
    add_test(NAME gltf_info_rejects_gltf1
             COMMAND ${REQUIRE} ${REQUIRE_ASSIMP} -- ${CMAKE_COMMAND} -DRADM=$<TARGET_FILE:radm_tool>
                     -DFILE=/usr/share/assimp/models/glTF/TwoBoxes/TwoBoxes.gltf "-DWANT=this is glTF 1.0"
                     -P ${CMAKE_CURRENT_SOURCE_DIR}/info_rejects.cmake)
    set_tests_properties(gltf_info_rejects_gltf1 PROPERTIES LABELS gltf SKIP_RETURN_CODE 77)
    # The hostile meshopt files gltf_meshopt writes: exit 1, one line naming
    # the file and the JSON pointer.
    foreach(bad "truncated|/bufferViews/0/extensions/EXT_meshopt_compression"
                "attr_stride|/bufferViews/0/extensions/EXT_meshopt_compression/byteStride"
                "tri_count|/bufferViews/3/extensions/EXT_meshopt_compression/count"
                "idx_stride|/bufferViews/3/extensions/EXT_meshopt_compression/byteStride"
                "too_many|/bufferViews/0/extensions/EXT_meshopt_compression/byteLength"
                "plain_fallback|/bufferViews/4/buffer"
                "required|/extensionsRequired/1")
      string(REPLACE "|" ";" pair "${bad}")
      list(GET pair 0 name)
      list(GET pair 1 where)
      add_test(NAME gltf_info_rejects_meshopt_${name}
               COMMAND ${CMAKE_COMMAND} -DRADM=$<TARGET_FILE:radm_tool>
                       -DFILE=${CMAKE_CURRENT_BINARY_DIR}/meshopt-bad/${name}.glb "-DWANT=${where}"
                       -P ${CMAKE_CURRENT_SOURCE_DIR}/info_rejects.cmake)
      set_tests_properties(gltf_info_rejects_meshopt_${name} PROPERTIES LABELS gltf
                           FIXTURES_REQUIRED gltf_meshopt_files)
    endforeach()
    add_test(NAME gltf_info_box_json
             COMMAND ${REQUIRE} ${REQUIRE_ASSIMP} -- ${CMAKE_COMMAND} -DRADM=$<TARGET_FILE:radm_tool>
                     -DFILE=${ASSIMP_GLTF}/BoxTextured-glTF-Binary/BoxTextured.glb
                     -P ${CMAKE_CURRENT_SOURCE_DIR}/info_box.cmake)
    set_tests_properties(gltf_info_box_json PROPERTIES LABELS gltf SKIP_RETURN_CODE 77)
    if(TARGET gltf_write)
      set(_baked cornell-baked.gltf)
      set(_radm cornell-baked.radm)
      add_test(NAME gltf_validate_cli_moved_radm
               COMMAND ${CMAKE_COMMAND} -DRADM=$<TARGET_FILE:radm_tool>
                       -DGLTF=${CMAKE_CURRENT_BINARY_DIR}/baked/${_baked}
                       -DRADMFILE=${CMAKE_CURRENT_BINARY_DIR}/baked/${_radm}
                       -P ${CMAKE_CURRENT_SOURCE_DIR}/validate_moved.cmake)
      set_tests_properties(gltf_validate_cli_moved_radm PROPERTIES LABELS gltf FIXTURES_REQUIRED gltf_baked)
    endif()
  endif()
endif()

# `radm bake` end to end as a user runs it (bake_cli.py): exit statuses,
# --json, bytes identical across --threads, leave-out rules, empty tiles,
# the Khronos validator and `radm validate` on the baked glTF, a scene
# compressed by EXT_meshopt_compression and quantized, --bounces inf,
# NaN-free bakes of the generator's scenes.
if(NOT TARGET radm_tool OR NOT TARGET radm_scenegen)
  return()
endif()

set(BAKE_CLI_CMD ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/bake_cli.py
    --radm $<TARGET_FILE:radm_tool> --scenegen $<TARGET_FILE:radm_scenegen>)
# The Khronos glTF-Validator (tools/node) and Debian's assimp-testmodels,
# both installed by scripts/setup.sh. bake_cli.py checks for them when it
# runs: missing is a failure under CI=true and "Skipped" (77) elsewhere.
find_program(RADM_NODE node)
if(NOT RADM_NODE)
  set(RADM_NODE node)
endif()
list(APPEND BAKE_CLI_CMD --node ${RADM_NODE} --validator ${PROJECT_SOURCE_DIR}/tools/node/validate.mjs
     --assimp-models /usr/share/assimp/models/glTF2)

# Over ~15 s on the 2-core machine (Release, under load; each radm start
# costs ~0.5 s) is labelled slow: usage 17 s, leaveout 19 s, validate 17 s;
# the others take 3-13 s.
set(BAKE_CLI_SLOW usage leaveout validate convergence)
foreach(case usage input memory json threads leaveout tiles validate meshopt inf generator convergence fins perpatch
             files convert)
  add_test(NAME bake_cli_${case}
           COMMAND ${BAKE_CLI_CMD} --work ${CMAKE_CURRENT_BINARY_DIR}/${case} ${case})
  set(labels bake_cli)
  if(case IN_LIST BAKE_CLI_SLOW)
    list(APPEND labels slow)
  endif()
  set_tests_properties(bake_cli_${case} PROPERTIES LABELS "${labels}" TIMEOUT 300 SKIP_RETURN_CODE 77)
endforeach()
# convergence bakes the Cornell box at 4k, 8k and 16k patches: about 90 s
# alone on the 2-core machine, 2 GiB at 16k
set_tests_properties(bake_cli_convergence PROPERTIES TIMEOUT 1200)

# The outside contract of the `radm` command itself (docs/CLI.md):
# help, version and the usage-error exit status.
if(NOT TARGET radm_tool)
  return()  # engine-only build (RADM_BUILD_TOOLS=OFF): no command to test
endif()
set(RADM_BIN $<TARGET_FILE:radm_tool>)
add_test(NAME cli_help COMMAND ${RADM_BIN} --help)
set_tests_properties(cli_help PROPERTIES PASS_REGULAR_EXPRESSION "usage: radm COMMAND")
add_test(NAME cli_version COMMAND ${RADM_BIN} --version)
set_tests_properties(cli_version PROPERTIES PASS_REGULAR_EXPRESSION "^radm [0-9]+\\.[0-9]+\\.[0-9]+")
add_test(NAME cli_contract COMMAND ${CMAKE_COMMAND} -DRADM=${RADM_BIN}
         -P ${CMAKE_CURRENT_SOURCE_DIR}/cli_contract.cmake)

# The lean radm: validate and info of a .radm on the container library alone
# (at most 25 shared libraries), everything else through radm-full, and a
# clear message when radm-full is not where it belongs.
add_test(NAME cli_lean COMMAND ${CMAKE_COMMAND} -DRADM=${RADM_BIN} -DWORK=${CMAKE_CURRENT_BINARY_DIR}/lean
         -DDATA=${RADM_TEST_DATA} -P ${CMAKE_CURRENT_SOURCE_DIR}/cli_lean.cmake)

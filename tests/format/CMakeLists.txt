# The source formatting (.clang-format): a check, not a build step.
add_test(NAME format_check COMMAND ${CMAKE_COMMAND} -DSOURCE=${PROJECT_SOURCE_DIR}
         -P ${CMAKE_CURRENT_SOURCE_DIR}/format_check.cmake)
set_tests_properties(format_check PROPERTIES SKIP_REGULAR_EXPRESSION "format_check: .*skipped" LABELS format)

# ctest format_check: every C, C++ and header file git tracks is as
# clang-format 14 writes it with the repository's .clang-format (CONTRIBUTING.md).
# Other clang-format versions format some constructs differently, so the
# test is skipped (SKIP_REGULAR_EXPRESSION) without version 14 rather than
# report their differences.
find_program(CF NAMES clang-format-14 clang-format)
if(NOT CF)
  message("format_check: no clang-format: skipped")
  return()
endif()
execute_process(COMMAND ${CF} --version OUTPUT_VARIABLE ver)
if(NOT ver MATCHES "version 14\\.")
  message("format_check: ${ver} is not clang-format 14: skipped")
  return()
endif()
find_program(GIT git)
if(NOT GIT OR NOT EXISTS ${SOURCE}/.git)
  message("format_check: not a git checkout: skipped")
  return()
endif()
execute_process(COMMAND ${GIT} ls-files "*.c" "*.h" "*.cpp" WORKING_DIRECTORY ${SOURCE}
                OUTPUT_VARIABLE files OUTPUT_STRIP_TRAILING_WHITESPACE)
string(REPLACE "\n" ";" files "${files}")
list(FILTER files EXCLUDE REGEX "^tests/data/")
execute_process(COMMAND ${CF} --dry-run --Werror ${files} WORKING_DIRECTORY ${SOURCE}
                RESULT_VARIABLE rc ERROR_VARIABLE out)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "format_check: these files differ from clang-format's output "
                      "(run: clang-format -i $(git ls-files '*.c' '*.h' '*.cpp')):\n${out}")
endif()
list(LENGTH files n)
message("format_check: ${n} files as clang-format writes them")

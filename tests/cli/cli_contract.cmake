# Exit statuses and --help of every subcommand, checked as a user sees them.
function(expect_status want)
  execute_process(COMMAND ${RADM} ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL want)
    message(FATAL_ERROR "radm ${ARGN}: exit ${rc}, expected ${want}\nstdout: ${out}\nstderr: ${err}")
  endif()
  set(LAST_OUT "${out}" PARENT_SCOPE)
  set(LAST_ERR "${err}" PARENT_SCOPE)
endfunction()

expect_status(2)                       # no command
expect_status(2 no-such-command)
if(NOT LAST_ERR MATCHES "unknown command 'no-such-command'")
  message(FATAL_ERROR "unknown command message missing: ${LAST_ERR}")
endif()
expect_status(0 --help)
# Every listed subcommand answers --help with exit 0 and a usage line, and an
# unknown option with exit 2.
string(REGEX MATCHALL "\n  [a-z]+ " cmds "${LAST_OUT}")
foreach(c ${cmds})
  string(STRIP "${c}" c)
  expect_status(0 ${c} --help)
  if(NOT LAST_OUT MATCHES "usage: radm ${c}")
    message(FATAL_ERROR "radm ${c} --help has no usage line: ${LAST_OUT}")
  endif()
  expect_status(2 ${c} --no-such-option)
endforeach()

# Runs CMD with ARGS ('|'-separated) and checks the exit status is WANT and,
# when EXPECT is given, that stdout matches that regular expression.
string(REPLACE "|" ";" args "${ARGS}")
execute_process(COMMAND ${CMD} ${args} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT "${rc}" STREQUAL "${WANT}")
  message(FATAL_ERROR "exit status ${rc}, expected ${WANT}\nstdout: ${out}\nstderr: ${err}")
endif()
if(DEFINED EXPECT AND NOT out MATCHES "${EXPECT}")
  message(FATAL_ERROR "stdout does not match ${EXPECT}\nstdout: ${out}")
endif()
message(STATUS "exit ${rc} as expected; stderr: ${err}")

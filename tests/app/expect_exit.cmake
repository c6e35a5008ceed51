# Runs EXE with ARGS (a list) and checks its exit status (STATUS) and that its output (stdout and
# stderr) matches PATTERN.
execute_process(COMMAND ${EXE} ${ARGS} RESULT_VARIABLE status OUTPUT_VARIABLE output ERROR_VARIABLE errors)
if(NOT status EQUAL ${STATUS})
  message(FATAL_ERROR "expected exit status ${STATUS}, got ${status}:\n${output}\n${errors}")
endif()
if(NOT "${output}${errors}" MATCHES "${PATTERN}")
  message(FATAL_ERROR "the output does not match '${PATTERN}':\n${output}\n${errors}")
endif()
message(STATUS "exit ${status} as expected")

# Runs `siftservo run SCENARIO` and checks that the target was refused at teaching: exit status 1
# and the reason on the output.
execute_process(COMMAND ${EXE} run ${SCENARIO} --out ${OUT} --reteach --force
                RESULT_VARIABLE status OUTPUT_VARIABLE output ERROR_VARIABLE errors)
if(NOT status EQUAL 1)
  message(FATAL_ERROR "expected exit status 1, got ${status}:\n${output}\n${errors}")
endif()
if(NOT output MATCHES "teaching [a-z]+ failed: [0-9]+ verified feature")
  message(FATAL_ERROR "no teaching failure reason in the output:\n${output}\n${errors}")
endif()
if(DEFINED REASON AND NOT output MATCHES "${REASON}")
  message(FATAL_ERROR "the reason does not say '${REASON}':\n${output}")
endif()
message(STATUS "refused as expected")

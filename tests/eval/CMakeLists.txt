# eval tests: merging the domain shards, the rig's handling of a controller that holds, and a
# quick run of the command.
if(NOT TARGET siftservo_eval)
  return()
endif()

siftservo_add_test(NAME eval_unit_tests
  SOURCES test_merge.cpp
  LIBS siftservo_eval LABELS unit)

siftservo_add_test(NAME eval_rig_tests
  SOURCES test_rig.cpp
  LIBS siftservo_eval LABELS render)

add_test(NAME eval_quick_scale_depth
  COMMAND siftservo-eval --quick --only scale_depth --params ${PROJECT_SOURCE_DIR}/eval/params.yaml
          --out ${PROJECT_BINARY_DIR}/test_output/eval --report ${PROJECT_BINARY_DIR}/test_output/eval/report.md)
set_tests_properties(eval_quick_scale_depth PROPERTIES LABELS render TIMEOUT 300
  PASS_REGULAR_EXPRESSION "report written to")

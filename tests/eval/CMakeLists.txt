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

# Run from test_output/ with relative paths, the report in another folder than the results: the
# paths are taken from the current folder and the report's links must resolve from its own.
file(MAKE_DIRECTORY ${PROJECT_BINARY_DIR}/test_output)
add_test(NAME eval_quick_scale_depth
  COMMAND siftservo-eval --quick --only scale_depth --params ${PROJECT_SOURCE_DIR}/eval/params.yaml
          --out eval --report eval_report/report.md
  WORKING_DIRECTORY ${PROJECT_BINARY_DIR}/test_output)
set_tests_properties(eval_quick_scale_depth PROPERTIES LABELS render TIMEOUT 300
  PASS_REGULAR_EXPRESSION "report written to eval_report/report.md"
  FIXTURES_SETUP eval_report)
# The grasp-episode parts, quick: moving (a conveyor, with and without feedforward) and clutter
# (two trays of six objects cleared on the arm).
foreach(part moving clutter)
  add_test(NAME eval_quick_${part}
    COMMAND siftservo-eval --quick --only ${part} --params ${PROJECT_SOURCE_DIR}/eval/params.yaml
            --out eval_${part} --report eval_${part}/report.md
    WORKING_DIRECTORY ${PROJECT_BINARY_DIR}/test_output)
  set_tests_properties(eval_quick_${part} PROPERTIES LABELS "render;e2e" TIMEOUT 300
    PASS_REGULAR_EXPRESSION "report written to eval_${part}/report.md")
endforeach()
add_test(NAME eval_report_links_resolve
  COMMAND ${CMAKE_COMMAND} -DREPORT=${PROJECT_BINARY_DIR}/test_output/eval_report/report.md
          -P ${CMAKE_CURRENT_SOURCE_DIR}/check_report_links.cmake)
set_tests_properties(eval_report_links_resolve PROPERTIES LABELS render FIXTURES_REQUIRED eval_report)
# Progress lines say what they count and how long is left.
add_test(NAME eval_progress_says_what_it_counts
  COMMAND siftservo-eval --quick --only gamma --params ${PROJECT_SOURCE_DIR}/eval/params.yaml --out eval_progress
  WORKING_DIRECTORY ${PROJECT_BINARY_DIR}/test_output)
set_tests_properties(eval_progress_says_what_it_counts PROPERTIES LABELS render TIMEOUT 300
  PASS_REGULAR_EXPRESSION "gamma: rendered views: [0-9]+ of [0-9]+ done \\([0-9]+ %\\), [0-9]+ s so far, about [0-9]+ s left")
# The shards as a cluster runs them: a small domain sweep in 4 shards through GNU parallel
# (Debian's parallel), merged; the merged section equals the unsharded run's.
find_program(SIFTSERVO_GNU_PARALLEL parallel)
if(SIFTSERVO_GNU_PARALLEL)
  add_test(NAME eval_shards_through_gnu_parallel
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/shards.sh $<TARGET_FILE:siftservo-eval>
            ${CMAKE_CURRENT_SOURCE_DIR}/data/shard_params.yaml ${PROJECT_BINARY_DIR}/test_output/eval_shards)
  set_tests_properties(eval_shards_through_gnu_parallel PROPERTIES LABELS render TIMEOUT 600
    PASS_REGULAR_EXPRESSION "merged report of 4 shards equals the unsharded run's")
else()
  message(WARNING "siftservo: eval_shards_through_gnu_parallel needs GNU parallel (Debian's parallel)")
endif()

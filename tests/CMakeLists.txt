find_package(GTest REQUIRED)
include(GoogleTest)

# siftservo_add_test(NAME name SOURCES ... LIBS ... LABELS ...)
# One gtest executable per call; every test case is registered with CTest under the labels given
# (unit, render, e2e, slow). The default suite runs all labels; slow ones are kept lean.
function(siftservo_add_test)
  cmake_parse_arguments(T "" "NAME" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${T_NAME} ${T_SOURCES})
  target_link_libraries(${T_NAME} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main siftservo_warnings)
  target_compile_definitions(${T_NAME} PRIVATE
    SIFTSERVO_SOURCE_DIR="${PROJECT_SOURCE_DIR}" SIFTSERVO_BINARY_DIR="${PROJECT_BINARY_DIR}")
  gtest_discover_tests(${T_NAME} PROPERTIES LABELS "${T_LABELS}" DISCOVERY_TIMEOUT 60)
endfunction()

# Tests of the parts this build has (SIFTSERVO_BUILD_SIM, _APPS, _EVAL).
set(needs_sim grasp robot sim)
foreach(dir servo synth sim robot grasp app eval fuzz_replay)
  if(dir IN_LIST needs_sim AND NOT TARGET sim)
    continue()
  endif()
  if(dir STREQUAL "eval" AND NOT TARGET siftservo_eval)
    continue()
  endif()
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()

# Checks of the tree itself (no build products), part of every run of the suite: includes only
# along the layering table of docs/design.md, and every source formatted with .clang-format.
find_program(SIFTSERVO_PYTHON_FOR_CHECKS NAMES python3 REQUIRED)
add_test(NAME lint_layering COMMAND ${SIFTSERVO_PYTHON_FOR_CHECKS} ${PROJECT_SOURCE_DIR}/scripts/check-layering
                                    ${PROJECT_SOURCE_DIR})
add_test(NAME lint_format COMMAND ${PROJECT_SOURCE_DIR}/scripts/check-format)
set_tests_properties(lint_layering lint_format PROPERTIES LABELS "unit;lint")

# The installed package from a consumer's side: cmake --install into a temporary prefix, then
# examples/consumer configured with find_package(siftservo 0.3 ... COMPONENTS servo), built, run;
# examples/consumer_core with COMPONENTS servo_core; the installed Python module imported.
add_test(NAME package_consumer
  COMMAND ${CMAKE_COMMAND} -DBUILD=${PROJECT_BINARY_DIR} -DSOURCE=${PROJECT_SOURCE_DIR}
          -DWORK=${PROJECT_BINARY_DIR}/test_output/package
          "-DPYTHON_SUBDIR=$<$<TARGET_EXISTS:siftservo_python>:${SIFTSERVO_PYTHON_INSTALL_DIR}>"
          -DPYTHON=${SIFTSERVO_PYTHON_EXECUTABLE} -P ${CMAKE_CURRENT_SOURCE_DIR}/package/consumer.cmake)
set_tests_properties(package_consumer PROPERTIES LABELS "package" TIMEOUT 600)

# The Python module: the pytest suite (python/tests) and the example that servos a camera over a
# warped planar print (examples/python), with PYTHONPATH at the build's module.
if(TARGET siftservo_python)
  execute_process(COMMAND ${SIFTSERVO_PYTHON_EXECUTABLE} -c "import pytest, cv2" RESULT_VARIABLE _python_test_modules
                  OUTPUT_QUIET ERROR_QUIET)
  if(_python_test_modules EQUAL 0)
    add_test(NAME python_pytest
      COMMAND ${SIFTSERVO_PYTHON_EXECUTABLE} -m pytest -q -p no:cacheprovider
              --ignore=${PROJECT_SOURCE_DIR}/python/tests/test_episode.py ${PROJECT_SOURCE_DIR}/python/tests)
    add_test(NAME python_example_servo_planar
      COMMAND ${SIFTSERVO_PYTHON_EXECUTABLE} ${PROJECT_SOURCE_DIR}/examples/python/servo_planar.py)
    set_tests_properties(python_pytest python_example_servo_planar PROPERTIES LABELS "unit;python"
      ENVIRONMENT "PYTHONPATH=${SIFTSERVO_PYTHON_DIR};PYTHONDONTWRITEBYTECODE=1" TIMEOUT 300)
    # The simulator from Python (where the module binds it): the episode tests and the two
    # examples (a law of one's own on the 6-DOF arm; three recorded episodes loaded back).
    if(TARGET demo)
      set(_models ${PROJECT_BINARY_DIR}/test_output/python_models)
      set(_recording ${PROJECT_BINARY_DIR}/test_output/python_recording)
      add_test(NAME python_episode_pytest
        COMMAND ${SIFTSERVO_PYTHON_EXECUTABLE} -m pytest -q -p no:cacheprovider
                ${PROJECT_SOURCE_DIR}/python/tests/test_episode.py)
      add_test(NAME python_example_own_controller
        COMMAND ${SIFTSERVO_PYTHON_EXECUTABLE} ${PROJECT_SOURCE_DIR}/examples/python/own_controller.py)
      add_test(NAME python_example_record_dataset
        COMMAND sh -c "rm -rf '${_recording}' && '${SIFTSERVO_PYTHON_EXECUTABLE}' \
                '${PROJECT_SOURCE_DIR}/examples/python/record_dataset.py' --out '${_recording}'")
      set_tests_properties(python_episode_pytest python_example_own_controller python_example_record_dataset
        PROPERTIES LABELS "e2e;render;python" TIMEOUT 600
        ENVIRONMENT "PYTHONPATH=${SIFTSERVO_PYTHON_DIR};PYTHONDONTWRITEBYTECODE=1;SIFTSERVO_MODEL_CACHE=${_models}")
      set_tests_properties(python_example_own_controller python_example_record_dataset PROPERTIES
        PASS_REGULAR_EXPRESSION "grasp: grasped|recording: .* \\(ok\\)")
    endif()
  else()
    message(WARNING "siftservo: python_pytest and the Python example need pytest and cv2 for "
                    "${SIFTSERVO_PYTHON_EXECUTABLE} (Debian's python3-pytest, python3-opencv)")
  endif()
endif()

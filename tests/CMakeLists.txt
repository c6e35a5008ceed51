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
foreach(dir servo synth sim robot grasp app eval)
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

# The installed package from a consumer's side: cmake --install into a temporary prefix, then
# examples/consumer configured with find_package(siftservo 0.2 ... COMPONENTS servo), built, run.
add_test(NAME package_consumer
  COMMAND ${CMAKE_COMMAND} -DBUILD=${PROJECT_BINARY_DIR} -DSOURCE=${PROJECT_SOURCE_DIR}
          -DWORK=${PROJECT_BINARY_DIR}/test_output/package -P ${CMAKE_CURRENT_SOURCE_DIR}/package/consumer.cmake)
set_tests_properties(package_consumer PROPERTIES LABELS "package" TIMEOUT 600)

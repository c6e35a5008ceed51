# Installs the package into a temporary prefix, builds examples/consumer against it (a project of
# its own, found with find_package) and runs it.
file(REMOVE_RECURSE ${WORK})
execute_process(COMMAND ${CMAKE_COMMAND} --install ${BUILD} --prefix ${WORK}/prefix RESULT_VARIABLE status)
if(NOT status EQUAL 0)
  message(FATAL_ERROR "cmake --install failed (${status})")
endif()
execute_process(COMMAND ${CMAKE_COMMAND} -S ${SOURCE}/examples/consumer -B ${WORK}/build
                        -DCMAKE_PREFIX_PATH=${WORK}/prefix -DCMAKE_BUILD_TYPE=Release RESULT_VARIABLE status)
if(NOT status EQUAL 0)
  message(FATAL_ERROR "configuring examples/consumer against the installed package failed (${status})")
endif()
execute_process(COMMAND ${CMAKE_COMMAND} --build ${WORK}/build RESULT_VARIABLE status)
if(NOT status EQUAL 0)
  message(FATAL_ERROR "building examples/consumer failed (${status})")
endif()
execute_process(COMMAND ${WORK}/build/servo_two_images RESULT_VARIABLE status OUTPUT_VARIABLE output)
message(STATUS "${output}")
if(NOT status EQUAL 0 OR NOT output MATCHES "\nok\n")
  message(FATAL_ERROR "servo_two_images failed (${status}):\n${output}")
endif()
# pkg-config finds the library too, relative to where the prefix was installed.
execute_process(COMMAND ${CMAKE_COMMAND} -E env PKG_CONFIG_PATH=${WORK}/prefix/lib/pkgconfig
                        pkg-config --libs --cflags siftservo OUTPUT_VARIABLE flags RESULT_VARIABLE status)
if(NOT status EQUAL 0 OR NOT flags MATCHES "-lsiftservo_servo")
  message(FATAL_ERROR "pkg-config --libs siftservo: ${status} ${flags}")
endif()

# The source tree as a subproject: C++20 reaches the consumer through the target, and the heavy
# parts (simulator, apps, tests) are off.
execute_process(COMMAND ${CMAKE_COMMAND} -S ${SOURCE}/examples/consumer -B ${WORK}/subproject
                        -DSIFTSERVO_SOURCE=${SOURCE} -DCMAKE_BUILD_TYPE=Release RESULT_VARIABLE status OUTPUT_VARIABLE log)
if(NOT status EQUAL 0)
  message(FATAL_ERROR "configuring examples/consumer with the source tree as a subproject failed:\n${log}")
endif()
execute_process(COMMAND ${CMAKE_COMMAND} --build ${WORK}/subproject --parallel 2 RESULT_VARIABLE status)
if(NOT status EQUAL 0)
  message(FATAL_ERROR "building examples/consumer as a subproject failed (${status})")
endif()
execute_process(COMMAND ${WORK}/subproject/servo_two_images RESULT_VARIABLE status OUTPUT_VARIABLE output)
if(NOT status EQUAL 0)
  message(FATAL_ERROR "servo_two_images (subproject) failed (${status}):\n${output}")
endif()

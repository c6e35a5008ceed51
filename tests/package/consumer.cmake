# Installs the package into a temporary prefix, builds examples/consumer against it (a project of
# its own, found with find_package) and runs it.
file(REMOVE_RECURSE ${WORK})
execute_process(COMMAND ${CMAKE_COMMAND} --install ${BUILD} --prefix ${WORK}/prefix RESULT_VARIABLE status)
if(NOT status EQUAL 0)
  message(FATAL_ERROR "cmake --install failed (${status})")
endif()
# Configures examples/EXAMPLE against the installed prefix into WORK/BUILD_DIR, builds it, runs
# PROGRAM (through `cmake -E env` with the ENV assignments given) and expects "ok" on a line.
function(build_and_run example build_dir program)
  execute_process(COMMAND ${CMAKE_COMMAND} -S ${SOURCE}/examples/${example} -B ${WORK}/${build_dir}
                          -DCMAKE_PREFIX_PATH=${WORK}/prefix -DCMAKE_BUILD_TYPE=Release RESULT_VARIABLE status)
  if(NOT status EQUAL 0)
    message(FATAL_ERROR "configuring examples/${example} against the installed package failed (${status})")
  endif()
  execute_process(COMMAND ${CMAKE_COMMAND} --build ${WORK}/${build_dir} RESULT_VARIABLE status)
  if(NOT status EQUAL 0)
    message(FATAL_ERROR "building examples/${example} failed (${status})")
  endif()
  execute_process(COMMAND ${CMAKE_COMMAND} -E env ${ARGN} ${WORK}/${build_dir}/${program}
                  RESULT_VARIABLE status OUTPUT_VARIABLE output)
  message(STATUS "${output}")
  if(NOT status EQUAL 0 OR NOT output MATCHES "\nok\n")
    message(FATAL_ERROR "${program} failed (${status}):\n${output}")
  endif()
endfunction()

build_and_run(consumer build servo_two_images)
# The core alone (COMPONENTS servo_core, siftservo::servo_core): a consumer with its own tracker,
# whose include path reaches no OpenCV header (examples/consumer_core/main.cpp checks).
build_and_run(consumer_core build_core servo_own_tracker)
# The simulator, arms and gripper (COMPONENTS grasp, siftservo::grasp), when this build has them,
# from the prefix alone: the robot files come from PREFIX/share/siftservo/robots.
file(GLOB_RECURSE sim_targets ${WORK}/prefix/*/siftservoSimTargets.cmake)
if(sim_targets)
  build_and_run(consumer_sim build_sim arm_reach SIFTSERVO_ROBOTS=${WORK}/prefix/share/siftservo/robots)
endif()
# An unknown component is refused with the installed ones named.
file(WRITE ${WORK}/unknown/CMakeLists.txt "cmake_minimum_required(VERSION 3.25)\nproject(u LANGUAGES CXX)\n"
     "find_package(siftservo 0.3 CONFIG REQUIRED COMPONENTS servo_gpu)\n")
execute_process(COMMAND ${CMAKE_COMMAND} -S ${WORK}/unknown -B ${WORK}/unknown/build -DCMAKE_PREFIX_PATH=${WORK}/prefix
                RESULT_VARIABLE status OUTPUT_VARIABLE log ERROR_VARIABLE log)
if(status EQUAL 0 OR NOT log MATCHES "unknown or not installed component 'servo_gpu'")
  message(FATAL_ERROR "COMPONENTS servo_gpu was not refused (${status}):\n${log}")
endif()
# The Python package is installed under the prefix where the build has it.
if(PYTHON_SUBDIR)
  if(NOT EXISTS ${WORK}/prefix/${PYTHON_SUBDIR}/siftservo/__init__.py)
    message(FATAL_ERROR "the Python package is not installed in ${WORK}/prefix/${PYTHON_SUBDIR}")
  endif()
  execute_process(COMMAND ${CMAKE_COMMAND} -E env PYTHONPATH=${WORK}/prefix/${PYTHON_SUBDIR}
                          ${PYTHON} -c "import siftservo; print(siftservo.__file__, siftservo.__version__)"
                  RESULT_VARIABLE status OUTPUT_VARIABLE output ERROR_VARIABLE output)
  message(STATUS "${output}")
  if(NOT status EQUAL 0 OR NOT output MATCHES "${WORK}/prefix/")
    message(FATAL_ERROR "import siftservo from the installed prefix failed (${status}):\n${output}")
  endif()
  # An episode from the installed module: the assets and the scenarios found in the prefix.
  set(episode_script "import siftservo, numpy as np
a, s = siftservo.asset_dir(), siftservo.scenario_dir()
print('assets', a, 'scenarios', s)
assert str(a).startswith('${WORK}/prefix/'), a
assert str(s).startswith('${WORK}/prefix/'), s
e = siftservo.Episode(s / 'paper_experiment.yaml', model_dir='${WORK}/models')
obs, info = e.reset(seed=1)
obs, reward, terminated, truncated, info = e.servo_step()
assert obs['image'].shape == (240, 320, 3) and info['pipeline']['matched'] > 20, info
print('episode ok', info['pipeline']['matched'])
")
  execute_process(COMMAND ${CMAKE_COMMAND} -E env --unset=SIFTSERVO_ASSET_DIR PYTHONPATH=${WORK}/prefix/${PYTHON_SUBDIR}
                          ${PYTHON} -c "${episode_script}"
                  RESULT_VARIABLE status OUTPUT_VARIABLE output ERROR_VARIABLE output)
  message(STATUS "${output}")
  if(NOT status EQUAL 0 OR NOT output MATCHES "episode ok")
    message(FATAL_ERROR "an episode from the installed Python module failed (${status}):\n${output}")
  endif()
endif()

# pkg-config finds the library too, relative to where the prefix was installed.
execute_process(COMMAND ${CMAKE_COMMAND} -E env PKG_CONFIG_PATH=${WORK}/prefix/lib/pkgconfig
                        pkg-config --libs --cflags siftservo OUTPUT_VARIABLE flags RESULT_VARIABLE status)
if(NOT status EQUAL 0 OR NOT flags MATCHES "-lsiftservo_servo -lsiftservo_servo_core")
  message(FATAL_ERROR "pkg-config --libs siftservo: ${status} ${flags}")
endif()
execute_process(COMMAND ${CMAKE_COMMAND} -E env PKG_CONFIG_PATH=${WORK}/prefix/lib/pkgconfig
                        pkg-config --libs --cflags siftservo_core OUTPUT_VARIABLE flags RESULT_VARIABLE status)
if(NOT status EQUAL 0 OR NOT flags MATCHES "-lsiftservo_servo_core" OR flags MATCHES "opencv")
  message(FATAL_ERROR "pkg-config --libs siftservo_core: ${status} ${flags}")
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

# The Python module `import siftservo` (pybind11): the package folder siftservo/ with __init__.py
# and the compiled _siftservo, in ${PROJECT_BINARY_DIR}/python (PYTHONPATH for the tests) and
# installed under ${CMAKE_INSTALL_PREFIX}/${SIFTSERVO_PYTHON_INSTALL_DIR}.
#
# The interpreter: -DPython3_EXECUTABLE=... chooses one; otherwise the first of the python3 on PATH
# and /usr/bin/python3 that imports numpy (a pyenv or conda shim without numpy is passed over for
# Debian's, which has python3-numpy and python3-pytest from scripts/packages.txt).
if(NOT DEFINED CACHE{Python3_EXECUTABLE})
  find_program(_siftservo_path_python python3)
  foreach(_candidate ${_siftservo_path_python} /usr/bin/python3)
    if(EXISTS "${_candidate}")
      execute_process(COMMAND ${_candidate} -c "import numpy" RESULT_VARIABLE _status OUTPUT_QUIET ERROR_QUIET)
      if(_status EQUAL 0)
        set(Python3_EXECUTABLE ${_candidate} CACHE FILEPATH "Python interpreter of the siftservo module and its tests")
        break()
      endif()
    endif()
  endforeach()
endif()
find_package(Python3 3.8 COMPONENTS Interpreter Development.Module)
if(Python3_FOUND)
  find_package(pybind11 2.6 CONFIG QUIET)
endif()
if(NOT Python3_FOUND OR NOT pybind11_FOUND)
  message(STATUS "siftservo: the Python module is not built (Python's headers or pybind11 not found: "
                 "Debian's python3-dev and pybind11-dev)")
  return()
endif()
message(STATUS "siftservo: the Python module for ${Python3_EXECUTABLE} (${Python3_VERSION}), pybind11 ${pybind11_VERSION}")

# No link-time optimisation of the module (pybind11 would add it in Release): minutes of a
# 2-core build for nothing measurable, the servo libraries themselves are not LTO objects.
set(CMAKE_INTERPROCEDURAL_OPTIMIZATION OFF)
pybind11_add_module(siftservo_python MODULE src/module.cpp src/bind_control.cpp)
set(SIFTSERVO_PYTHON_DIR ${PROJECT_BINARY_DIR}/python PARENT_SCOPE)
set_target_properties(siftservo_python PROPERTIES OUTPUT_NAME _siftservo
                      LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/python/siftservo)
target_link_libraries(siftservo_python PRIVATE servo opencv_core siftservo_warnings)
# The simulator half (siftservo.Episode, Scenario, load_recording's writer): where the
# demonstrator library is built. Its static libraries go into the module, so they are compiled
# position-independent.
if(TARGET demo)
  target_sources(siftservo_python PRIVATE src/bind_episode.cpp)
  target_compile_definitions(siftservo_python PRIVATE SIFTSERVO_PYTHON_EPISODE=1
    SIFTSERVO_SOURCE_SCENARIO_DIR="${PROJECT_SOURCE_DIR}/scenarios"
    SIFTSERVO_INSTALL_SCENARIO_DIR="${CMAKE_INSTALL_FULL_DATADIR}/siftservo/scenarios")
  target_link_libraries(siftservo_python PRIVATE demo)
  set_target_properties(demo grasp sim robot synth siftservo_plot siftservo_cli siftservo_version
                        PROPERTIES POSITION_INDEPENDENT_CODE ON)
endif()
configure_file(siftservo/__init__.py ${PROJECT_BINARY_DIR}/python/siftservo/__init__.py @ONLY)
configure_file(siftservo/recording.py ${PROJECT_BINARY_DIR}/python/siftservo/recording.py COPYONLY)

set(SIFTSERVO_PYTHON_INSTALL_DIR
    ${CMAKE_INSTALL_LIBDIR}/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/site-packages
    CACHE STRING "Where the siftservo package goes under the install prefix (add PREFIX/THIS to PYTHONPATH)")
install(TARGETS siftservo_python LIBRARY DESTINATION ${SIFTSERVO_PYTHON_INSTALL_DIR}/siftservo)
install(FILES ${PROJECT_BINARY_DIR}/python/siftservo/__init__.py ${PROJECT_BINARY_DIR}/python/siftservo/recording.py
        DESTINATION ${SIFTSERVO_PYTHON_INSTALL_DIR}/siftservo)

# The pytest suite and the example (tests/CMakeLists.txt registers them).
set(SIFTSERVO_PYTHON_EXECUTABLE ${Python3_EXECUTABLE} PARENT_SCOPE)

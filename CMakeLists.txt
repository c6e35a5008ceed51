cmake_minimum_required(VERSION 3.25)
project(siftservo VERSION 0.1.0 LANGUAGES C CXX)

# Release by default: the servo loop and the tests are numeric and slow in Debug.
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(SIFTSERVO_WERROR "Treat warnings as errors (on in CI)" OFF)
option(SIFTSERVO_BUILD_TESTS "Build the test suite" ON)

# Warnings for the project's own targets (third-party headers are included as SYSTEM).
add_library(siftservo_warnings INTERFACE)
target_compile_options(siftservo_warnings INTERFACE -Wall -Wextra -Wpedantic
  $<$<BOOL:${SIFTSERVO_WERROR}>:-Werror>)

# Bit-for-bit determinism: no fused multiply-add contraction differences across TUs.
add_compile_options(-ffp-contract=off)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs features2d calib3d)

# Each folder is one library target; dependencies point downward only
# (servo and sim never include each other; nothing includes app).
add_subdirectory(plot)
add_subdirectory(servo)
add_subdirectory(synth)
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/sim/CMakeLists.txt)
  add_subdirectory(sim)
endif()
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/grasp/CMakeLists.txt)
  add_subdirectory(grasp)
endif()
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/assets/CMakeLists.txt)
  add_subdirectory(assets)
endif()
add_subdirectory(app)
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/bench/CMakeLists.txt)
  add_subdirectory(bench)
endif()
add_subdirectory(eval)

if(SIFTSERVO_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

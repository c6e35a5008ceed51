cmake_minimum_required(VERSION 3.25)
project(siftservo VERSION 0.3.0 LANGUAGES C CXX)

# Release by default: the servo loop and the tests are numeric and slow in Debug. A parent
# project that adds this tree keeps its own build type and standard (consumers get C++20 from the
# targets' compile features).
if(PROJECT_IS_TOP_LEVEL AND NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

if(PROJECT_IS_TOP_LEVEL)
  set(CMAKE_CXX_STANDARD 20)
  set(CMAKE_CXX_STANDARD_REQUIRED ON)
  set(CMAKE_CXX_EXTENSIONS OFF)
  set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
endif()

option(SIFTSERVO_WERROR "Treat warnings as errors (on in CI)" OFF)
# The heavy parts default off when this tree is a subproject: the servo library needs only Eigen
# and OpenCV.
option(SIFTSERVO_BUILD_SIM "Build the simulator, the gripper and the generated assets (Bullet, assimp, EGL)"
       ${PROJECT_IS_TOP_LEVEL})
option(SIFTSERVO_BUILD_APPS "Build the siftservo command and the benchmarks" ${PROJECT_IS_TOP_LEVEL})
option(SIFTSERVO_BUILD_EVAL "Build siftservo-eval (needs the simulator)" ${PROJECT_IS_TOP_LEVEL})
option(SIFTSERVO_BUILD_TESTS "Build the test suite" ${PROJECT_IS_TOP_LEVEL})
option(SIFTSERVO_BUILD_PYTHON "Build the Python module (when Python's headers and pybind11 are found)"
       ${PROJECT_IS_TOP_LEVEL})

# Fuzz targets (fuzz/, scripts/run-fuzz): clang's libFuzzer with AddressSanitizer and
# UndefinedBehaviorSanitizer; every target of the build gets the sanitizers and the coverage
# instrumentation, the fuzz targets link libFuzzer.
option(SIFTSERVO_FUZZ "Build the fuzz targets in fuzz/ (clang only: libFuzzer, ASan, UBSan)" OFF)
if(SIFTSERVO_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang" OR NOT CMAKE_C_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "SIFTSERVO_FUZZ=ON needs clang (libFuzzer) as the C and C++ compiler, not "
      "${CMAKE_CXX_COMPILER_ID}: configure with -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ "
      "(scripts/run-fuzz does)")
  endif()
  if(NOT SIFTSERVO_BUILD_SIM OR NOT SIFTSERVO_BUILD_APPS)
    message(FATAL_ERROR "SIFTSERVO_FUZZ=ON needs SIFTSERVO_BUILD_SIM and SIFTSERVO_BUILD_APPS (the readers)")
  endif()
  add_compile_options(-fsanitize=address,undefined,fuzzer-no-link -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

# Warnings for the project's own targets (third-party headers are included as SYSTEM).
add_library(siftservo_warnings INTERFACE)
target_compile_options(siftservo_warnings INTERFACE -Wall -Wextra -Wpedantic
  $<$<BOOL:${SIFTSERVO_WERROR}>:-Werror>)

# Bit-for-bit determinism: no fused multiply-add contraction differences across TUs.
add_compile_options(-ffp-contract=off)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs features2d calib3d video)

# Each folder is one library target; dependencies point downward only
# (servo and sim never include each other; nothing includes app).
add_subdirectory(servo)
if(SIFTSERVO_FUZZ)
  # The sanitizers' checks keep clang from vectorising the `omp simd` loops of pair_sums.cpp,
  # which it reports as a warning (-Wpass-failed).
  target_compile_options(servo_core PRIVATE -Wno-pass-failed)
endif()
if(SIFTSERVO_BUILD_SIM OR SIFTSERVO_BUILD_APPS OR SIFTSERVO_BUILD_EVAL OR SIFTSERVO_BUILD_TESTS)
  add_subdirectory(plot)
  add_subdirectory(synth)
endif()
if(SIFTSERVO_BUILD_SIM)
  add_subdirectory(sim)
  add_subdirectory(robot)
  add_subdirectory(grasp)
  add_subdirectory(assets)
endif()
if(SIFTSERVO_BUILD_APPS OR SIFTSERVO_BUILD_EVAL)
  add_subdirectory(cli)
endif()
if(SIFTSERVO_BUILD_SIM AND (SIFTSERVO_BUILD_APPS OR SIFTSERVO_BUILD_EVAL))
  add_subdirectory(demo)
endif()
if(SIFTSERVO_BUILD_APPS)
  add_subdirectory(app)
  add_subdirectory(bench)
endif()
if(SIFTSERVO_BUILD_EVAL)
  add_subdirectory(eval)
endif()
if(SIFTSERVO_BUILD_PYTHON)
  add_subdirectory(python)
endif()

# The installed package: the servo libraries, their headers, siftservoConfig.cmake (find_package
# with COMPONENTS servo or servo_core), siftservo.pc, siftservo_core.pc and the Python module.
include(cmake/Package.cmake)

if(SIFTSERVO_FUZZ)
  add_subdirectory(fuzz)
endif()

if(SIFTSERVO_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

# eval: the evaluation programs that reproduce the paper's measurements on rendered frames
# (docs/report.md). Needs the simulator; the ViSP baseline is built only when ViSP is found.
if(NOT TARGET sim)
  message(STATUS "eval: sim target missing, evaluation not built")
  return()
endif()
find_package(yaml-cpp REQUIRED)
add_library(siftservo_eval STATIC src/rig.cpp src/harness.cpp src/controllers.cpp src/part_gamma.cpp
  src/part_scale_depth.cpp src/part_trajectories.cpp src/part_tilt.cpp src/part_domain.cpp src/part_hemisphere.cpp
  src/part_roll.cpp src/part_occlusion.cpp src/part_compute.cpp src/part_matching.cpp src/objects_missing.cpp
  src/stats.cpp)
target_include_directories(siftservo_eval PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(siftservo_eval PUBLIC servo synth sim grasp siftservo_plot yaml-cpp PRIVATE opencv_imgproc opencv_imgcodecs siftservo_warnings)
# Part 13 (objects) runs the demonstrator's grasp episodes.
if(TARGET demo)
  target_sources(siftservo_eval PRIVATE src/objects.cpp src/part_moving.cpp src/part_clutter.cpp)
  target_link_libraries(siftservo_eval PRIVATE demo)
  target_compile_definitions(siftservo_eval PUBLIC SIFTSERVO_HAVE_OBJECTS=1)
endif()

find_package(VISP QUIET COMPONENTS visp_core visp_vs visp_visual_features visp_vision)
if(VISP_FOUND)
  message(STATUS "eval: ViSP ${VISP_VERSION} found, building the ViSP baseline")
  # ViSP 3.5's headers are not valid C++20: only visp_law.cpp sees them, compiled as C++17.
  add_library(siftservo_visp_law STATIC src/visp_law.cpp)
  set_target_properties(siftservo_visp_law PROPERTIES CXX_STANDARD 17)
  target_include_directories(siftservo_visp_law SYSTEM PRIVATE ${VISP_INCLUDE_DIRS})
  target_link_libraries(siftservo_visp_law PRIVATE ${VISP_LIBRARIES})
  target_sources(siftservo_eval PRIVATE src/visp_baseline.cpp)
  target_link_libraries(siftservo_eval PRIVATE siftservo_visp_law)
  target_compile_definitions(siftservo_eval PUBLIC SIFTSERVO_HAVE_VISP=1
    PRIVATE SIFTSERVO_VISP_VERSION="${VISP_VERSION}")
else()
  message(STATUS "eval: ViSP not found, the ViSP baseline is not built")
  target_sources(siftservo_eval PRIVATE src/visp_missing.cpp)
endif()

add_executable(siftservo-eval src/main.cpp)
# VISPConfig.cmake sets CMAKE_CXX_STANDARD for the rest of this folder: keep the project's standard.
set_target_properties(siftservo-eval PROPERTIES CXX_STANDARD 20)
target_link_libraries(siftservo-eval PRIVATE siftservo_eval siftservo_cli siftservo_warnings)
target_compile_definitions(siftservo-eval PRIVATE SIFTSERVO_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# The full-frame and the fast perception pipelines side by side (part 9), built into bench/.
add_executable(siftservo_pipeline_bench ${PROJECT_SOURCE_DIR}/bench/pipeline_bench.cpp)
set_target_properties(siftservo_pipeline_bench PROPERTIES CXX_STANDARD 20
  RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bench)
target_link_libraries(siftservo_pipeline_bench PRIVATE siftservo_eval siftservo_warnings)
target_compile_definitions(siftservo_pipeline_bench PRIVATE SIFTSERVO_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# Servo core per step against the number of matched features (Google Benchmark), built into bench/.
find_package(benchmark QUIET)
if(benchmark_FOUND)
  add_executable(siftservo_servo_core_bench ${PROJECT_SOURCE_DIR}/bench/servo_core_bench.cpp)
  set_target_properties(siftservo_servo_core_bench PROPERTIES CXX_STANDARD 20
    RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bench)
  target_link_libraries(siftservo_servo_core_bench PRIVATE siftservo_eval benchmark::benchmark siftservo_warnings)
endif()

# Timing programs; never part of the test suite. Run: <build>/bench/siftservo_sim_bench
if(TARGET sim)
  add_executable(siftservo_sim_bench sim_bench.cpp)
  target_link_libraries(siftservo_sim_bench PRIVATE sim opencv_features2d opencv_imgproc siftservo_warnings)
  target_compile_definitions(siftservo_sim_bench PRIVATE SIFTSERVO_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  # The guarded mesh import against the in-process one. Run: <build>/bench/siftservo_import_bench
  add_executable(siftservo_import_bench import_bench.cpp)
  target_link_libraries(siftservo_import_bench PRIVATE sim siftservo_warnings)
endif()
# Servo loop rate (render, SIFT, match, moments + control). Run: <build>/bench/siftservo_loop_rate
if(TARGET demo)
  add_executable(siftservo_loop_rate loop_rate.cpp)
  target_link_libraries(siftservo_loop_rate PRIVATE demo siftservo_warnings)
  target_compile_definitions(siftservo_loop_rate PRIVATE SIFTSERVO_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()
# The soak run: many episodes in one process, memory and descriptors measured. Run:
# <build>/bench/siftservo_soak [--episodes 200] [--renderer-per-episode]
if(TARGET demo)
  add_executable(siftservo_soak soak.cpp)
  target_link_libraries(siftservo_soak PRIVATE demo siftservo_warnings)
  target_compile_definitions(siftservo_soak PRIVATE SIFTSERVO_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()
# siftservo_servo_core_bench (servo_core_bench.cpp) is defined in eval/CMakeLists.txt: it uses the
# compute part's synthetic fixture.
# siftservo_pipeline_bench (pipeline_bench.cpp) is defined in eval/CMakeLists.txt: it needs the evaluation rig.
# The servo's estimates near the reference (the fine phase's bias), by pixel sampling. Run:
# <build>/bench/siftservo_estimate_bias [SCENARIO.yaml ...] [--poses N]
if(TARGET demo)
  add_executable(siftservo_estimate_bias estimate_bias.cpp)
  target_link_libraries(siftservo_estimate_bias PRIVATE demo siftservo_warnings)
  target_compile_definitions(siftservo_estimate_bias PRIVATE SIFTSERVO_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()

# demo: the grasp demonstrator as a library: scenario loading and validation, teaching, the
# episode loop, the observer and the demo video, the run's outputs (summary, log, frames, plots)
# and the arm set-up. The command line (app/), the evaluation, the benchmarks, the fuzz targets
# and the tests use it; it never includes app/.
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS imgcodecs imgproc)
add_library(demo STATIC
  src/scenario.cpp
  src/camera_file.cpp
  src/observer.cpp
  src/teach.cpp
  src/estimate_bias.cpp
  src/episode.cpp
  src/episode_step.cpp
  src/episode_teaching.cpp
  src/episode_motion.cpp
  src/episode_pick.cpp
  src/episode_video.cpp
  src/randomize.cpp
  src/recording.cpp
  src/episode_observer.cpp
  src/video.cpp
  src/outputs.cpp
  src/robot_setup.cpp
)
target_include_directories(demo PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(demo PUBLIC grasp sim servo synth siftservo_plot siftservo_cli opencv_core opencv_imgproc opencv_imgcodecs
  PRIVATE siftservo_sim_private yaml-cpp nlohmann_json::nlohmann_json siftservo_warnings)

# The committed scenarios, installed beside the assets (PREFIX/share/siftservo/scenarios; the
# Python module's siftservo.scenario_dir() finds them).
include(GNUInstallDirs)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/scenarios/ DESTINATION ${CMAKE_INSTALL_DATADIR}/siftservo/scenarios
        FILES_MATCHING PATTERN "*.yaml" PATTERN "README.md")

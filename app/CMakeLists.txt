# app: the `siftservo` command line only (the demonstrator is the demo library, the shared
# command-line helpers are cli/).
find_package(CLI11 CONFIG REQUIRED)
find_package(nlohmann_json 3 REQUIRED)

# `servo` (your own frames: a folder, a video file or a camera) needs only the servo library.
find_package(OpenCV REQUIRED COMPONENTS videoio imgcodecs imgproc)
add_executable(siftservo main.cpp synth_command.cpp servo_command.cpp)
target_link_libraries(siftservo PRIVATE servo synth siftservo_cli nlohmann_json::nlohmann_json
  opencv_videoio opencv_imgcodecs opencv_imgproc siftservo_warnings)
# Commands that need the simulator are compiled in when the sim target exists.
if(TARGET sim AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/render_command.cpp)
  target_sources(siftservo PRIVATE render_command.cpp)
  target_link_libraries(siftservo PRIVATE sim siftservo_sim_private siftservo_plot)
  target_compile_definitions(siftservo PRIVATE SIFTSERVO_HAVE_SIM=1)
endif()
# The grasp demonstrator (teach, run) needs the gripper library.
if(TARGET demo)
  target_sources(siftservo PRIVATE run_command.cpp)
  target_link_libraries(siftservo PRIVATE demo)
  target_compile_definitions(siftservo PRIVATE SIFTSERVO_HAVE_GRASP=1)
endif()

# Installed with the package (PREFIX/bin/siftservo finds the assets in PREFIX/share/siftservo).
include(GNUInstallDirs)
install(TARGETS siftservo RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

# app: the composition root and the `siftservo` command line.
find_package(CLI11 CONFIG REQUIRED)
find_package(nlohmann_json 3 REQUIRED)

# The tool version and the git revision, regenerated at every build (rewritten only on change).
add_custom_target(siftservo_version_source
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DVERSION=${PROJECT_VERSION}
          -DOUTPUT=${CMAKE_CURRENT_BINARY_DIR}/version.cpp -P ${CMAKE_CURRENT_SOURCE_DIR}/version.cmake
  BYPRODUCTS ${CMAKE_CURRENT_BINARY_DIR}/version.cpp
  COMMENT "siftservo version and git revision")
add_library(siftservo_version STATIC ${CMAKE_CURRENT_BINARY_DIR}/version.cpp)
add_dependencies(siftservo_version siftservo_version_source)
target_include_directories(siftservo_version PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})

# The shared command line (CLI11, header-only: Debian's libcli11-dev).
add_library(siftservo_cli STATIC cli.cpp)
target_include_directories(siftservo_cli PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(siftservo_cli PUBLIC siftservo_version PRIVATE siftservo_warnings)
target_link_libraries(siftservo_cli PUBLIC CLI11::CLI11)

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
if(TARGET grasp AND TARGET sim AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/run_command.cpp)
  find_package(yaml-cpp REQUIRED)
  add_library(siftservo_app STATIC scenario.cpp observer.cpp teach.cpp episode.cpp video.cpp outputs.cpp robot_setup.cpp)
  target_include_directories(siftservo_app PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(siftservo_app PUBLIC grasp sim servo synth siftservo_plot siftservo_cli opencv_imgproc
    opencv_imgcodecs PRIVATE siftservo_sim_private yaml-cpp nlohmann_json::nlohmann_json siftservo_warnings)
  target_sources(siftservo PRIVATE run_command.cpp)
  target_link_libraries(siftservo PRIVATE siftservo_app)
  target_compile_definitions(siftservo PRIVATE SIFTSERVO_HAVE_GRASP=1)
endif()

# Installed with the package (PREFIX/bin/siftservo finds the assets in PREFIX/share/siftservo).
include(GNUInstallDirs)
install(TARGETS siftservo RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

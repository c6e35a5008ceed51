# app: the composition root and the `siftservo` command line.
add_executable(siftservo main.cpp synth_command.cpp json_writer.cpp)
target_link_libraries(siftservo PRIVATE servo synth siftservo_warnings)
# Commands that need the simulator are compiled in when the sim target exists.
if(TARGET sim AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/render_command.cpp)
  target_sources(siftservo PRIVATE render_command.cpp)
  target_link_libraries(siftservo PRIVATE sim)
  target_compile_definitions(siftservo PRIVATE SIFTSERVO_HAVE_SIM=1)
endif()
# The grasp demonstrator (teach, run) needs the gripper library.
if(TARGET grasp AND TARGET sim AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/run_command.cpp)
  find_package(yaml-cpp REQUIRED)
  add_library(siftservo_app STATIC scenario.cpp teach.cpp episode.cpp outputs.cpp json_writer.cpp)
  target_include_directories(siftservo_app PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(siftservo_app PUBLIC grasp sim servo synth siftservo_plot opencv_imgproc opencv_imgcodecs
    PRIVATE yaml-cpp siftservo_warnings)
  target_sources(siftservo PRIVATE run_command.cpp)
  target_link_libraries(siftservo PRIVATE siftservo_app)
  target_compile_definitions(siftservo PRIVATE SIFTSERVO_HAVE_GRASP=1)
endif()

# app: the composition root and the `siftservo` command line.
add_executable(siftservo main.cpp synth_command.cpp json_writer.cpp)
target_link_libraries(siftservo PRIVATE servo synth siftservo_warnings)
# Commands that need the simulator are compiled in when the sim target exists.
if(TARGET sim AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/render_command.cpp)
  target_sources(siftservo PRIVATE render_command.cpp)
  target_link_libraries(siftservo PRIVATE sim)
  target_compile_definitions(siftservo PRIVATE SIFTSERVO_HAVE_SIM=1)
endif()

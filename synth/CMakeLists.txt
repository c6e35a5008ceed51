# synth: a synthetic planar scene of keypoints projected by a pinhole camera, and the
# closed servo loop over it. Depends on servo_core only (no rendering, no physics).
add_library(synth src/planar_scene.cpp src/synthetic_servo.cpp)
add_library(siftservo::synth ALIAS synth)
target_include_directories(synth PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(synth PUBLIC servo_core PRIVATE siftservo_warnings)

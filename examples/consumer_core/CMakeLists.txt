# A project of its own that uses only the OpenCV-free core of the installed siftservo package
# (your own tracker supplies the keypoints):
#   cmake -S examples/consumer_core -B build-core -DCMAKE_PREFIX_PATH=/path/to/prefix
#   cmake --build build-core && build-core/servo_own_tracker
cmake_minimum_required(VERSION 3.25)
project(siftservo_consumer_core LANGUAGES CXX)

find_package(siftservo 0.3 CONFIG REQUIRED COMPONENTS servo_core)

add_executable(servo_own_tracker main.cpp)
target_link_libraries(servo_own_tracker PRIVATE siftservo::servo_core)

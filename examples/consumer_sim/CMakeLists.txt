# A project of its own that uses the installed simulator, arms and gripper:
#   cmake -S examples/consumer_sim -B build-sim -DCMAKE_PREFIX_PATH=/path/to/prefix
#   cmake --build build-sim && build-sim/arm_reach
cmake_minimum_required(VERSION 3.25)
project(siftservo_consumer_sim LANGUAGES CXX)

find_package(siftservo 0.3 CONFIG REQUIRED COMPONENTS grasp)

add_executable(arm_reach main.cpp)
target_link_libraries(arm_reach PRIVATE siftservo::grasp)

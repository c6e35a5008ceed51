# A project of its own that uses the installed siftservo package:
#   cmake -S examples/consumer -B build-consumer -DCMAKE_PREFIX_PATH=/path/to/prefix
#   cmake --build build-consumer && build-consumer/servo_two_images
# or the source tree as a subproject (only the servo library is built then):
#   cmake -S examples/consumer -B build-consumer -DSIFTSERVO_SOURCE=/path/to/siftservo
cmake_minimum_required(VERSION 3.25)
project(siftservo_consumer LANGUAGES CXX)

if(SIFTSERVO_SOURCE)
  add_subdirectory(${SIFTSERVO_SOURCE} siftservo)
else()
  find_package(siftservo 0.3 CONFIG REQUIRED COMPONENTS servo)
endif()
find_package(OpenCV REQUIRED COMPONENTS core imgproc)

add_executable(servo_two_images main.cpp)
target_link_libraries(servo_two_images PRIVATE siftservo::servo opencv_imgproc)

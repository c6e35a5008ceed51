# plot: line and scatter charts drawn with OpenCV into PNG files (no plotting dependency).
add_library(siftservo_plot STATIC src/plot.cpp)
target_include_directories(siftservo_plot PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_include_directories(siftservo_plot SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
target_link_libraries(siftservo_plot PUBLIC opencv_core PRIVATE opencv_imgproc opencv_imgcodecs $<BUILD_INTERFACE:siftservo_warnings>)

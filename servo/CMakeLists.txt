# servo: the paper's method. Eigen + OpenCV (features2d, calib3d) only.
add_library(servo
  src/geometry.cpp
  src/moments.cpp
  src/interaction.cpp
  src/controller.cpp
  src/planar_pose.cpp
  src/confidence.cpp
  src/view_selection.cpp
  src/sift_extractor.cpp
  src/matcher.cpp
  src/identification.cpp
  src/reference_model.cpp
)
add_library(siftservo::servo ALIAS servo)
target_include_directories(servo PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_include_directories(servo SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
target_link_libraries(servo PUBLIC Eigen3::Eigen opencv_core opencv_features2d
  PRIVATE opencv_imgproc opencv_calib3d siftservo_warnings)

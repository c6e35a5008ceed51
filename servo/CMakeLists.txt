# servo: the paper's method. Eigen + OpenCV (features2d, calib3d) only.
include(GNUInstallDirs)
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
# Installed as libsiftservo_servo.a, imported by consumers as siftservo::servo.
set_target_properties(servo PROPERTIES OUTPUT_NAME siftservo_servo EXPORT_NAME servo)
target_compile_features(servo PUBLIC cxx_std_20)
target_include_directories(servo PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                                        $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(servo PUBLIC Eigen3::Eigen opencv_core opencv_features2d
  PRIVATE opencv_imgproc opencv_calib3d $<BUILD_INTERFACE:siftservo_warnings>)

# The paper's method in two libraries:
#  servo_core: visual moments, interaction rows, controllers, geometry, planar pose, confidence and
#              task-space types. Its headers (core/include) need Eigen only, for people with their
#              own tracker; OpenCV's calib3d (IPPE and SQPnP for the staged controller's planar
#              pose) is linked privately.
#  servo:      SIFT extraction, matching, identification, reference models (OpenCV core and
#              features2d in its headers; imgproc and calib3d private), on top of servo_core.
include(GNUInstallDirs)

add_library(servo_core
  core/src/geometry.cpp
  core/src/task_space.cpp
  core/src/moments.cpp
  core/src/interaction.cpp
  core/src/controller.cpp
  core/src/staged_law.cpp
  core/src/moment_laws.cpp
  core/src/planar_pose.cpp
  core/src/confidence.cpp
  core/src/pair_sums.cpp
  core/src/target_motion.cpp
)
add_library(siftservo::servo_core ALIAS servo_core)
# Installed as libsiftservo_servo_core.a, imported by consumers as siftservo::servo_core.
set_target_properties(servo_core PROPERTIES OUTPUT_NAME siftservo_servo_core EXPORT_NAME servo_core)
target_compile_features(servo_core PUBLIC cxx_std_20)
# Position-independent, so that shared libraries (the Python module, a consumer's plugin) can link
# the static libraries.
set_target_properties(servo_core PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_include_directories(servo_core PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/core/include>
                                             $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
# The pass over the point pairs (core/src/pair_sums.cpp) is written for the compiler's vectoriser:
# its reductions are marked with OpenMP's simd directive (no threads, no OpenMP runtime).
# -fno-math-errno and -fno-trapping-math let the square roots and divisions there be vector
# instructions (with errno or traps to honour, the loops do not vectorise); neither changes a
# value: the square root and the division are correctly rounded either way.
target_compile_options(servo_core PRIVATE
  $<$<CXX_COMPILER_ID:GNU,Clang>:-fopenmp-simd -fno-math-errno -fno-trapping-math>)
target_link_libraries(servo_core PUBLIC Eigen3::Eigen
  PRIVATE opencv_core opencv_calib3d $<BUILD_INTERFACE:siftservo_warnings>)

add_library(servo
  src/view_selection.cpp
  src/visual_servo.cpp
  src/sift_extractor.cpp
  src/matcher.cpp
  src/identification.cpp
  src/reference_model.cpp
  src/tracker.cpp
  src/edge_tracker.cpp
)
add_library(siftservo::servo ALIAS servo)
# Installed as libsiftservo_servo.a, imported by consumers as siftservo::servo.
set_target_properties(servo PROPERTIES OUTPUT_NAME siftservo_servo EXPORT_NAME servo)
target_compile_features(servo PUBLIC cxx_std_20)
set_target_properties(servo PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_include_directories(servo PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                                        $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(servo PUBLIC servo_core Eigen3::Eigen opencv_core opencv_features2d
  PRIVATE opencv_imgproc opencv_calib3d opencv_video $<BUILD_INTERFACE:siftservo_warnings>)
# The matcher's descriptor loops vectorise only without errno and traps to honour (values are the
# same: see servo_core above).
set_source_files_properties(src/matcher.cpp PROPERTIES COMPILE_OPTIONS
  "$<$<CXX_COMPILER_ID:GNU,Clang>:-fno-math-errno;-fno-trapping-math>")

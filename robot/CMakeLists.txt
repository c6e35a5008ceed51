# robot: arms from URDF files (urdfdom), their kinematics and twist-to-joint mapping (Eigen), and
# their Bullet btMultiBody in a sim::World. Depends on sim; urdfdom and Bullet stay private.
find_package(urdfdom REQUIRED)
add_library(robot
  src/arm.cpp
  src/kinematics.cpp
  src/model.cpp
)
add_library(siftservo::robot ALIAS robot)
target_include_directories(robot PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_definitions(robot PRIVATE SIFTSERVO_ROBOT_DIR="${PROJECT_SOURCE_DIR}/assets/robots")
target_link_libraries(robot
  PUBLIC sim Eigen3::Eigen
  PRIVATE siftservo_sim_private urdfdom::urdfdom_model siftservo::bullet siftservo_warnings)

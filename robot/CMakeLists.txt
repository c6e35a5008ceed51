include(GNUInstallDirs)
# robot: arms from URDF files (urdfdom), their kinematics and twist-to-joint mapping (Eigen), and
# their Bullet btMultiBody in a sim::World. Depends on sim; urdfdom and Bullet stay private.
find_package(urdfdom REQUIRED)
add_library(robot
  src/arm.cpp
  src/kinematics.cpp
  src/model.cpp
)
add_library(siftservo::robot ALIAS robot)
target_include_directories(robot PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                                  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_compile_definitions(robot PRIVATE SIFTSERVO_ROBOT_DIR="${PROJECT_SOURCE_DIR}/assets/robots"
  SIFTSERVO_INSTALL_ROBOT_DIR="${CMAKE_INSTALL_FULL_DATADIR}/siftservo/robots")
# Installed with the package: the installed library finds them in PREFIX/share/siftservo/robots.
install(FILES ${PROJECT_SOURCE_DIR}/assets/robots/katana5.urdf ${PROJECT_SOURCE_DIR}/assets/robots/arm6.urdf
        DESTINATION ${CMAKE_INSTALL_DATADIR}/siftservo/robots)
target_link_libraries(robot
  PUBLIC sim Eigen3::Eigen
  PRIVATE $<BUILD_INTERFACE:siftservo_sim_private> urdfdom::urdfdom_model siftservo::bullet
          $<BUILD_INTERFACE:siftservo_warnings>)

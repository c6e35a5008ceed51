include(GNUInstallDirs)
# grasp: the parallel-jaw gripper as Bullet bodies and motors, the grasp sequencer and its
# success check. Depends on sim (world, draw items) and servo (its twist type); Bullet stays
# private (reached through sim/bullet_access.hpp, a private header of sim).
add_library(grasp
  src/camera.cpp
  src/gripper.cpp
  src/sequencer.cpp
)
add_library(siftservo::grasp ALIAS grasp)
target_include_directories(grasp PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                                  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(grasp
  PUBLIC sim robot servo
  PRIVATE $<BUILD_INTERFACE:siftservo_sim_private> siftservo::bullet $<BUILD_INTERFACE:siftservo_warnings>)

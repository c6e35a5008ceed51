# The installed package (cmake --install): the servo libraries and their public headers, exported
# as siftservo::servo_core and siftservo::servo, with siftservoConfig.cmake, a version file,
# siftservo.pc and siftservo_core.pc.
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

install(TARGETS servo_core servo EXPORT siftservoTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/servo/core/include/siftservo ${PROJECT_SOURCE_DIR}/servo/include/siftservo
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})

set(SIFTSERVO_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/siftservo)
install(EXPORT siftservoTargets NAMESPACE siftservo:: DESTINATION ${SIFTSERVO_CMAKE_DIR})

# The simulator, the arms and the gripper (components sim, robot, grasp), in an export set of
# their own so that a servo-only consumer needs none of Bullet, assimp, EGL, yaml-cpp, urdfdom.
if(TARGET sim AND TARGET robot AND TARGET grasp)
  set_target_properties(siftservo_bullet PROPERTIES EXPORT_NAME bullet)
  # The plot library is linked into sim (checked image writes of the frame dumps); its headers
  # are not installed.
  set_target_properties(siftservo_plot PROPERTIES EXPORT_NAME plot)
  install(TARGETS sim robot grasp siftservo_bullet siftservo_plot EXPORT siftservoSimTargets
          ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
          LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
          INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
  install(DIRECTORY ${PROJECT_SOURCE_DIR}/sim/include/siftservo ${PROJECT_SOURCE_DIR}/robot/include/siftservo
                    ${PROJECT_SOURCE_DIR}/grasp/include/siftservo
          DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
  install(EXPORT siftservoSimTargets NAMESPACE siftservo:: DESTINATION ${SIFTSERVO_CMAKE_DIR})
endif()
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/siftservoConfig.cmake.in
                              ${PROJECT_BINARY_DIR}/siftservoConfig.cmake INSTALL_DESTINATION ${SIFTSERVO_CMAKE_DIR})
write_basic_package_version_file(${PROJECT_BINARY_DIR}/siftservoConfigVersion.cmake
                                 COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/siftservoConfig.cmake ${PROJECT_BINARY_DIR}/siftservoConfigVersion.cmake
        DESTINATION ${SIFTSERVO_CMAKE_DIR})

configure_file(${PROJECT_SOURCE_DIR}/cmake/siftservo.pc.in ${PROJECT_BINARY_DIR}/siftservo.pc @ONLY)
configure_file(${PROJECT_SOURCE_DIR}/cmake/siftservo_core.pc.in ${PROJECT_BINARY_DIR}/siftservo_core.pc @ONLY)
install(FILES ${PROJECT_BINARY_DIR}/siftservo.pc ${PROJECT_BINARY_DIR}/siftservo_core.pc
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)

# Bullet ships no imported targets and its CONFIG file gives relative paths: use CMake's
# FindBullet module once and wrap the result in one INTERFACE target, siftservo::bullet.
if(NOT TARGET siftservo::bullet)
  find_package(Bullet REQUIRED MODULE)
  add_library(siftservo_bullet INTERFACE)
  target_include_directories(siftservo_bullet SYSTEM INTERFACE ${BULLET_INCLUDE_DIRS})
  target_link_libraries(siftservo_bullet INTERFACE ${BULLET_LIBRARIES})
  # Debian's libbullet-dev is the single-precision build (btScalar = float).
  add_library(siftservo::bullet ALIAS siftservo_bullet)
endif()

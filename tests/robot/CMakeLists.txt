# robot tests: URDF reading, kinematics against independent products, the Bullet multibody arm,
# twist tracking, limits and fault reasons. No GL.
siftservo_add_test(NAME robot_tests
  SOURCES test_robot.cpp
  LIBS robot LABELS unit)

siftservo_add_test(NAME synth_tests
  SOURCES test_planar_scene.cpp test_convergence.cpp
  LIBS servo synth LABELS unit)

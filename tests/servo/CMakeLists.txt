siftservo_add_test(NAME servo_math_tests
  SOURCES test_geometry.cpp test_moments.cpp test_interaction.cpp test_controller.cpp test_planar_pose.cpp test_confidence.cpp
    test_target_motion.cpp
  LIBS servo synth LABELS unit)
siftservo_add_test(NAME servo_vision_tests
  SOURCES test_sift_extractor.cpp test_matcher.cpp test_identification.cpp
    test_reference_model.cpp test_view_selection.cpp test_tracker.cpp test_visual_servo.cpp
  LIBS servo LABELS unit)

# grasp tests: gripper limits and fingers, grasps on the table, the sequencer. No GL.
siftservo_add_test(NAME grasp_tests
  SOURCES test_gripper.cpp test_gripper_on_arm.cpp test_sequencer.cpp
  LIBS grasp LABELS unit)

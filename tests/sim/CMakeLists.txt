# sim tests. `render`: need an EGL context (llvmpipe in CI); `unit`: no GL.
siftservo_add_test(NAME sim_render_tests
  SOURCES test_projection.cpp
  LIBS sim LABELS render)

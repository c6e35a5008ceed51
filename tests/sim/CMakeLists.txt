# sim tests. `render`: need an EGL context (llvmpipe in CI); `unit`: no GL.
siftservo_add_test(NAME sim_render_tests
  SOURCES test_projection.cpp test_assets_render.cpp test_scene_render.cpp
  LIBS sim opencv_features2d opencv_imgproc opencv_imgcodecs LABELS render)
if(TARGET siftservo_assets)
  add_dependencies(sim_render_tests siftservo_assets)
endif()
siftservo_add_test(NAME sim_unit_tests
  SOURCES test_world.cpp test_clutter.cpp test_conveyor.cpp test_model_loading.cpp test_model_guard.cpp test_process_guard.cpp test_scene_file.cpp
          test_assets_generator.cpp test_data_dirs.cpp
  LIBS sim siftservo_sim_private opencv_imgcodecs opencv_imgproc LABELS unit)
if(TARGET siftservo_assets)
  add_dependencies(sim_unit_tests siftservo_assets)
  target_compile_definitions(sim_unit_tests PRIVATE
    SIFTSERVO_ASSET_GENERATOR="$<TARGET_FILE:siftservo_make_assets>")
endif()

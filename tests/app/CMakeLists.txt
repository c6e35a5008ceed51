# Scenario validation (unit), determinism and end-to-end grasp runs (e2e) of the demonstrator.
find_package(nlohmann_json 3 REQUIRED)
if(NOT TARGET demo)
  return()
endif()

siftservo_add_test(NAME app_scenario_tests
  SOURCES test_scenario.cpp test_writes.cpp
  LIBS demo LABELS unit)
target_compile_definitions(app_scenario_tests PRIVATE SIFTSERVO_EXE="$<TARGET_FILE:siftservo>")
add_dependencies(app_scenario_tests siftservo)

# The command line of every command (parsing, help, suggestions, paths checked first): no rendering.
siftservo_add_test(NAME app_cli_tests
  SOURCES test_cli.cpp test_untrusted.cpp
  LIBS nlohmann_json::nlohmann_json LABELS "unit;cli")
target_compile_definitions(app_cli_tests PRIVATE SIFTSERVO_EXE="$<TARGET_FILE:siftservo>")
add_dependencies(app_cli_tests siftservo)

# Real runs of the command and their outputs (summary.json, log.csv, frames, folders, models).
siftservo_add_test(NAME app_output_tests
  SOURCES test_outputs.cpp
  LIBS nlohmann_json::nlohmann_json opencv_imgcodecs LABELS "e2e;render;cli")
target_compile_definitions(app_output_tests PRIVATE SIFTSERVO_EXE="$<TARGET_FILE:siftservo>")
add_dependencies(app_output_tests siftservo)

# The demo video without rendering: the frame's layout, the observer's framing, observer: errors.
siftservo_add_test(NAME app_video_tests
  SOURCES test_video.cpp
  LIBS demo LABELS unit)

# The demo video of a real run (ffprobe: H.264, yuv420p, the frame count) and render's observer preview.
siftservo_add_test(NAME app_video_run_tests
  SOURCES test_video_run.cpp
  LIBS nlohmann_json::nlohmann_json opencv_imgcodecs opencv_imgproc LABELS "e2e;render;cli")
target_compile_definitions(app_video_run_tests PRIVATE SIFTSERVO_EXE="$<TARGET_FILE:siftservo>")
add_dependencies(app_video_run_tests siftservo)

# The step interface (demo::Episode), episode.randomize, the recorder and the scenario overrides.
siftservo_add_test(NAME app_episode_step_tests
  SOURCES test_episode_step.cpp
  LIBS demo opencv_imgcodecs LABELS "e2e;render")

siftservo_add_test(NAME app_moving_target_tests
  SOURCES test_moving_target.cpp
  LIBS demo LABELS "e2e;render")

siftservo_add_test(NAME app_clutter_tests
  SOURCES test_clutter.cpp
  LIBS demo LABELS "e2e;render")

siftservo_add_test(NAME app_grasp_stop_tests
  SOURCES test_grasp_stop.cpp
  LIBS demo LABELS "e2e;render")

siftservo_add_test(NAME app_determinism_tests
  SOURCES test_determinism.cpp
  LIBS demo LABELS "e2e;render")
target_compile_definitions(app_determinism_tests PRIVATE SIFTSERVO_EXE="$<TARGET_FILE:siftservo>")
add_dependencies(app_determinism_tests siftservo)

# One end-to-end run of the real command per committed episode scenario, with the controller the
# file names (the paper's decoupled controller in most; the default, staged one where none is
# named), and one more with the default controller where the file names another: each must grasp
# every target (exit status 0). Scenarios with several targets are also labelled slow.
file(GLOB scenario_files ${PROJECT_SOURCE_DIR}/scenarios/*.yaml)
foreach(file ${scenario_files})
  file(READ ${file} text)
  # A clutter scene reports what it cannot servo (exit 1): test_clutter.cpp checks it is cleared.
  if(NOT text MATCHES "\nepisode:" OR text MATCHES "\nclutter:")
    continue()
  endif()
  get_filename_component(name ${file} NAME_WE)
  set(labels e2e render)
  if(name STREQUAL "multi_object_demo")
    list(APPEND labels slow)
  endif()
  add_test(NAME e2e_${name}
    COMMAND siftservo run ${file} --out ${PROJECT_BINARY_DIR}/test_output/e2e/${name} --quiet --reteach --force)
  set_tests_properties(e2e_${name} PROPERTIES LABELS "${labels}" TIMEOUT 600)
  if(text MATCHES "kind: (jacobian|decoupled|weighted|point)")
    add_test(NAME e2e_${name}_staged
      COMMAND siftservo run ${file} --out ${PROJECT_BINARY_DIR}/test_output/e2e/${name}_staged --controller staged
              --quiet --reteach --force)
    set_tests_properties(e2e_${name}_staged PROPERTIES LABELS "${labels}" TIMEOUT 600)
  endif()
  # The same scenario with the gripper on the 6-DOF arm at its default base (a scenario that
  # places its own arm keeps it).
  if(NOT text MATCHES "\n  robot:")
    add_test(NAME e2e_${name}_arm6
      COMMAND siftservo run ${file} --out ${PROJECT_BINARY_DIR}/test_output/e2e/${name}_arm6 --robot arm6 --quiet --force)
    set_tests_properties(e2e_${name}_arm6 PROPERTIES LABELS "${labels};arm" TIMEOUT 600)
  endif()
endforeach()

# The fast perception pipeline (--tracking) converges and grasps on the paper's experiment and on
# an occlusion scenario (tracked features lost behind the occluder, SIFT finds them again).
foreach(name paper_experiment total_occlusion sweeping_bar large_roll half_occluded)
  if(EXISTS ${PROJECT_SOURCE_DIR}/scenarios/${name}.yaml)
    add_test(NAME e2e_${name}_tracking
      COMMAND siftservo run ${PROJECT_SOURCE_DIR}/scenarios/${name}.yaml
              --out ${PROJECT_BINARY_DIR}/test_output/e2e/${name}_tracking --tracking --quiet --force)
    set_tests_properties(e2e_${name}_tracking PROPERTIES LABELS "e2e;tracking" TIMEOUT 600)
  endif()
endforeach()

# An arm that cannot reach the start is refused before any work, with the reason (exit 2).
add_test(NAME e2e_refused_katana_out_of_reach
  COMMAND ${CMAKE_COMMAND} -DEXE=$<TARGET_FILE:siftservo>
          "-DARGS=run;${PROJECT_SOURCE_DIR}/scenarios/paper_experiment.yaml;--robot;katana5;--out;${PROJECT_BINARY_DIR}/test_output/e2e/refused_katana;--force"
          -DSTATUS=2 "-DPATTERN=episode.robot: katana5 cannot reach target tea: start (orientation not reachable|out of reach)"
          -P ${CMAKE_CURRENT_SOURCE_DIR}/expect_exit.cmake)
set_tests_properties(e2e_refused_katana_out_of_reach PROPERTIES LABELS "e2e;arm" TIMEOUT 300)

# Dim light with 2 grey levels of noise: every moment controller converges and grasps (the file
# names the decoupled one; the loop above adds the staged one).
foreach(kind jacobian weighted)
  add_test(NAME e2e_dim_light_${kind}
    COMMAND siftservo run ${PROJECT_SOURCE_DIR}/scenarios/dim_light.yaml
            --out ${PROJECT_BINARY_DIR}/test_output/e2e/dim_light_${kind} --controller ${kind} --quiet --reteach --force)
  set_tests_properties(e2e_dim_light_${kind} PROPERTIES LABELS "e2e;render" TIMEOUT 600)
endforeach()

# A failing video encoder is an output error (exit 3).
add_test(NAME e2e_video_encoder_failure
  COMMAND ${CMAKE_COMMAND} -DEXE=$<TARGET_FILE:siftservo> -DSOURCE=${PROJECT_SOURCE_DIR}
          -DWORK=${PROJECT_BINARY_DIR}/test_output/e2e/video_failure -P ${CMAKE_CURRENT_SOURCE_DIR}/video_failure.cmake)
set_tests_properties(e2e_video_encoder_failure PROPERTIES LABELS "e2e;render;cli" TIMEOUT 300)

# Textures too weak to servo are refused at teaching, with the reason and exit status 1.
set(reason_tiled_print "the texture repeats itself")
set(reason_one_word "cannot support a confident pose even all in view")
foreach(case tiled_print one_word)
  add_test(NAME e2e_refused_${case}
    COMMAND ${CMAKE_COMMAND} -DEXE=$<TARGET_FILE:siftservo> -DSCENARIO=${CMAKE_CURRENT_SOURCE_DIR}/data/${case}.yaml
            -DOUT=${PROJECT_BINARY_DIR}/test_output/e2e/refused_${case} "-DREASON=${reason_${case}}"
            -P ${CMAKE_CURRENT_SOURCE_DIR}/expect_refusal.cmake)
  set_tests_properties(e2e_refused_${case} PROPERTIES LABELS "e2e;render" TIMEOUT 600)
endforeach()

# siftservo servo on recorded frames (and its errors).
add_test(NAME e2e_servo_recorded_frames
  COMMAND ${CMAKE_COMMAND} -DEXE=$<TARGET_FILE:siftservo> -DSOURCE=${PROJECT_SOURCE_DIR}
          -DWORK=${PROJECT_BINARY_DIR}/test_output/e2e/servo_recorded -P ${CMAKE_CURRENT_SOURCE_DIR}/servo_images.cmake)
set_tests_properties(e2e_servo_recorded_frames PROPERTIES LABELS "e2e;render;cli" TIMEOUT 600)

# The servo's estimates near the reference by pixel sampling (the fine phase's bias).
siftservo_add_test(NAME app_edge_tracker_tests
  SOURCES test_edge_tracker.cpp
  LIBS demo LABELS render)

siftservo_add_test(NAME app_textureless_tests
  SOURCES test_textureless.cpp
  LIBS demo LABELS "e2e;render")

siftservo_add_test(NAME app_fine_phase_tests
  SOURCES test_fine_phase.cpp
  LIBS demo LABELS "e2e;render")

# scripts/convergence-report (true error at convergence against the stop's tolerances).
find_package(Python3 COMPONENTS Interpreter)
if(Python3_Interpreter_FOUND)
  add_test(NAME convergence_report
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/test_convergence_report.py
            ${PROJECT_SOURCE_DIR}/scripts/convergence-report)
  set_tests_properties(convergence_report PROPERTIES LABELS unit)
endif()

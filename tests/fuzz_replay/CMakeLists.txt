# Every fuzz target's committed corpus (fuzz/corpus/NAME) replayed through the target's code by a
# plain driver, in the default suite: a regression on a seed fails CI without libFuzzer.
function(siftservo_add_replay name corpus)
  cmake_parse_arguments(R "" "" "SOURCES;LIBS;DEFINES" ${ARGN})
  add_executable(replay_${name} replay_main.cpp ${R_SOURCES})
  target_include_directories(replay_${name} PRIVATE ${PROJECT_SOURCE_DIR}/fuzz)
  target_link_libraries(replay_${name} PRIVATE ${R_LIBS} siftservo_warnings)
  target_compile_definitions(replay_${name} PRIVATE ${R_DEFINES})
  add_test(NAME fuzz_replay_${name} COMMAND replay_${name} ${PROJECT_SOURCE_DIR}/fuzz/corpus/${corpus})
  set_tests_properties(fuzz_replay_${name} PROPERTIES LABELS unit TIMEOUT 300
                       PASS_REGULAR_EXPRESSION "replayed [1-9][0-9]* inputs")
endfunction()

set(F ${PROJECT_SOURCE_DIR}/fuzz)
siftservo_add_replay(reference_model reference_model SOURCES ${F}/fuzz_reference_model.cpp LIBS servo)
if(TARGET sim)
  siftservo_add_replay(scene scene SOURCES ${F}/fuzz_scene.cpp LIBS sim)
  siftservo_add_replay(urdf urdf SOURCES ${F}/fuzz_urdf.cpp LIBS robot)
  siftservo_add_replay(texture texture SOURCES ${F}/fuzz_texture.cpp LIBS sim siftservo_sim_private)
  # The mesh seeds include the files on which assimp itself crashes, spins or runs out of memory:
  # replayed through the guarded import, the project's own path for them (as scripts/run-fuzz
  # does for those formats).
  foreach(ext obj ply gltf dae)
    siftservo_add_replay(mesh_${ext} mesh_${ext} SOURCES ${F}/fuzz_mesh.cpp LIBS sim DEFINES FUZZ_MESH_EXT=".${ext}")
    set_tests_properties(fuzz_replay_mesh_${ext} PROPERTIES ENVIRONMENT "SIFTSERVO_FUZZ_IMPORT=guarded")
  endforeach()
endif()
if(TARGET demo)
  siftservo_add_replay(scenario scenario SOURCES ${F}/fuzz_scenario.cpp LIBS demo)
  siftservo_add_replay(camera_file camera_file SOURCES ${F}/fuzz_camera_file.cpp LIBS demo)
  siftservo_add_replay(poses poses SOURCES ${F}/fuzz_poses.cpp LIBS demo)
endif()

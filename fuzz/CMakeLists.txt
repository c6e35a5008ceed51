# Fuzz targets (SIFTSERVO_FUZZ=ON, clang): one libFuzzer program per reader of untrusted files.
# Run them with scripts/run-fuzz; fuzz/README.md says what each covers.
function(siftservo_add_fuzzer name)
  cmake_parse_arguments(F "" "" "SOURCES;LIBS;DEFINES" ${ARGN})
  add_executable(${name} ${F_SOURCES})
  target_link_libraries(${name} PRIVATE ${F_LIBS} siftservo_warnings)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  target_compile_definitions(${name} PRIVATE ${F_DEFINES})
  set_property(GLOBAL APPEND PROPERTY SIFTSERVO_FUZZERS ${name})
endfunction()

siftservo_add_fuzzer(fuzz_scenario SOURCES fuzz_scenario.cpp LIBS demo)
siftservo_add_fuzzer(fuzz_scene SOURCES fuzz_scene.cpp LIBS sim)
siftservo_add_fuzzer(fuzz_reference_model SOURCES fuzz_reference_model.cpp LIBS servo)
siftservo_add_fuzzer(fuzz_urdf SOURCES fuzz_urdf.cpp LIBS robot)
siftservo_add_fuzzer(fuzz_texture SOURCES fuzz_texture.cpp LIBS sim siftservo_sim_private)
siftservo_add_fuzzer(fuzz_mesh_obj SOURCES fuzz_mesh.cpp LIBS sim DEFINES FUZZ_MESH_EXT=".obj")
siftservo_add_fuzzer(fuzz_mesh_ply SOURCES fuzz_mesh.cpp LIBS sim DEFINES FUZZ_MESH_EXT=".ply")
siftservo_add_fuzzer(fuzz_mesh_gltf SOURCES fuzz_mesh.cpp LIBS sim DEFINES FUZZ_MESH_EXT=".gltf")
siftservo_add_fuzzer(fuzz_mesh_dae SOURCES fuzz_mesh.cpp LIBS sim DEFINES FUZZ_MESH_EXT=".dae")

get_property(fuzzers GLOBAL PROPERTY SIFTSERVO_FUZZERS)
add_custom_target(siftservo_fuzzers DEPENDS ${fuzzers})

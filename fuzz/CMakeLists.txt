# libFuzzer harnesses, one per parser of input that comes from users or other tools (README.md,
# "Reliability"). Built only with AQUATOF_FUZZ=ON (and AQUATOF_SANITIZE=address,undefined): every
# library they reach is compiled with -fsanitize=fuzzer-no-link (cmake/AquatofSanitizers.cmake).
# `make fuzz FUZZ_SECONDS=N` runs each harness N seconds from the seeds (fuzz/run.sh).
set(AQUATOF_FUZZ_HARNESSES calib_json cell_json dataset_json exr experiment_yaml gltf ply png
                           scene_yaml sequence_json)
foreach(name ${AQUATOF_FUZZ_HARNESSES})
  add_executable(${name}_fuzz ${name}_fuzz.cpp)
  target_link_options(${name}_fuzz PRIVATE -fsanitize=fuzzer)
  target_compile_definitions(${name}_fuzz PRIVATE AQUATOF_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  set_target_properties(${name}_fuzz PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/fuzz)
  aquatof_target_warnings(${name}_fuzz)
endforeach()

# Each harness links only the library of its parser.
foreach(name calib_json dataset_json exr png sequence_json)
  target_link_libraries(${name}_fuzz PRIVATE aquatof_core)
endforeach()
target_link_libraries(ply_fuzz PRIVATE aquatof_score aquatof_core)
target_link_libraries(gltf_fuzz PRIVATE aquatof_sim aquatof_core)
target_link_libraries(scene_yaml_fuzz PRIVATE aquatof_sim aquatof_core)
target_link_libraries(cell_json_fuzz PRIVATE aquatof_experiments aquatof_sim aquatof_core)
target_link_libraries(experiment_yaml_fuzz PRIVATE aquatof_experiments aquatof_sim aquatof_core)

add_executable(make_seeds make_seeds.cpp)
target_link_libraries(make_seeds PRIVATE aquatof_core)
set_target_properties(make_seeds PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/fuzz)
aquatof_target_warnings(make_seeds)

add_custom_target(fuzz_all)
foreach(name ${AQUATOF_FUZZ_HARNESSES})
  add_dependencies(fuzz_all ${name}_fuzz)
endforeach()
add_dependencies(fuzz_all make_seeds)

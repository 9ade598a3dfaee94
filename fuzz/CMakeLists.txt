# libFuzzer targets, one per reader of a user's file (scripts/fuzz builds and runs them).
# Configure with clang and -DCMAKE_CXX_FLAGS="-fsanitize=fuzzer-no-link,address,undefined" so the
# libraries are instrumented; each target links the fuzzer driver.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "TK_FUZZ needs clang (CXX=clang++); see scripts/fuzz")
endif()

foreach(format ply las pcd xyz)
  string(TOUPPER ${format} upper)
  add_executable(fuzz_${format} cloud_reader_fuzzer.cpp)
  target_compile_definitions(fuzz_${format} PRIVATE TK_FUZZ_READER_${upper}=1)
  target_compile_options(fuzz_${format} PRIVATE -fsanitize=fuzzer)
  target_link_options(fuzz_${format} PRIVATE -fsanitize=fuzzer)
  target_link_libraries(fuzz_${format} PRIVATE tk_io)
  set_target_properties(fuzz_${format} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/fuzz)
  tk_apply_warnings(fuzz_${format})
endforeach()


# The other readers of a user's files: one driver per target of tk_fuzz_targets
# (file_reader_targets.cpp, built in tests/fuzz, where a test replays the seeds and regressions).
foreach(name colmap_text colmap_binary colmap_database camera config design_polyline design_json alignment
             blast_design blast_rules rig glb traces sfm_markers segment_model twin_orthoview)
  add_executable(fuzz_${name} file_reader_fuzzer.cpp)
  target_compile_definitions(fuzz_${name} PRIVATE TK_FUZZ_TARGET_NAME="${name}")
  target_compile_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  target_link_libraries(fuzz_${name} PRIVATE tk_fuzz_targets)
  set_target_properties(fuzz_${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/fuzz)
  tk_apply_warnings(fuzz_${name})
endforeach()

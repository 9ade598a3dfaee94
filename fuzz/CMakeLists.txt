# libFuzzer targets, one per point-cloud reader (scripts/fuzz builds and runs them).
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

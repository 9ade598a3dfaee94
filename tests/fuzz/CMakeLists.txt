# The file-reader fuzz targets as a library (the libFuzzer drivers in fuzz/ link it too), and a
# test that replays every committed seed and regression input through them in the normal and the
# sanitizer build.
add_library(tk_fuzz_targets STATIC ${PROJECT_SOURCE_DIR}/fuzz/file_reader_targets.cpp
                                    ${PROJECT_SOURCE_DIR}/fuzz/colmap_database_target.cpp)
target_include_directories(tk_fuzz_targets PUBLIC ${PROJECT_SOURCE_DIR}/fuzz)
target_link_libraries(tk_fuzz_targets PUBLIC tk_core PRIVATE tk_io tk_tunnel tk_blasting tk_fusion tk_rockmass
                      tk_sfm tk_segmentation SQLite::SQLite3)
tk_apply_warnings(tk_fuzz_targets)

tk_test(fuzz_replay_test
  SOURCES fuzz_replay_test.cpp
  DEPS tk_fuzz_targets
  LABELS unit)
target_compile_definitions(fuzz_replay_test PRIVATE TK_FUZZ_DIR="${PROJECT_SOURCE_DIR}/fuzz")

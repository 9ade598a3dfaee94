add_library(tk_sfm_testing STATIC synthetic_scene.cpp)
target_include_directories(tk_sfm_testing PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(tk_sfm_testing PUBLIC tk_io tk_core)
tk_apply_warnings(tk_sfm_testing)

tk_test(sfm_test
  SOURCES estimators_test.cpp marginal_covariance_test.cpp marker_tables_test.cpp sfm_run_test.cpp
  DEPS tk_sfm tk_sfm_testing nlohmann_json::nlohmann_json
  LABELS unit)

# Writes a synthetic scene database for scripts/bench-sfm.
add_executable(sfm_make_scene make_scene.cpp)
target_link_libraries(sfm_make_scene PRIVATE tk_sfm_testing)
set_target_properties(sfm_make_scene PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
tk_apply_warnings(sfm_make_scene)
tk_heavy_tests(sfm_test RunSfm.SixtyImageCaptureWithControlPoints RunSfm.DefaultCaptureRegistersEveryImageAccurately)

# Reads a COLMAP model (ours or COLMAP's) for scripts/bench-sfm: track length and centre error.
add_executable(sfm_model_error model_error.cpp)
target_link_libraries(sfm_model_error PRIVATE tk_io tk_geometry tk_core)
set_target_properties(sfm_model_error PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
tk_apply_warnings(sfm_model_error)

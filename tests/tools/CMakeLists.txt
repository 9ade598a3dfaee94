# End-to-end tests: run the real binaries (TK_BIN_DIR) on synthetic inputs.
tk_test(rockmass_tools_test
  SOURCES rockmass_tools_test.cpp ../rockmass/test_meshes.cpp
  DEPS tk_io nlohmann_json::nlohmann_json
  LABELS e2e)
add_dependencies(rockmass_tools_test curvature structplanes)
tk_test(synth_face_chessboard_tool_test
  SOURCES synth_face_chessboard_test.cpp
  DEPS tk_io nlohmann_json::nlohmann_json
  LABELS e2e)
add_dependencies(synth_face_chessboard_tool_test synth)
target_compile_definitions(synth_face_chessboard_tool_test
                           PRIVATE TK_SYNTH_TEST_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
tk_test(convert_tool_test
  SOURCES convert_test.cpp
  DEPS tk_io nlohmann_json::nlohmann_json
  LABELS e2e)
add_dependencies(convert_tool_test convert)
tk_test(synth_tunnel_e2e_test
  SOURCES synth_tunnel_e2e_test.cpp
  DEPS tk_io nlohmann_json::nlohmann_json
  LABELS e2e)
add_dependencies(synth_tunnel_e2e_test synth)
# The scene specs in datasets/ are read from the source tree.
target_compile_definitions(synth_tunnel_e2e_test PRIVATE TK_TEST_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
tk_test(synth_roadway_e2e_test
  SOURCES synth_roadway_e2e_test.cpp
  DEPS tk_io tk_geometry nlohmann_json::nlohmann_json opencv_core opencv_imgcodecs
  LABELS e2e)
add_dependencies(synth_roadway_e2e_test synth)
target_compile_definitions(synth_roadway_e2e_test PRIVATE TK_TEST_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
tk_test(sfm_tool_test
  SOURCES sfm_tool_test.cpp
  DEPS tk_io tk_sfm_testing nlohmann_json::nlohmann_json
  LABELS e2e)
add_dependencies(sfm_tool_test sfm)

# End-to-end tests: run the real binaries (TK_BIN_DIR) on synthetic inputs.
tk_test(rockmass_tools_test
  SOURCES rockmass_tools_test.cpp ../rockmass/test_meshes.cpp
  DEPS tk_io nlohmann_json::nlohmann_json
  LABELS e2e)
add_dependencies(rockmass_tools_test curvature structplanes)

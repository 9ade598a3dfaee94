tk_tool(sfm DEPS tk_sfm tk_io nlohmann_json::nlohmann_json)

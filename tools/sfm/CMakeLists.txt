tk_tool(sfm DEPS tk_sfm tk_photo tk_io nlohmann_json::nlohmann_json)

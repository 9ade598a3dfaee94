tk_tool(convert DEPS tk_io nlohmann_json::nlohmann_json)

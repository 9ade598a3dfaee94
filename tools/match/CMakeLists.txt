tk_tool(match DEPS tk_photo nlohmann_json::nlohmann_json)

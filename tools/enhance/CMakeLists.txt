tk_tool(enhance DEPS tk_photo nlohmann_json::nlohmann_json)

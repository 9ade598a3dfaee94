tk_tool(calibrate DEPS tk_photo nlohmann_json::nlohmann_json)

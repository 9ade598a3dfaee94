tk_tool(profiles DEPS tk_tunnel tk_report nlohmann_json::nlohmann_json)

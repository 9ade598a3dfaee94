tk_tool(structplanes DEPS tk_rockmass tk_report nlohmann_json::nlohmann_json)

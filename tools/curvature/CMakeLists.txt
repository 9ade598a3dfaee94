tk_tool(curvature DEPS tk_rockmass tk_report nlohmann_json::nlohmann_json)

tk_test(report_test
  SOURCES viewer_test.cpp
  DEPS tk_report nlohmann_json::nlohmann_json
  LABELS unit)

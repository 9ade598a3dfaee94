tk_test(core_test
  SOURCES atomic_file_test.cpp cli_test.cpp memory_test.cpp parallel_test.cpp random_test.cpp
    run_report_test.cpp
  DEPS tk_core nlohmann_json::nlohmann_json
  LABELS unit)

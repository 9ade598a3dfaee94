add_library(tk_testing STATIC src/temp_dir.cpp src/run_tool.cpp)
target_include_directories(tk_testing PUBLIC include)
target_link_libraries(tk_testing PUBLIC GTest::gtest)
tk_apply_warnings(tk_testing)
# gtest_discover_tests passes only the first ENVIRONMENT entry (the list is split into property
# names), so the source directory is also compiled in.
target_compile_definitions(tk_testing PRIVATE TK_DEFAULT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

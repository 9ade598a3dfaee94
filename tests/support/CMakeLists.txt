add_library(tk_testing STATIC src/temp_dir.cpp src/run_tool.cpp)
target_include_directories(tk_testing PUBLIC include)
target_link_libraries(tk_testing PUBLIC GTest::gtest)
tk_apply_warnings(tk_testing)
# The source directory is compiled in (tk::testing::SourceDir): ctest's ENVIRONMENT property would
# need a list-in-a-list through gtest_discover_tests, which splits it.
target_compile_definitions(tk_testing PRIVATE TK_DEFAULT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

add_library(tk_testing STATIC src/temp_dir.cpp src/run_tool.cpp)
target_include_directories(tk_testing PUBLIC include)
target_link_libraries(tk_testing PUBLIC GTest::gtest)
tk_apply_warnings(tk_testing)

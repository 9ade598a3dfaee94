set(TK_VERSION_CPP ${CMAKE_CURRENT_BINARY_DIR}/version.cpp)
add_custom_target(tk_git_version
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DPROJECT_VERSION=${PROJECT_VERSION}
          -DINPUT=${CMAKE_CURRENT_SOURCE_DIR}/src/version.cpp.in -DOUTPUT=${TK_VERSION_CPP}
          -P ${PROJECT_SOURCE_DIR}/cmake/GitVersion.cmake
  BYPRODUCTS ${TK_VERSION_CPP}
  COMMENT "Recording git hash")

tk_library(core
  SOURCES
    src/atomic_file.cpp
    src/cli.cpp
    src/json_config.cpp
    src/log.cpp
    src/memory.cpp
    src/parallel.cpp
    src/progress.cpp
    src/random.cpp
    src/run_report.cpp
    ${TK_VERSION_CPP}
  PUBLIC_DEPS CLI11::CLI11 nlohmann_json::nlohmann_json
  PRIVATE_DEPS OpenMP::OpenMP_CXX)
add_dependencies(tk_core tk_git_version)

tk_library(io
  SOURCES
    src/point_cloud.cpp
  PUBLIC_DEPS tk_core Eigen3::Eigen)

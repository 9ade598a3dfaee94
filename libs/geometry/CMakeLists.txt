# Camera models and 3D transforms. Depends on core and Eigen only (see docs/architecture.md).
tk_library(geometry
  SOURCES
    src/camera.cpp
    src/rigid3.cpp
  PUBLIC_DEPS tk_core Eigen3::Eigen)

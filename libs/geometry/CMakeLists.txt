# Camera models, 3D transforms, spatial indexing. Depends on core and Eigen only (see
# docs/architecture.md); nanoflann is header-only and stays inside point_index.cpp.
tk_library(geometry
  SOURCES
    src/camera.cpp
    src/orientation.cpp
    src/point_index.cpp
    src/rigid3.cpp
  PUBLIC_DEPS tk_core Eigen3::Eigen)

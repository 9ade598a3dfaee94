# Tunnel centreline, cross-sections, profile fits, over/under-break and deformation
# ([tunnel-pointnet] §2.3, §3.6). Eigen only; nanoflann stays behind tk_geometry's PointIndex, the
# figures are drawn by tk_report.
tk_library(tunnel
  SOURCES
    src/break_uncertainty.cpp
    src/centreline.cpp
    src/design.cpp
    src/preprocess.cpp
    src/profiles_outputs.cpp
    src/profiles_run.cpp
    src/profiles_stream.cpp
    src/section.cpp
    src/slab_projection.cpp
    src/spline.cpp
  PUBLIC_DEPS tk_core tk_io tk_geometry Eigen3::Eigen
  PRIVATE_DEPS tk_report nlohmann_json::nlohmann_json)

# Incremental structure from motion and bundle adjustment (docs/sfm.md); the two-view and PnP
# estimators it uses live in tk_geometry. OpenCV stays in point_colours.cpp, Ceres in
# bundle_adjustment.cpp.
find_package(Ceres 2.0 REQUIRED)
tk_library(sfm
  SOURCES
    src/bundle_adjustment.cpp
    src/incremental_mapper.cpp
    src/marginal_covariance.cpp
    src/marker_tables.cpp
    src/point_colours.cpp
    src/reconstruction.cpp
    src/sfm_run.cpp
  PUBLIC_DEPS tk_core tk_geometry tk_io Eigen3::Eigen nlohmann_json::nlohmann_json
  PRIVATE_DEPS tk_report Ceres::ceres opencv_core opencv_imgcodecs)

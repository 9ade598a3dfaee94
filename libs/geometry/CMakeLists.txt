# Camera models, 3D transforms, spatial indexing and the geometric estimators of structure from
# motion (two-view, homography, PnP, triangulation). Public headers use core and Eigen only (see
# docs/architecture.md); nanoflann stays inside point_index.cpp, OpenCV inside
# estimators_opencv.cpp and Ceres inside relative_pose_refinement.cpp.
find_package(Ceres 2.0 REQUIRED)
tk_library(geometry
  SOURCES
    src/camera.cpp
    src/estimators_opencv.cpp
    src/nearest_on_triangles.cpp
    src/orientation.cpp
    src/point_index.cpp
    src/principal_axes.cpp
    src/radius_grid.cpp
    src/relative_pose_refinement.cpp
    src/rigid3.cpp
    src/triangulation.cpp
  PUBLIC_DEPS tk_core Eigen3::Eigen
  PRIVATE_DEPS Ceres::ceres opencv_core opencv_calib3d)

tk_test(geometry_test
  SOURCES camera_test.cpp nearest_on_triangles_test.cpp orientation_test.cpp point_index_test.cpp radius_grid_test.cpp rigid3_test.cpp
  DEPS tk_geometry opencv_core opencv_calib3d
  LABELS unit)

tk_test(io_test
  SOURCES point_cloud_test.cpp
  DEPS tk_io
  LABELS unit)

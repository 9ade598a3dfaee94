tk_test(io_test
  SOURCES
    point_cloud_test.cpp
    las_test.cpp
    pcd_test.cpp
    ply_test.cpp
    ply_writer_test.cpp
    xyz_test.cpp
    cloud_chunks_test.cpp
    gltf_test.cpp
    text_table_test.cpp
  DEPS tk_io nlohmann_json::nlohmann_json
  LABELS unit)
tk_test(io_camera_test
  SOURCES
    camera_yaml_test.cpp
    colmap_database_test.cpp
    colmap_model_test.cpp
  DEPS tk_io opencv_core SQLite::SQLite3
  LABELS unit)

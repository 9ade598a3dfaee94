tk_library(synth
  SOURCES
    src/chessboard.cpp
    src/face_aruco.cpp
    src/face_markers.cpp
    src/face_model.cpp
    src/face_output.cpp
    src/face_render.cpp
    src/face_pullout_truth.cpp
    src/face_scene.cpp
    src/face_volume.cpp
    src/rasterizer.cpp
    src/lidar_sampler.cpp
    src/roadway_generator.cpp
    src/roadway_scene.cpp
    src/section_shape.cpp
    src/tunnel_centreline.cpp
    src/tunnel_generator.cpp
    src/tunnel_objects.cpp
    src/tunnel_preview.cpp
    src/tunnel_profile.cpp
    src/tunnel_scene.cpp
    src/value_noise.cpp
  PUBLIC_DEPS tk_core tk_io tk_geometry Eigen3::Eigen
  PRIVATE_DEPS nlohmann_json::nlohmann_json opencv_core opencv_imgproc opencv_imgcodecs
               opencv_aruco)

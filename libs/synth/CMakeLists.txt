tk_library(synth
  SOURCES
    src/face_model.cpp
    src/face_scene.cpp
  PUBLIC_DEPS tk_core tk_io Eigen3::Eigen
  PRIVATE_DEPS nlohmann_json::nlohmann_json)
